"""Copies: pickle, cloudpickle and ``copy.deepcopy`` of single envs (made or unwrapped), vector envs and
the SB3 adapter continue bit-identically to the original; ``set_state`` rejects foreign, other-version
and corrupted states naming why, and changes nothing."""

from __future__ import annotations

import copy
import json
import pickle
import zlib
from collections.abc import Callable
from typing import Any

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest

import srl_gym
from srl_gym.sb3 import make_vec_env

IDS = ["srl_gym/Assembly-v0", "srl_gym/Reach-v0", "srl_gym/Trace-v0", "srl_gym/Secure-v0"]
COPIERS: dict[str, Callable[[Any], Any]] = {
    "pickle": lambda x: pickle.loads(pickle.dumps(x)),
    "cloudpickle": lambda x: cloudpickle.loads(cloudpickle.dumps(x)),
    "deepcopy": copy.deepcopy,
}


def _same_future(a: Any, b: Any, actions: np.ndarray) -> None:
    """Both envs give bit-identical transitions under ``actions``, through an episode end and resets."""
    for action in actions:
        ra, rb = a.step(action), b.step(action)
        assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4]
        assert ra[4].keys() == rb[4].keys()
        if ra[2] or ra[3]:
            oa, ob = a.reset()[0], b.reset()[0]  # seed-less: both draw from their copied np_random
            assert np.array_equal(oa, ob)


@pytest.mark.parametrize("how", COPIERS)
@pytest.mark.parametrize("env_id", IDS)
def test_single_env_copies_continue_identically(env_id: str, how: str) -> None:
    rng = np.random.default_rng(zlib.crc32(f"{env_id}/{how}".encode()))
    env = gym.make(env_id, max_episode_steps=int(rng.integers(8, 20)))
    env.reset(seed=int(rng.integers(2**63)))
    for _ in range(int(rng.integers(0, 6))):
        env.step(rng.uniform(-1, 1, 16).astype(np.float32))
    clone = COPIERS[how](env)
    assert clone is not env and clone.unwrapped.get_state() == env.unwrapped.get_state()
    _same_future(env, clone, rng.uniform(-1, 1, (30, 16)).astype(np.float32))
    # The unwrapped env, too, and a copy of an env never reset is fresh.
    inner = COPIERS[how](env.unwrapped)
    assert inner.get_state() == env.unwrapped.get_state()
    assert np.array_equal(inner.observation, env.unwrapped.observation)
    fresh = COPIERS[how](gym.make(env_id).unwrapped)
    with pytest.raises(srl_gym.InvalidCallError):
        fresh.get_state()
    assert np.array_equal(fresh.reset(seed=3)[0], gym.make(env_id).reset(seed=3)[0])


def test_copy_keeps_render_settings_and_an_ended_episode() -> None:
    env = gym.make("srl_gym/Reach-v0", render_mode="rgb_array", width=64, height=48, max_episode_steps=2)
    env.reset(seed=1)
    env.step(np.zeros(16, np.float32))
    env.step(np.zeros(16, np.float32))  # truncated: the core's episode continues, the wrapper says done
    clone = pickle.loads(pickle.dumps(env))
    assert clone.render().shape == (48, 64, 3)
    assert np.array_equal(clone.render(), env.render())
    ended = gym.make("srl_gym/Reach-v0", contact_margin=5.0).unwrapped  # contact at once: terminated
    ended.reset(seed=0)
    assert ended.step(np.zeros(16, np.float32))[2]
    with pytest.raises(srl_gym.InvalidCallError):
        copy.deepcopy(ended).step(np.zeros(16, np.float32))


