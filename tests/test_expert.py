"""The trajectory-based expert in closed loop: it solves every task from observations only."""

import gymnasium as gym
import numpy as np
import pytest

import srl_gym
from srl_gym import ExpertPolicy


def run_episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    policy.reset()
    done = False
    cost = 0.0
    while not done:
        action, _ = policy.predict(obs)
        assert action.shape == (16,) and action.dtype == np.float32
        assert np.all(np.abs(action) <= 1.0)
        obs, _, terminated, truncated, info = env.step(action)
        cost += info["cost"]
        done = terminated or truncated
    return info, cost, env.unwrapped.metrics


@pytest.mark.parametrize("env_id", ["srl_gym/Reach-v0", "srl_gym/Trace-v0", "srl_gym/Secure-v0"])
@pytest.mark.parametrize("seed", [0, 1])
def test_expert_solves_each_subtask(env_id, seed):
    env = gym.make(env_id)
    info, cost, metrics = run_episode(env, ExpertPolicy(env), seed)
    assert info["is_success"], info
    assert cost == 0 and metrics["contact_steps"] == 0
    if env_id.endswith(("Trace-v0", "Assembly-v0")):
        # Tracing, stages 3-6: the goal is 10 mm (study: 92 mm worst case).
        assert 0 < metrics["max_tracking_error_yz"] < 0.01


@pytest.mark.parametrize(
    ("control_mode", "frame_skip"), [("joint_delta", 10), ("joint_position", 10), ("torque", 1)]
)
def test_expert_solves_assembly_in_each_control_mode(control_mode, frame_skip):
    steps = 4000 * 10 // frame_skip
    env = gym.make(
        "srl_gym/Assembly-v0", control_mode=control_mode, frame_skip=frame_skip, max_episode_steps=steps
    )
    policy = ExpertPolicy(env, seed=3)
    info, cost, metrics = run_episode(env, policy, seed=4)
    assert info["is_success"], info
    assert cost == 0 and metrics["contact_steps"] == 0
    assert metrics["max_tracking_error_yz"] < 0.01
    plans = policy.experts[0].plans
    assert [p["arm"] for p in plans if p["success"]] == [0, 1]  # main arm in stage 2, secondary in stage 7


def test_expert_with_sb3_evaluate_policy_on_the_vector_adapter():
    from stable_baselines3.common.evaluation import evaluate_policy

    from srl_gym.sb3 import make_vec_env

    venv = make_vec_env("srl_gym/Reach-v0", n_envs=3, seed=10, threads=2)
    policy = ExpertPolicy(venv)
    rewards, lengths = evaluate_policy(policy, venv, n_eval_episodes=6, return_episode_rewards=True)
    assert len(rewards) == 6 and all(length < 600 for length in lengths)  # all solved before the limit
    venv.close()


def test_expert_is_deterministic_and_uses_only_the_observation():
    env = gym.make("srl_gym/Reach-v0")
    a = ExpertPolicy(env, seed=5)
    b = ExpertPolicy(env, seed=5)
    obs, _ = env.reset(seed=2)
    for _ in range(80):
        act_a, _ = a.predict(obs)
        act_b, _ = b.predict(obs.copy())
        np.testing.assert_array_equal(act_a, act_b)
        obs, *_ = env.step(act_a)


def test_expert_rejects_bad_observations():
    env = gym.make("srl_gym/Reach-v0")
    policy = ExpertPolicy(env)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="obs"):
        policy.predict(obs[:-1])
    bad = obs.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="obs"):
        policy.predict(bad)
    with pytest.raises(ValueError, match="rows"):
        policy.predict(np.stack([obs, obs]))
    with pytest.raises(ValueError, match="srl_gym environment"):
        ExpertPolicy(object())
    assert isinstance(srl_gym.ExpertPolicy(env), ExpertPolicy)
