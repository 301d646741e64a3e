"""DAgger's options for Secure-v0 (srl_gym.imitation): ``expert_options`` reach the labelling expert (its
approach labels are a fresh observation-function expert's), ``fixed_actions`` pins channels of the
learner to constants. Skipped without Stable-Baselines3."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from srl_gym import ExpertPolicy, imitation

ENV = "srl_gym/Secure-v0"
SMALL = dict(net_arch=(16, 16), batch_size=64)
HOLD_MAIN = {0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0, 4: 0.0, 5: 0.0, 6: 0.0, 7: 1.0}


def test_dagger_labels_come_from_the_expert_options():
    result = imitation.dagger(
        ENV,
        rounds=1,
        episodes_per_round=1,
        batches_per_round=2,
        seed=3,
        memoryless_stages=(7, 8),
        expert_options={"approach_from_observation": True, "seed": 0},
        **SMALL,
    )
    env = gym.make(ENV)
    for row in range(0, 120, 30):  # approaching (the secondary arm holds from ~step 330)
        fresh = ExpertPolicy(env, seed=0, approach_from_observation=True).predict(result.observations[row])[0]
        np.testing.assert_array_equal(result.labels[row, 8:16], fresh[8:16])
    env.close()


def test_fixed_actions_pin_the_channels():
    rng = np.random.default_rng(0)
    env = gym.make(ENV)
    obs = np.stack([env.reset(seed=s)[0] for s in range(4)])
    env.close()
    actions = rng.uniform(-1, 1, (len(obs), 16)).astype(np.float32)
    model, _ = imitation.behaviour_cloning((obs, actions), ENV, batches=20, fixed_actions=HOLD_MAIN, **SMALL)
    predicted = model.predict(obs, deterministic=True)[0]
    np.testing.assert_array_equal(predicted[:, :8], np.tile([0, 0, 0, 0, 0, 0, 0, 1], (len(obs), 1)))
    assert np.abs(predicted[:, 8:]).max() > 0
    with pytest.raises(ValueError, match="outside"):
        imitation.behaviour_cloning((obs, actions), ENV, batches=1, fixed_actions={16: 0.0}, **SMALL)
