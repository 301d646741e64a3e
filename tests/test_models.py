"""The committed learned models (``baselines/models/<label>_<env>_s<seed>.zip``) stay small, load with
``srl_gym.evaluate.load_model`` in the control mode they name, and act on the raw env for a short
episode: what ``srl-gym evaluate --policy baselines/models/….zip`` relies on. Skipped without
Stable-Baselines3."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import srl_gym  # noqa: F401  (registers the envs)
from srl_gym.evaluate import control_mode_of, load_model

MODELS = sorted((Path(__file__).resolve().parents[1] / "baselines" / "models").glob("*.zip"))
#: Steps of the short episode each model acts in (seconds for all of them).
STEPS = 40


def env_id_of(path: Path) -> str:
    """``dagger-ee_trace_s0.zip`` → ``srl_gym/Trace-v0``."""
    m = re.fullmatch(r"[a-z-]+_([a-z]+)_s\d+", path.stem)
    assert m, f"model name {path.name!r} is not <label>_<env>_s<seed>.zip"
    return f"srl_gym/{m.group(1).capitalize()}-v0"


def test_models_are_committed() -> None:
    assert MODELS, "baselines/models/ holds no model zips"


@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_model_loads_and_acts(path: Path) -> None:
    assert path.stat().st_size < 1_000_000, f"{path.name} is {path.stat().st_size} bytes"
    mode = control_mode_of(str(path))
    assert mode in ("joint_delta", "ee_delta"), mode
    model = load_model(str(path))
    env = gym.make(env_id_of(path), control_mode=mode)
    obs, _ = env.reset(seed=10_000)
    for _ in range(STEPS):
        action = model.predict(obs, deterministic=True)[0]
        assert action.shape == env.action_space.shape and np.all(np.isfinite(action))
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()


@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_model_control_mode_matches_its_name(path: Path) -> None:
    """``…-ee_<env>_s<seed>.zip`` acts in ``ee_delta``, ``…-joint_…`` in ``joint_delta``: the name the
    table's control-mode column is read from."""
    label = path.stem.split("_")[0]
    named = {"ee": "ee_delta", "joint": "joint_delta"}.get(label.rsplit("-", 1)[-1])
    if named is None:
        pytest.skip(f"{path.name} names no control mode")
    assert control_mode_of(str(path)) == named
