"""`ExpertPolicy(options=...)`: the expert's numeric settings by name, and the labelling option
`orientation_catch_up` that leads a drifted tool back onto the tracer's orientation schedule."""

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from srl_gym import ExpertPolicy


def _tool_rotation(env, obs):
    lo, hi = env.unwrapped.observation_layout["main/tool_rot6"]
    x, y = obs[lo : lo + 3].astype(float), obs[lo + 3 : hi].astype(float)
    return np.stack([x, y, np.cross(x, y)], axis=1)


def _angle(a, b):
    return float(np.arccos(np.clip((np.trace(a.T @ b) - 1.0) / 2.0, -1.0, 1.0)))


@pytest.mark.parametrize(
    "options, needle",
    [
        ({"lookahed": 0.1}, "lookahead in"),
        ({"null_space_step": -1.0}, "null_space_step"),
        ({"orientation_catch_up": float("nan")}, "orientation_catch_up"),
        ({"descend_time": "slow"}, "a number"),
    ],
)
def test_bad_expert_options_raise_naming_the_allowed_ones(options, needle):
    env = gym.make("srl_gym/Trace-v0", control_mode="ee_delta")
    with pytest.raises(ValueError, match=needle):
        ExpertPolicy(env, options=options)


def test_default_options_give_the_study_expert():
    env = gym.make("srl_gym/Trace-v0")
    obs, _ = env.reset(seed=3)
    plain, explicit = ExpertPolicy(env, seed=3), ExpertPolicy(env, seed=3, options={"lookahead": 0.02})
    for _ in range(40):
        a, b = plain.predict(obs)[0], explicit.predict(obs)[0]
        np.testing.assert_array_equal(a, b)
        obs, *_ = env.step(a)


@pytest.mark.parametrize("seed", [11, 12])
def test_orientation_catch_up_leads_a_drifted_tool_back(seed):
    """In Trace-v0's first stage (the worker stands) the schedule keeps the grasp orientation. Tilt the
    tool off it, then let an expert that is reset before every action (as imitation's memoryless
    labels are) act: with the catch-up it turns the tool back, without it the tilt stays."""
    final_angles = {}
    for catch_up in (0.0, 0.01):
        env = gym.make("srl_gym/Trace-v0", control_mode="ee_delta")
        expert = ExpertPolicy(env, seed=seed, options={"orientation_catch_up": catch_up})
        obs, info = env.reset(seed=seed)
        start = _tool_rotation(env, obs)
        for _ in range(30):  # tilt: the expert's translation, a constant rotation command
            expert.reset()
            action = expert.predict(obs)[0]
            action[3:6] = (0.6, -0.4, 0.0)
            obs, _, terminated, truncated, info = env.step(action)
            assert not (terminated or truncated), info["failure"]
        tilted = _angle(start, _tool_rotation(env, obs))
        assert tilted > 0.2, tilted
        for _ in range(120):
            expert.reset()
            obs, _, terminated, truncated, info = env.step(expert.predict(obs)[0])
            assert not (terminated or truncated), info["failure"]
            assert info["stage"] == 3
        final_angles[catch_up] = _angle(start, _tool_rotation(env, obs)) / tilted
    assert final_angles[0.0] > 0.7, final_angles
    assert final_angles[0.01] < 0.3, final_angles
