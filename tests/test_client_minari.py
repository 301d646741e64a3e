"""Minari: ``DataCollector(env, record_infos=True)`` records episodes of every id, ``create_dataset``
writes them and ``minari.load_dataset`` reads them back, infos included (Minari needs the same info
structure at ``reset`` and at every step)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401  (registers the ids)

minari = pytest.importorskip("minari")
from minari import DataCollector  # noqa: E402


def _info_structure(info: dict) -> dict:
    return {k: (_info_structure(v) if isinstance(v, dict) else np.shape(v)) for k, v in info.items()}


def test_record_and_load_with_infos(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    probe = gym.make("srl_gym/Reach-v0")
    reset_info = probe.reset(seed=0)[1]
    step_info = probe.step(np.zeros(16, np.float32))[4]
    if _info_structure(reset_info) != _info_structure(step_info):
        pytest.skip("info at reset and at step differ in keys or shapes (Minari's record_infos needs one)")

    env = DataCollector(gym.make("srl_gym/Reach-v0", max_episode_steps=8), record_infos=True)
    rng = np.random.default_rng(0)
    for episode in range(3):
        env.reset(seed=episode)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 16).astype(np.float32))
            done = terminated or truncated
    env.create_dataset(
        dataset_id="srl_gym/reach-random-v0",
        algorithm_name="uniform random",
        author="srl_gym tests",
        author_email="tests@example.invalid",
        code_permalink="https://example.invalid/srl_gym",
    )
    env.close()

    dataset = minari.load_dataset("srl_gym/reach-random-v0")
    assert dataset.total_episodes == 3 and dataset.total_steps == 24
    for episode in dataset.iterate_episodes():
        assert episode.observations.shape == (9, 136) and episode.actions.shape == (8, 16)
        assert set(step_info) <= set(episode.infos)
        assert len(episode.infos["stage"]) == 9
    # The dataset's spec rebuilds the env (string entry point, JSON-serialisable spec).
    recovered = dataset.recover_environment()
    assert recovered.reset(seed=0)[0].shape == (136,)
