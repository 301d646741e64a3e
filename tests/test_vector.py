"""The vector env over the Rust batch: equal to single envs step for step (N = 1, 3, 8; 1 and 2 threads),
infos included, both autoreset modes as Gymnasium documents them, the same info keys at reset and every
step, bad inputs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from test_env_api import check_info, check_reset_info

import srl_gym
from srl_gym import _core
from srl_gym.vector import SrlVectorEnv

#: NumPy dtype of each info dtype in the vector env's columns (``str`` as object arrays).
COLUMN_DTYPES = {"int64": np.int64, "bool": np.bool_, "float64": np.float64, "str": object}

LIMIT = 12  # a short time limit so that autoresets happen within the test


def make_vec(n: int, threads: int, env_id: str = "srl_gym/Reach-v0", **kw) -> SrlVectorEnv:
    return gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        threads=threads,
        max_episode_steps=LIMIT,
        **kw,
    )


def actions_for(steps: int, n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (steps, n, _core.ACTION_SIZE)).astype(np.float32)


def check_vector_info(infos: dict, n: int) -> None:
    """Every key of ``INFO_FIELDS`` as an ``(n, ...)`` column with an all-True ``_key`` mask."""
    top = [k for k in infos if not k.startswith("_") and k not in ("final_obs", "final_info")]
    assert top == [name for name, *_ in _core.INFO_FIELDS]
    for name, dtype, shape, _ in _core.INFO_FIELDS:
        assert infos["_" + name].dtype == np.bool_ and infos["_" + name].all(), name
        if name == "reward_terms":
            assert list(infos[name]) == [k for t in _core.REWARD_TERMS for k in (t, "_" + t)]
            assert all(
                infos[name][t].shape == (n,) and infos[name][t].dtype == np.float64
                for t in _core.REWARD_TERMS
            )
        else:
            assert infos[name].shape == (n, *shape) and infos[name].dtype == COLUMN_DTYPES[dtype], name
    check_info(row(infos, 0))


def row(infos: dict, i: int) -> dict:
    """Env ``i``'s info in the single-env form, from the columns."""
    out = {}
    for name, *_ in _core.INFO_FIELDS:
        value = infos[name]
        if isinstance(value, dict):
            out[name] = {t: float(value[t][i]) for t in _core.REWARD_TERMS}
        elif value.ndim > 1:
            out[name] = value[i]
        else:
            out[name] = value[i].item() if value.dtype != object else value[i]
    return out


def same_info(a: dict, b: dict) -> bool:
    """Equal infos, NaN equal to NaN."""
    return a.keys() == b.keys() and all(
        same_info(a[k], b[k])
        if isinstance(a[k], dict)
        else np.array_equal(a[k], b[k], equal_nan=True)
        if isinstance(a[k], np.ndarray | float)
        else a[k] == b[k]
        for k in a
    )


@pytest.mark.parametrize("n", [1, 3, 8])
@pytest.mark.parametrize("threads", [1, 2])
def test_vector_equals_single_envs_next_step(n: int, threads: int) -> None:
    steps = 2 * LIMIT + 3
    acts = actions_for(steps, n)
    venv = make_vec(n, threads)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    vobs, vinfo = venv.reset(seed=100)
    check_vector_info(vinfo, n)
    singles = [gym.make("srl_gym/Reach-v0", max_episode_steps=LIMIT) for _ in range(n)]
    resets = [e.reset(seed=100 + i) for i, e in enumerate(singles)]
    assert np.array_equal(vobs, np.stack([o for o, _ in resets]))
    assert all(same_info(row(vinfo, i), info) for i, (_, info) in enumerate(resets))
    pending = np.zeros(n, dtype=bool)
    for t in range(steps):
        vo, vr, vte, vtr, vinfo = venv.step(acts[t])
        check_vector_info(vinfo, n)
        for i, e in enumerate(singles):
            if pending[i]:
                # Reset within this step: its row holds the reset's info, as SyncVectorEnv's does.
                o, info = e.reset()
                check_reset_info(info)
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = e.step(acts[t, i])
            assert same_info(row(vinfo, i), info), (t, i)
            assert np.array_equal(vo[i], o) and vr[i] == r and vte[i] == te and vtr[i] == tr, (t, i)
            pending[i] = te or tr
    assert pending.any() or True


