"""Ray RLlib (new API stack): after ``srl_gym.rllib.register()`` the bare id string works in the env-runner
processes; PPO runs one training iteration with one remote env runner; the creator's vector env (RLlib's
``vector_entry_point`` mode, :func:`srl_gym.rllib.batch_env`) seeds its envs disjointly per runner. The
Ray tests are skipped where Ray is not installed (``ray[rllib]`` pins ``gymnasium==1.2.2``:
``scripts/test.sh`` runs them in its second venv); ``tests/test_ray_cluster.py`` trains on two nodes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import srl_gym.rllib


def test_module_id_form_imports_srl_gym() -> None:
    env = gym.make("srl_gym:srl_gym/Reach-v0")
    assert env.reset(seed=0)[0].shape == (136,)


def test_env_creator_passes_env_config_and_pickles() -> None:
    import cloudpickle

    creator = cloudpickle.loads(cloudpickle.dumps(srl_gym.rllib.EnvCreator("srl_gym/Trace-v0")))
    env = creator({"frame_skip": 5, "time_limit": 1.0})
    assert env.unwrapped.config["frame_skip"] == 5 and env.spec.max_episode_steps == 100
    with pytest.raises(ValueError, match="unknown SRL Gym env id"):
        srl_gym.rllib.register(["srl_gym/Nope-v0"])


def test_vector_creator_seeds_env_i_of_a_runner_with_seed_times_n_plus_i() -> None:
    # What RLlib's vector_entry_point mode calls: the creator with env_config["num_envs"].
    envs = srl_gym.rllib.EnvCreator("srl_gym/Reach-v0")({"num_envs": 3, "threads": 1})
    assert isinstance(envs, srl_gym.rllib.RunnerSeeds) and type(envs.unwrapped).__name__ == "ReachVectorEnv"
    obs, _ = envs.reset(seed=5)  # the seed RLlib gives runner k: config seed + k
    single = gym.make("srl_gym/Reach-v0")
    for i in range(3):
        np.testing.assert_array_equal(obs[i], single.reset(seed=5 * 3 + i)[0])
    obs_none, _ = envs.reset(seed=None)
    assert obs_none.shape == (3, 136)
    with pytest.raises(ValueError, match="non-negative"):
        envs.reset(seed=-1)


def test_batch_env_sets_the_vector_entry_point_mode() -> None:
    pytest.importorskip("ray.rllib", reason="ray[rllib] not installed (it pins gymnasium==1.2.2)")
    from ray.rllib.algorithms.ppo import PPOConfig

    config = srl_gym.rllib.batch_env(PPOConfig(), "srl_gym/Trace-v0", num_envs=16, threads=2)
    assert config.env == "srl_gym/Trace-v0" and config.env_config == {"threads": 2}
    assert config.num_envs_per_env_runner == 16 and config.num_cpus_per_env_runner == 2
    assert config.gym_env_vectorize_mode == "vector_entry_point"
    assert srl_gym.rllib.batch_env(PPOConfig(), "srl_gym/Reach-v0").env_config == {"threads": 1}
    with pytest.raises(ValueError, match="threads"):
        srl_gym.rllib.batch_env(PPOConfig(), "srl_gym/Reach-v0", threads=0)
    with pytest.raises(ValueError, match="num_envs"):
        srl_gym.rllib.batch_env(PPOConfig(), "srl_gym/Reach-v0", env_config={"num_envs": 2})


def test_ppo_one_iteration_with_one_env_runner() -> None:
    ray = pytest.importorskip("ray", reason="ray[rllib] not installed (it pins gymnasium==1.2.2)")
    pytest.importorskip("ray.rllib")
    from ray.rllib.algorithms.ppo import PPOConfig

    assert srl_gym.rllib.register() == list(srl_gym.envs.ENV_IDS)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        config = (
            PPOConfig()
            .environment("srl_gym/Reach-v0", env_config={"time_limit": 0.4})  # 20-step episodes
            .env_runners(num_env_runners=1, num_envs_per_env_runner=1, rollout_fragment_length=64)
            .training(train_batch_size_per_learner=64, minibatch_size=32, num_epochs=1)
        )
        algo = config.build_algo()
        result = algo.train()
        algo.stop()
    finally:
        ray.shutdown()
    runners = result["env_runners"]
    assert runners["num_env_steps_sampled"] >= 64
    assert np.isfinite(runners["episode_return_mean"])
