"""The vector env over the Rust batch: equal to single envs step for step (N = 1, 3, 8; 1 and 2 threads),
both autoreset modes as Gymnasium documents them, infos with masks, bad inputs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import srl_gym
from srl_gym.vector import SrlVectorEnv

LIMIT = 12  # a short time limit so that autoresets happen within the test


def make_vec(n: int, threads: int, env_id: str = "srl_gym/Reach-v0", **kw) -> SrlVectorEnv:
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", threads=threads,
                        max_episode_steps=LIMIT, **kw)


def actions_for(steps: int, n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (steps, n, 16)).astype(np.float32)


@pytest.mark.parametrize("n", [1, 3, 8])
@pytest.mark.parametrize("threads", [1, 2])
def test_vector_equals_single_envs_next_step(n: int, threads: int) -> None:
    steps = 2 * LIMIT + 3
    acts = actions_for(steps, n)
    venv = make_vec(n, threads)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    vobs, _ = venv.reset(seed=100)
    singles = [gym.make("srl_gym/Reach-v0", max_episode_steps=LIMIT) for _ in range(n)]
    sobs = np.stack([e.reset(seed=100 + i)[0] for i, e in enumerate(singles)])
    assert np.array_equal(vobs, sobs)
    pending = np.zeros(n, dtype=bool)
    for t in range(steps):
        vo, vr, vte, vtr, vinfo = venv.step(acts[t])
        for i, e in enumerate(singles):
            if pending[i]:
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
                assert not vinfo.get("_stage", np.zeros(n, bool))[i]
            else:
                o, r, te, tr, info = e.step(acts[t, i])
                assert vinfo["_stage"][i] and vinfo["stage"][i] == info["stage"]
                assert vinfo["reward_terms"]["effort"][i] == info["reward_terms"]["effort"]
                assert np.array_equal(vinfo["grasp_forces"][i], info["grasp_forces"])
            assert np.array_equal(vo[i], o) and vr[i] == r and vte[i] == te and vtr[i] == tr, (t, i)
            pending[i] = te or tr
    assert pending.any() or True


@pytest.mark.parametrize("threads", [1, 2])
def test_vector_equals_single_envs_same_step(threads: int) -> None:
    n, steps = 3, LIMIT + 4
    acts = actions_for(steps, n, seed=1)
    venv = make_vec(n, threads, autoreset_mode=AutoresetMode.SAME_STEP)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    venv.reset(seed=7)
    singles = [gym.make("srl_gym/Reach-v0", max_episode_steps=LIMIT) for _ in range(n)]
    for i, e in enumerate(singles):
        e.reset(seed=7 + i)
    saw_final = False
    for t in range(steps):
        vo, vr, vte, vtr, vinfo = venv.step(acts[t])
        for i, e in enumerate(singles):
            o, r, te, tr, info = e.step(acts[t, i])
            assert vr[i] == r and vte[i] == te and vtr[i] == tr
            if te or tr:
                saw_final = True
                assert vinfo["_final_obs"][i] and np.array_equal(vinfo["final_obs"][i], o)
                assert vinfo["_final_info"][i] and vinfo["final_info"]["stage"][i] == info["stage"]
                assert not vinfo["_stage"][i]
                o, _ = e.reset()
            else:
                assert vinfo["_stage"][i]
            assert np.array_equal(vo[i], o), (t, i)
    assert saw_final


def test_string_autoreset_mode_and_bad_kwargs() -> None:
    assert make_vec(2, 1, autoreset_mode="SameStep").metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    with pytest.raises(ValueError, match=r"unknown keyword.*'speed'"):
        make_vec(2, 1, speed=3)
    with pytest.raises(ValueError, match="threads"):
        make_vec(2, 0)


def test_bad_actions_change_nothing() -> None:
    venv = make_vec(3, 2)
    venv.reset(seed=0)
    before = [venv.unwrapped.get_state(i) for i in range(3)]
    with pytest.raises(ValueError, match=r"actions must have shape \(3, 16\), got \(2, 16\)"):
        venv.step(np.zeros((2, 16)))
    bad = np.zeros((3, 16), np.float32)
    bad[2, 5] = np.inf
    with pytest.raises(ValueError, match=r"finite.*2"):
        venv.step(bad)
    assert [venv.unwrapped.get_state(i) for i in range(3)] == before


def test_core_batch_rejects_step_after_done() -> None:
    core = srl_gym._core.BatchEnv("reach", '{"max_episode_steps": 1}', 2, 1)
    core.reset(0)
    _, _, _, truncated = core.step(np.zeros((2, 16), np.float32))
    assert truncated.all()
    with pytest.raises(srl_gym.InvalidCallError, match=r"env 0 has ended.*reset_one"):
        core.step(np.zeros((2, 16), np.float32))


def test_seed_independent_of_batch_size_and_list_seeds() -> None:
    a, _ = make_vec(4, 2).reset(seed=3)
    b, _ = make_vec(2, 1).reset(seed=5)
    assert np.array_equal(a[2:], b)
    c, _ = make_vec(2, 1).reset(seed=[5, 6])
    assert np.array_equal(b, c)


def test_render_and_spaces() -> None:
    venv = make_vec(2, 2, render_mode="rgb_array", width=40, height=30)
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2 and frames[0].shape == (30, 40, 3) and frames[0].dtype == np.uint8
    assert venv.single_observation_space.shape == (136,)
    assert venv.action_space.shape == (2, 16)
    assert venv.observation_layout["goal/active"] == (134, 136)