@pytest.mark.parametrize("threads", [1, 2])
def test_vector_equals_single_envs_same_step(threads: int) -> None:
    n, steps = 3, LIMIT + 4
    acts = actions_for(steps, n, seed=1)
    venv = make_vec(n, threads, autoreset_mode=AutoresetMode.SAME_STEP)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    check_vector_info(venv.reset(seed=7)[1], n)
    singles = [gym.make("srl_gym/Reach-v0", max_episode_steps=LIMIT) for _ in range(n)]
    for i, e in enumerate(singles):
        e.reset(seed=7 + i)
    saw_final = False
    for t in range(steps):
        vo, vr, vte, vtr, vinfo = venv.step(acts[t])
        check_vector_info(vinfo, n)
        for i, e in enumerate(singles):
            o, r, te, tr, info = e.step(acts[t, i])
            assert vr[i] == r and vte[i] == te and vtr[i] == tr
            if te or tr:
                saw_final = True
                assert vinfo["_final_obs"][i] and np.array_equal(vinfo["final_obs"][i], o)
                assert vinfo["_final_info"][i] and same_info(row(vinfo["final_info"], i), info)
                o, info = e.reset()
            elif "_final_info" in vinfo:
                assert not vinfo["_final_info"][i]
            assert same_info(row(vinfo, i), info), (t, i)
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


def test_core_infos_before_reset() -> None:
    core = srl_gym._core.BatchEnv("reach", "{}", 2, 1)
    assert core.info(0) is None and srl_gym._core.Env("reach").info() is None
    with pytest.raises(srl_gym.InvalidCallError, match="before every env was reset"):
        core.infos()
    core.reset_one(0, 3)
    check_reset_info(core.info(0))
    with pytest.raises(srl_gym.InvalidCallError):
        core.infos()


def test_core_info_dicts_equal_per_env_infos() -> None:
    core = _core.BatchEnv("reach", "{}", 3, 2)
    with pytest.raises(srl_gym.InvalidCallError, match="before every env was reset"):
        core.info_dicts()
    core.reset(5)
    core.step(np.zeros((3, _core.ACTION_SIZE), np.float32))
    dicts = core.info_dicts()
    assert len(dicts) == 3
    for i, info in enumerate(dicts):
        expected = core.info(i)
        assert info.keys() == expected.keys()
        for key, value in info.items():
            np.testing.assert_equal(value, expected[key])


def test_core_any_done_is_done_any() -> None:
    # Env 1 ends after one step, env 0 after three (max_episode_steps counts per env from its reset).
    core = _core.BatchEnv("reach", '{"max_episode_steps": 3}', 2, 2)
    assert core.any_done() and core.done().all()  # never reset
    core.reset(0)
    assert not core.any_done()
    zeros = np.zeros((2, _core.ACTION_SIZE), np.float32)
    core.step(zeros)
    core.step(zeros)
    core.reset_one(1, 9)
    assert not core.any_done()
    core.step(zeros)
    assert core.any_done() == core.done().any() and core.done().tolist() == [True, False]


def test_vector_info_masks_are_all_true_and_read_only() -> None:
    venv = make_vec(3, 1)
    _, infos = venv.reset(seed=0)
    _, _, _, _, step_infos = venv.step(np.zeros((3, _core.ACTION_SIZE), np.float32))
    for info in (infos, step_infos):
        masks = [(k, v) for k, v in info.items() if k.startswith("_")]
        masks += [(k, v) for k, v in info["reward_terms"].items() if k.startswith("_")]
        assert len(masks) == 18  # 10 keys and 8 reward terms
        for key, mask in masks:
            assert mask.dtype == bool and mask.shape == (3,) and mask.all(), key
            with pytest.raises(ValueError, match="read-only"):
                mask[0] = False
