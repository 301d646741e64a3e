"""The expert's labelling mode ``approach_from_observation`` (docs/expert.md, *approach labels*): off by
default; with it, the approaching arm's command is a function of the observation (a fresh expert gives
the same secondary-arm channels as one that has run the episode), is a full step where the default
expert reset before the label gives ~0, and the mode still secures the tube."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401  (registers the envs)
from srl_gym import ExpertPolicy

SECONDARY = slice(8, 16)  # the secondary arm's 7 joint channels and its gripper


@pytest.fixture(params=["joint_delta", "ee_delta"])
def env(request):
    e = gym.make("srl_gym/Secure-v0", control_mode=request.param)
    yield e
    e.close()


def test_option_is_off_by_default(env):
    obs, _ = env.reset(seed=3)
    default, explicit = ExpertPolicy(env, seed=0), ExpertPolicy(env, seed=0, approach_from_observation=False)
    for _ in range(40):
        a = default.predict(obs)[0]
        np.testing.assert_array_equal(a, explicit.predict(obs)[0])
        obs, *_ = env.step(a)


def test_label_is_a_function_of_the_observation(env):
    obs, info = env.reset(seed=1)
    persistent = ExpertPolicy(env, seed=0, approach_from_observation=True)
    checked = 0
    secondary_holds = env.unwrapped.observation_layout["grasp/flags"][0] + 3
    for k in range(300):
        a = persistent.predict(obs)[0]
        approaching = int(info["stage"]) == 7 and obs[secondary_holds] == 0
        if k % 25 == 0 and approaching:  # (once it holds, the arm holds its own targets)
            fresh = ExpertPolicy(env, seed=0, approach_from_observation=True).predict(obs)[0]
            np.testing.assert_array_equal(a[SECONDARY], fresh[SECONDARY], err_msg=f"step {k}")
            checked += 1
        obs, _, terminated, truncated, info = env.step(a)
        assert not (terminated or truncated)
    assert checked >= 6


def test_first_step_is_a_full_step_unlike_a_reset_default_expert(env):
    obs, _ = env.reset(seed=1)
    for _ in range(30):  # mid-approach: the default expert is following its plan
        obs, *_ = env.step(ExpertPolicy(env, seed=0, approach_from_observation=True).predict(obs)[0])
    labelled = ExpertPolicy(env, seed=0, approach_from_observation=True).predict(obs)[0]
    reset_default = ExpertPolicy(env, seed=0).predict(obs)[0]
    assert np.abs(labelled[8:15]).max() > 0.2
    assert np.abs(reset_default[8:15]).max() < 0.05


def test_mode_secures_the_tube():
    env = gym.make("srl_gym/Secure-v0", control_mode="joint_delta")
    obs, info = env.reset(seed=1)
    expert = ExpertPolicy(env, seed=0, approach_from_observation=True)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(expert.predict(obs)[0])
        done = terminated or truncated
    env.close()
    assert info["is_success"], info["failure"]
