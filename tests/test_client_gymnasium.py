"""Gymnasium clients: CleanRL-style wrapper stacks (single and vector), time limits in simulated seconds,
and a minimal install without Matplotlib (``render_mode="human"`` not advertised, the error names the
extra, both env checkers pass with their render check)."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest

import srl_gym

GAMMA = 0.99


def cleanrl_env(env_id: str, **kwargs) -> gym.Env:
    """CleanRL's continuous-action PPO ``make_env`` stack."""
    env = gym.make(env_id, **kwargs)
    env = gym.wrappers.FlattenObservation(env)
    env = gym.wrappers.RecordEpisodeStatistics(env)
    env = gym.wrappers.ClipAction(env)
    env = gym.wrappers.NormalizeObservation(env)
    env = gym.wrappers.TransformObservation(env, lambda obs: np.clip(obs, -10, 10), env.observation_space)
    env = gym.wrappers.NormalizeReward(env, gamma=GAMMA)
    return gym.wrappers.TransformReward(env, lambda r: np.clip(r, -10, 10))


def test_cleanrl_wrapper_stack_runs_episodes_and_copies() -> None:
    env = cleanrl_env("srl_gym/Reach-v0", max_episode_steps=10)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    episodes = 0
    for _ in range(25):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-2, 2, 16).astype(np.float32))
        assert obs.shape == (136,) and np.abs(obs).max() <= 10 and np.isfinite(reward)
        if terminated or truncated:
            assert info["episode"]["l"] <= 10
            episodes += 1
            env.reset()
    assert episodes >= 2
    clone = cloudpickle.loads(cloudpickle.dumps(env))  # the lambdas need cloudpickle
    a = np.full(16, 0.5, np.float32)
    ra, rb = env.step(a), clone.step(a)
    assert np.array_equal(ra[0], rb[0]) and ra[1] == rb[1]


@pytest.mark.parametrize("mode", ["sync", "vector_entry_point"])
def test_cleanrl_vector_wrappers(mode: str) -> None:
    envs = gym.make_vec("srl_gym/Reach-v0", num_envs=2, vectorization_mode=mode, max_episode_steps=6)
    envs = gym.wrappers.vector.RecordEpisodeStatistics(envs)
    envs = gym.wrappers.vector.ClipAction(envs)
    envs = gym.wrappers.vector.NormalizeObservation(envs)
    envs = gym.wrappers.vector.NormalizeReward(envs, gamma=GAMMA)
    envs.reset(seed=1)
    ended = 0
    for _ in range(14):
        obs, reward, terminated, truncated, info = envs.step(np.full((2, 16), 3.0, np.float32))
        assert obs.shape == (2, 136) and np.isfinite(reward).all()
        ended += int((terminated | truncated).sum())
        if "episode" in info:
            assert (info["episode"]["l"][info["_episode"]] <= 6).all()
    assert ended >= 2
    envs.close()


@pytest.mark.parametrize(
    "env_id, seconds",
    [
        ("srl_gym/Assembly-v0", 80),
        ("srl_gym/Reach-v0", 12),
        ("srl_gym/Trace-v0", 36),
        ("srl_gym/Secure-v0", 12),
    ],
)
@pytest.mark.parametrize("frame_skip", [1, 7, 10, 25])
def test_time_limit_is_simulated_seconds(env_id: str, seconds: int, frame_skip: int) -> None:
    steps = int(np.ceil(seconds / (0.002 * frame_skip) - 1e-9))
    env = gym.make(env_id, frame_skip=frame_skip)
    assert env.spec.max_episode_steps == steps
    vec = gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", frame_skip=frame_skip)
    assert vec.driver.max_episode_steps == steps
    # A max_episode_steps given to make is the step limit the spec reports (and it truncates first).
    assert gym.make(env_id, frame_skip=frame_skip, max_episode_steps=5).spec.max_episode_steps == 5


def test_time_limit_truncates_and_time_limit_keyword() -> None:
    env = gym.make("srl_gym/Reach-v0", time_limit=0.1, frame_skip=5)  # 10 steps of 10 ms
    assert env.spec.max_episode_steps == 10
    env.reset(seed=0)
    flags = [env.step(np.zeros(16, np.float32))[3] for _ in range(10)]
    assert flags == [False] * 9 + [True]
    longer = gym.make("srl_gym/Reach-v0", time_limit=None, max_episode_steps=900)
    assert longer.spec.max_episode_steps == 900
    assert gym.make(longer.spec).spec.max_episode_steps == 900
    with pytest.raises(ValueError, match="time_limit"):
        gym.make("srl_gym/Reach-v0", time_limit=-1)


def test_unknown_keyword_is_a_type_error_and_a_value_error() -> None:
    for make in (
        lambda: gym.make("srl_gym/Reach-v0", frameskip=1),
        lambda: gym.make_vec(
            "srl_gym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point", frameskip=1
        ),
    ):
        expected = "unexpected keyword argument 'frameskip'"  # Python's wording, which TorchRL matches
        with pytest.raises(srl_gym.UnknownArgumentError, match=expected) as e:
            make()
        assert isinstance(e.value, TypeError) and isinstance(e.value, ValueError)
        assert "allowed: control_mode, frame_skip" in str(e.value)
    assert pickle.loads(pickle.dumps(srl_gym.UnknownArgumentError("x"))).args == ("x",)


MINIMAL = textwrap.dedent("""
    import sys
    sys.modules["matplotlib"] = None  # as in `pip install srl-gym`: no Matplotlib
    import warnings
    warnings.simplefilter("ignore")
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env
    import srl_gym
    from srl_gym.envs import ReachEnv

    assert ReachEnv.metadata["render_modes"] == ["rgb_array"], ReachEnv.metadata
    try:
        ReachEnv(render_mode="human")
    except gym.error.DependencyNotInstalled as e:
        assert "srl-gym[human]" in str(e), e
    else:
        raise AssertionError("render_mode='human' without matplotlib did not raise")
    for env_id in ("srl_gym/Reach-v0", "srl_gym/Secure-v0"):
        check_env(gym.make(env_id, render_mode="rgb_array", width=32, height=32).unwrapped,
                  skip_render_check=False)
        sb3_check_env(gym.make(env_id, render_mode="rgb_array", width=32, height=32), warn=True)
    print("MINIMAL OK")
""")


def test_minimal_install_render_modes_and_checkers() -> None:
    run = subprocess.run([sys.executable, "-c", MINIMAL], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "MINIMAL OK" in run.stdout, run.stderr[-3000:]


def test_full_install_checker_with_render_check() -> None:
    pytest.importorskip("matplotlib")
    env = gym.make("srl_gym/Reach-v0", render_mode="rgb_array", width=32, height=32)
    assert "human" in env.metadata["render_modes"]
    from gymnasium.utils.env_checker import check_env

    check_env(env.unwrapped, skip_render_check=False)
