"""Golden episodes through the Python API: ``gymnasium.make`` + the binding + the expert, pinned.

The Rust twin (``env-core/tests/golden.rs``) pins the core; this one pins what a Python user sees: the
observation, reward, end flags and the info fields of every step. Info fields that a step does not
report count as their documented sentinel (``failure``/``error``: ``""``; ``tracking_error_yz``: -1.0,
hashed as the NaN it was before the sentinel existed), so adding always-present keys keeps the hashes.
Regenerate with ``SRL_GOLDEN_WRITE=1 pytest tests/test_golden.py`` only for a change of behaviour, and
say why in the commit.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import srl_gym
from srl_gym.envs import ENV_IDS

GOLDEN = Path(__file__).parent / "golden" / "python_episodes.json"
RANDOM_STEPS = 200
INFO_KEYS = ("stage", "stage_name", "is_success", "cost", "min_human_distance")
REWARD_TERMS = ("progress", "tracking", "tilt", "effort", "contact", "stage", "success", "drop")


def _hash_step(h, obs, reward, terminated, truncated, info) -> None:
    h.update(np.ascontiguousarray(obs, dtype=np.float32).tobytes())
    h.update(np.float64(reward).tobytes())
    h.update(bytes([bool(terminated), bool(truncated)]))
    for key in INFO_KEYS:
        h.update(repr(info[key]).encode())
    tracking = info.get("tracking_error_yz", np.nan)
    h.update(np.float64(np.nan if tracking < 0 else tracking).tobytes())  # -1.0: the sentinel
    h.update(np.ascontiguousarray(info["grasp_forces"], dtype=np.float64).tobytes())
    h.update(np.array([info["reward_terms"][k] for k in REWARD_TERMS], dtype=np.float64).tobytes())
    h.update((info.get("failure") or "").encode() + b"\0" + (info.get("error") or "").encode())


def _episode(env_id: str, mode: str, driver: str, seed: int) -> str:
    env = gym.make(env_id, control_mode=mode)
    h = hashlib.sha256()
    obs, _ = env.reset(seed=seed)
    h.update(obs.tobytes())
    expert = srl_gym.ExpertPolicy(env) if driver == "expert" else None
    rng = np.random.default_rng(seed + 99)
    limit = env.spec.max_episode_steps if driver == "expert" else RANDOM_STEPS
    steps = 0
    while steps < limit:
        if expert is not None:
            action, _ = expert.predict(obs)
        else:
            action = rng.uniform(-1.2, 1.2, 16).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        _hash_step(h, obs, reward, terminated, truncated, info)
        if terminated or truncated:
            break
    env.close()
    return f"{steps} steps, {h.hexdigest()[:16]}"


CASES = [
    (env_id, mode, driver)
    for env_id in ENV_IDS
    for mode, driver in (("joint_delta", "expert"), ("joint_delta", "random"), ("torque", "random"))
]


def _key(env_id: str, mode: str, driver: str) -> str:
    return f"{env_id}/{mode}/{driver}/seed3"


def test_golden_python_episodes() -> None:
    got = {_key(*c): _episode(*c, seed=3) for c in CASES}
    if os.environ.get("SRL_GOLDEN_WRITE"):
        GOLDEN.parent.mkdir(exist_ok=True)
        GOLDEN.write_text(json.dumps(got, indent=2, sort_keys=True) + "\n")
        pytest.skip("golden file written")
    want = json.loads(GOLDEN.read_text())
    changed = {k: (v, got.get(k)) for k, v in want.items() if got.get(k) != v}
    assert not changed, f"behaviour changed (golden, now): {changed}"
    assert set(got) == set(want)
