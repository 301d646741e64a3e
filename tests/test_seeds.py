"""Seeds: any non-negative integer Gymnasium accepts is accepted (huge ones too, deterministically), the
rest is a ``ValueError``, and a reset that raises changes nothing, ``np_random`` included."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import srl_gym
from srl_gym.sb3 import SrlVecEnv

HUGE = [2**63, 2**64 - 1, 2**64, 2**64 + 1, 2**100, 10**40]
BAD = [-1, -(2**70), True, False, 1.0, 2.5, float("nan"), "3", b"3", [1], (1,), {}, np.float64(1.0), 1j]


def _make(env_id: str = "srl_gym/Reach-v0") -> Any:
    return gym.make(env_id, max_episode_steps=4)


@pytest.mark.parametrize("seed", [*HUGE, 0, 1, 2**32, np.int64(7), np.uint64(2**64 - 1)])
def test_any_non_negative_seed_is_accepted_and_deterministic(seed: int) -> None:
    a, b = _make(), _make()
    oa, ob = a.reset(seed=seed)[0], b.reset(seed=seed)[0]
    assert np.array_equal(oa, ob)
    action = np.full(16, 0.3, np.float32)
    assert np.array_equal(a.step(action)[0], b.step(action)[0])
    assert np.array_equal(a.reset()[0], b.reset()[0])  # the next seed-less episode too


def test_huge_seeds_give_distinct_episodes_and_small_ones_are_unchanged() -> None:
    firsts = {_make().reset(seed=s)[0].tobytes() for s in HUGE}
    assert len(firsts) == len(HUGE)
    # Below 2**64 the seed reaches the core as it is: the core seeded directly gives the same episode.
    core = srl_gym._core.Env("reach", "{}")
    assert np.array_equal(core.reset(2**64 - 1, None), _make().reset(seed=2**64 - 1)[0])


@pytest.mark.parametrize("seed", BAD, ids=repr)
def test_negative_and_non_integer_seeds_are_value_errors_that_change_nothing(seed: Any) -> None:
    env, twin = _make(), _make()
    env.reset(seed=5)
    twin.reset(seed=5)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=seed)
    assert np.array_equal(env.reset()[0], twin.reset()[0])


@pytest.mark.parametrize(
    "env_id, stage",
    [("srl_gym/Reach-v0", 99), ("srl_gym/Reach-v0", 5), ("srl_gym/Secure-v0", 2), ("srl_gym/Assembly-v0", 0)],
)
@pytest.mark.parametrize("seed", [None, 3, 2**80])
def test_failed_reset_changes_nothing(env_id: str, stage: int, seed: int | None) -> None:
    env, twin = gym.make(env_id).unwrapped, gym.make(env_id).unwrapped
    env.reset(seed=1)
    twin.reset(seed=1)
    env.step(np.zeros(16, np.float32))
    twin.step(np.zeros(16, np.float32))
    with pytest.raises(ValueError, match="stage"):
        env.reset(seed=seed, options={"stage": stage})
    assert env.get_state() == twin.get_state()
    assert env.np_random_seed == twin.np_random_seed
    assert np.array_equal(env.reset()[0], twin.reset()[0])


def test_vector_env_seeds() -> None:
    def make() -> Any:
        return gym.make_vec(
            "srl_gym/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point", threads=1
        )

    envs, twin = make(), make()
    for seed in (2**64 - 1, 2**90, [2**70, 5], [None, 2**64], np.array([3, 4])):
        oa, ob = envs.reset(seed=seed)[0], twin.reset(seed=seed)[0]
        assert np.array_equal(oa, ob)
    # Env i of a vector env seeded s equals a single env seeded s + i, huge seeds included.
    single = _make().reset(seed=2**64 + 1)[0]
    assert np.array_equal(make().reset(seed=2**64)[0][1], single)
    for bad in (-1, True, 1.5, "x", [1, -2], [1], [1.0, 2]):
        with pytest.raises(ValueError):
            envs.reset(seed=bad)
        assert np.array_equal(envs.reset()[0], twin.reset()[0])
    with pytest.raises(ValueError, match="stage"):
        envs.reset(seed=[None, None], options={"stage": 7})
    assert np.array_equal(envs.reset()[0], twin.reset()[0])


def test_sb3_adapter_with_a_huge_seed_keeps_working() -> None:
    venv = SrlVecEnv("srl_gym/Reach-v0", n_envs=2, threads=1, max_episode_steps=3)
    venv.seed(2**64 + 10)
    obs = venv.reset()
    assert obs.shape == (2, 136)
    for _ in range(5):
        venv.step_async(np.zeros((2, 16), np.float32))
        venv.step_wait()
    for bad in (-1, 1.5, True, "3"):
        with pytest.raises(ValueError):
            venv.seed(bad)
    venv.step_async(np.zeros((2, 16), np.float32))
    assert venv.step_wait()[0].shape == (2, 136)