@pytest.mark.parametrize("how", COPIERS)
def test_vector_env_copies_continue_identically(how: str) -> None:
    envs = gym.make_vec(
        "srl_gym/Trace-v0",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        threads=2,
        max_episode_steps=6,
    )
    envs.reset(seed=11)
    rng = np.random.default_rng(5)
    envs.step(rng.uniform(-1, 1, (3, 16)).astype(np.float32))
    clone = COPIERS[how](envs)
    for _ in range(14):  # past two autoresets
        a = rng.uniform(-1, 1, (3, 16)).astype(np.float32)
        ra, rb = envs.step(a), clone.step(a)
        for x, y in zip(ra[:4], rb[:4], strict=True):
            assert np.array_equal(x, y)
    assert [envs.get_state(i) for i in range(3)] == [clone.get_state(i) for i in range(3)]
    never_reset = COPIERS[how](
        gym.make_vec("srl_gym/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point")
    )
    assert never_reset.reset(seed=0)[0].shape == (2, 136)


@pytest.mark.parametrize("how", COPIERS)
def test_sb3_adapter_copies_continue_identically(how: str) -> None:
    # The adapter itself (SB3's VecMonitor holds a mappingproxy: SB3's wrappers do not pickle).
    venv = make_vec_env("srl_gym/Reach-v0", n_envs=2, seed=4, threads=1, max_episode_steps=5, monitor=False)
    venv.reset()
    clone = COPIERS[how](venv)
    rng = np.random.default_rng(2)
    for _ in range(12):
        a = rng.uniform(-1, 1, (2, 16)).astype(np.float32)
        venv.step_async(a)
        clone.step_async(a)
        (oa, ra, da, ia), (ob, rb, db, ib) = venv.step_wait(), clone.step_wait()
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb) and np.array_equal(da, db)
        assert [i.keys() for i in ia] == [i.keys() for i in ib]


# -- bad states -----------------------------------------------------------------------------------------


def _reset_env(env_id: str, seed: int = 0) -> Any:
    env = gym.make(env_id).unwrapped
    env.reset(seed=seed)
    return env


def _assert_rejected(env: Any, state: str, why: str) -> None:
    before = env.get_state()
    with pytest.raises(srl_gym.InvalidStateError, match=why) as e:
        env.set_state(state)
    assert isinstance(e.value, ValueError)
    assert env.get_state() == before


@pytest.mark.parametrize("source", IDS)
@pytest.mark.parametrize("target", IDS)
def test_state_of_another_id_is_rejected(source: str, target: str) -> None:
    state = _reset_env(source).get_state()
    env = _reset_env(target, seed=1)
    if source == target:
        env.set_state(state)
        assert env.get_state() == state
    else:
        _assert_rejected(env, state, "task variant")


def test_state_of_another_version_or_without_header_is_rejected() -> None:
    env = _reset_env("srl_gym/Reach-v0")
    snapshot = json.loads(env.get_state())
    assert snapshot["format"] == "srl_gym.state" and snapshot["task"] == "reach"
    for version in (0, 2, 99):
        _assert_rejected(env, json.dumps({**snapshot, "version": version}), f"version {version}")
    _assert_rejected(env, json.dumps(snapshot["state"]), "not an SRL Gym state snapshot")
    no_version = {k: v for k, v in snapshot.items() if k != "version"}
    _assert_rejected(env, json.dumps(no_version), "version missing")


def test_corrupted_states_are_rejected() -> None:
    env = _reset_env("srl_gym/Trace-v0")
    for _ in range(3):
        env.step(np.full(16, 0.2, np.float32))
    text = env.get_state()
    rng = np.random.default_rng(0)
    digits = [i for i, c in enumerate(text) if c.isdigit() and i > text.index('"state"')]
    for at in rng.choice(digits, 20, replace=False):
        flipped = text[:at] + str((int(text[at]) + 1) % 10) + text[at + 1 :]
        try:
            env.set_state(flipped)
        except srl_gym.InvalidStateError as e:
            assert "corrupted" in str(e) or "JSON" in str(e), e
        # Accepted only if the edit parses to the very same state (a last digit beyond f64 precision).
        assert env.get_state() == text
    for cut in (1, len(text) // 3, len(text) - 1):
        _assert_rejected(env, text[:cut], "JSON")
    _assert_rejected(env, "[]", "JSON object expected")
    with pytest.raises(TypeError):
        env.set_state(json.loads(text))  # a dict, not the JSON text
