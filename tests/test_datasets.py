"""Expert datasets (srl_gym.datasets, `srl-gym collect`): counts, shapes, dtypes, metadata, the recovered env,
and that the same seeds give the same dataset. Skipped where Minari (with h5py) is not installed."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("minari")
pytest.importorskip("h5py")

import srl_gym
from srl_gym import cli, datasets

ENV = "srl_gym/Reach-v0"
SEED = 3


@pytest.fixture(scope="module")
def dataset_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "reach"
    argv = ["collect", "--policy", "expert", "--env", ENV, "--control-mode", "joint_delta"]
    assert cli.main([*argv, "--episodes", "2", "--seed", str(SEED), "--out", str(out), "--no-progress"]) == 0
    return out


def _reset_and_step_info_keys_match() -> bool:
    env = gym.make(ENV)
    obs, reset_info = env.reset(seed=SEED)
    step_info = env.step(srl_gym.ExpertPolicy(env, seed=SEED).predict(obs)[0])[4]
    env.close()
    return datasets._same_keys(reset_info, step_info)


def test_counts_shapes_dtypes(dataset_dir):
    ds = datasets.load(dataset_dir)
    assert ds.total_episodes == 2
    episodes = list(ds.iterate_episodes())
    assert ds.total_steps == sum(len(ep.actions) for ep in episodes)
    for ep in episodes:
        n = len(ep.actions)
        assert n > 10
        assert ep.observations.shape == (n + 1, 136) and ep.observations.dtype == np.float32
        assert ep.actions.shape == (n, 16) and ep.actions.dtype == np.float32
        assert ep.rewards.shape == (n,) and ep.terminations.shape == (n,) and ep.truncations.shape == (n,)
        assert ep.terminations.dtype == bool and ep.truncations.dtype == bool
        assert ep.terminations[-1] or ep.truncations[-1]
        assert not (ep.terminations[:-1].any() or ep.truncations[:-1].any())
        assert np.all(np.abs(ep.actions) <= 1.0)
    obs, actions = datasets.to_arrays(ds)
    assert obs.shape == (ds.total_steps, 136) and actions.shape == (ds.total_steps, 16)
    np.testing.assert_array_equal(obs[: len(episodes[0].actions)], episodes[0].observations[:-1])


def test_metadata_and_description(dataset_dir):
    ds = datasets.load(dataset_dir / "data")  # the data/ folder itself loads too
    meta = ds.storage.metadata
    col = meta["srl_gym_collection"]
    assert col["episode_seeds"] == [SEED, SEED + 1] and col["control_mode"] == "joint_delta"
    assert set(col["versions"]) == {"srl-gym", "gymnasium", "minari"}
    assert col["versions"]["gymnasium"] == gym.__version__
    assert [ep.id for ep in ds.iterate_episodes()] == [0, 1]
    recorded = _reset_and_step_info_keys_match()
    assert col["record_infos"] is recorded
    assert ("Infos are NOT recorded" in meta["description"]) is not recorded
    ep = next(ds.iterate_episodes())
    assert (ep.infos is not None and len(ep.infos) > 0) is recorded


def test_recover_environment_reproduces_first_observation(dataset_dir):
    ds = datasets.load(dataset_dir)
    env = ds.recover_environment()
    assert env.spec.id == ENV and env.spec.kwargs["control_mode"] == "joint_delta"
    obs, _ = env.reset(seed=SEED)
    np.testing.assert_array_equal(obs, next(ds.iterate_episodes()).observations[0])
    env.close()


def test_same_seed_same_actions(dataset_dir, tmp_path):
    again = datasets.collect(ENV, episodes=1, seed=SEED, out=tmp_path / "again", progress=False)
    first = next(datasets.load(dataset_dir).iterate_episodes())
    np.testing.assert_array_equal(next(again.iterate_episodes()).actions, first.actions)
    other = datasets.collect(ENV, episodes=1, seed=SEED + 10, out=tmp_path / "other", progress=False)
    assert not np.array_equal(next(other.iterate_episodes()).observations[0], first.observations[0])


def test_minari_root_and_id(tmp_path, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    ds = datasets.collect(ENV, episodes=1, seed=0, dataset_id="srl_gym/reach/test-v0", progress=False)
    assert (tmp_path / "srl_gym" / "reach" / "test-v0" / "data").is_dir()
    loaded = datasets.load("srl_gym/reach/test-v0")
    assert loaded.total_steps == ds.total_steps


class _StepKeysAtReset(gym.Wrapper):
    """Reports at reset a copy of a step's info and an always-present ``failure`` (``None`` unless the
    episode failed), as srl_gym will once reset and step share their keys."""

    def __init__(self, env: gym.Env, template: dict) -> None:
        super().__init__(env)
        self.template = template

    def reset(self, **kwargs):
        obs, _ = self.env.reset(**kwargs)
        return obs, copy.deepcopy(self.template)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {"failure": None, **info}


def test_infos_recorded_when_keys_match(tmp_path, monkeypatch):
    make = gym.make
    probe = make(ENV)
    probe.reset(seed=0)
    template = {**probe.step(np.zeros(16, np.float32))[4], "failure": None}  # an optional string key
    probe.close()
    monkeypatch.setattr(
        datasets.gym, "make", lambda env_id, **kw: _StepKeysAtReset(make(env_id, **kw), template)
    )
    ds = datasets.collect(ENV, episodes=1, seed=0, out=tmp_path / "infos", progress=False)
    assert ds.storage.metadata["srl_gym_collection"]["record_infos"] is True
    ep = next(ds.iterate_episodes())
    n = len(ep.actions)
    assert set(ep.infos) == set(template)
    assert ep.infos["stage"].shape == (n + 1,) and ep.infos["grasp_forces"].shape == (n + 1, 4, 3)
    assert (
        ep.infos["stage_name"].dtype.kind == "S"
        and ep.infos["stage_name"][0].decode() == template["stage_name"]
    )
    assert set(ep.infos["reward_terms"]) == set(template["reward_terms"])
    assert ep.infos["failure"][0] == b""


def test_info_key_check_sees_missing_and_nested_keys():
    # Minari's record_infos needs one key structure over the episode: the check behind collect's
    # automatic choice (and its ValueError when record_infos=True is forced on differing keys).
    same = {"a": 1.0, "terms": {"x": 0.0, "y": 0.0}}
    assert datasets._same_keys(same, {"a": 2.0, "terms": {"x": 1.0, "y": 1.0}})
    assert not datasets._same_keys(same, {"terms": {"x": 0.0, "y": 0.0}})
    assert not datasets._same_keys(same, {"a": 1.0, "terms": {"x": 0.0}})
    assert not datasets._same_keys(same, {"a": 1.0, "b": 0.0, "terms": {"x": 0.0, "y": 0.0}})


def test_bad_arguments(dataset_dir, tmp_path):
    with pytest.raises(FileExistsError, match="already exists"):
        datasets.collect(ENV, episodes=1, out=dataset_dir, progress=False)
    with pytest.raises(ValueError, match="policy must be one of"):
        datasets.collect(ENV, episodes=1, out=tmp_path / "p", policy="random", progress=False)
    with pytest.raises(ValueError, match="episodes must be"):
        datasets.collect(ENV, episodes=0, out=tmp_path / "e", progress=False)
    with pytest.raises(FileNotFoundError, match="neither a dataset folder"):
        datasets.load(tmp_path / "missing")
