"""The Stable-Baselines3 adapter: VecEnv semantics (same-step autoreset, terminal_observation,
TimeLimit.truncated), the attribute/method API, a PPO smoke run and evaluate_policy."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from test_env_api import check_info, check_reset_info

from srl_gym import _core
from srl_gym.sb3 import SrlVecEnv, make_vec_env


def test_autoreset_and_terminal_observation() -> None:
    venv = SrlVecEnv("srl_gym/Reach-v0", n_envs=2, threads=2, max_episode_steps=5)
    venv.seed(4)
    obs = venv.reset()
    for info in venv.reset_infos:
        check_reset_info(info)
    single = gym.make("srl_gym/Reach-v0", max_episode_steps=5)
    s_obs, _ = single.reset(seed=4)
    assert np.array_equal(obs[0], s_obs)
    acts = np.random.default_rng(0).uniform(-1, 1, (5, 2, _core.ACTION_SIZE)).astype(np.float32)
    for t in range(5):
        obs, rewards, dones, infos = venv.step(acts[t])
        s_obs, r, _te, tr, s_info = single.step(acts[t, 0])
        assert rewards.dtype == np.float32 and np.isclose(rewards[0], r)
        for i, info in enumerate(infos):
            # Every key of INFO_FIELDS at every step; an ending step adds SB3's two keys.
            extra = ("terminal_observation", "TimeLimit.truncated") if dones[i] else ()
            check_info({k: v for k, v in info.items() if k not in extra})
            assert set(info) - {name for name, *_ in _core.INFO_FIELDS} == set(extra)
        assert infos[0]["stage"] == s_info["stage"] and infos[0]["cost"] == s_info["cost"]
    assert dones.all() and tr
    assert np.array_equal(infos[0]["terminal_observation"], s_obs)
    assert infos[0]["TimeLimit.truncated"] is True
    s_obs, s_info = single.reset()
    assert np.array_equal(obs[0], s_obs)
    for info in venv.reset_infos:  # the autoreset's infos
        check_reset_info(info)
    assert venv.reset_infos[0]["min_human_distance"] == s_info["min_human_distance"]


def test_vecenv_api() -> None:
    venv = SrlVecEnv("srl_gym/Secure-v0", n_envs=3, threads=1, render_mode="rgb_array", width=32, height=24)
    venv.seed(0)
    venv.reset()
    assert venv.env_is_wrapped(Monitor) == [False] * 3
    assert venv.get_attr("render_mode") == ["rgb_array"] * 3
    assert venv.get_attr("spec", [0])[0].id == "srl_gym/Secure-v0"
    venv.set_attr("camera", {"distance": 4.0})
    states = venv.env_method("get_state", indices=[1])
    venv.env_method("set_state", states[0], indices=[2])
    assert venv.env_method("get_state", indices=[2]) == states
    assert venv.env_method("metrics", indices=0)[0]["stage"] == 7
    with pytest.raises(AttributeError):
        venv.env_method("explode")
    assert venv.render().ndim == 3
    venv.close()


def test_ppo_2048_steps(tmp_path) -> None:
    """2,048 PPO steps on the adapter train the policy (finite losses, every layer updated, the actions on
    fixed observations move) and a saved model loads back to the same deterministic actions."""
    import torch

    venv = make_vec_env("srl_gym/Reach-v0", n_envs=4, seed=0, threads=2)
    model = PPO("MlpPolicy", venv, n_steps=512, batch_size=256, n_epochs=1, seed=0, device="cpu")
    probe = np.stack([venv.observation_space.sample() for _ in range(8)])
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    actions_before = model.predict(probe, deterministic=True)[0]
    model.learn(2048)
    assert model.num_timesteps == 2048
    logged = model.logger.name_to_value
    for key in ("train/value_loss", "train/policy_gradient_loss", "train/entropy_loss", "train/approx_kl"):
        assert np.isfinite(logged[key]), (key, logged[key])
    after = model.policy.state_dict()
    unchanged = [k for k, v in before.items() if k.endswith("weight") and torch.equal(v, after[k])]
    assert not unchanged, f"not updated by training: {unchanged}"
    actions = model.predict(probe, deterministic=True)[0]
    assert not np.allclose(actions, actions_before, atol=1e-4)
    model.save(tmp_path / "ppo_reach")
    loaded = PPO.load(tmp_path / "ppo_reach", device="cpu")
    np.testing.assert_array_equal(loaded.predict(probe, deterministic=True)[0], actions)


def test_evaluate_policy_zero_and_random() -> None:
    venv = make_vec_env("srl_gym/Reach-v0", n_envs=2, seed=0, threads=2, max_episode_steps=20)

    class Zero:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.zeros((len(obs), _core.ACTION_SIZE), np.float32), None

    class Random:
        rng = np.random.default_rng(0)

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return self.rng.uniform(-1, 1, (len(obs), _core.ACTION_SIZE)).astype(np.float32), None

    for policy in (Zero(), Random()):
        rewards, lengths = evaluate_policy(policy, venv, n_eval_episodes=4, return_episode_rewards=True)
        assert len(rewards) == 4 and all(0 < n <= 20 for n in lengths)
