"""Behaviour cloning and DAgger (srl_gym.imitation) and `srl-gym evaluate --policy model.zip`: a few
gradient steps each, the loss falls, the model saves as an SB3 PPO zip and loads, DAgger's labels are the
expert's actions on the visited observations. Skipped without Minari (h5py) or Stable-Baselines3."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch

pytest.importorskip("minari")
pytest.importorskip("h5py")
pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO

import srl_gym
from srl_gym import cli, datasets, imitation

ENV = "srl_gym/Reach-v0"
SMALL = dict(net_arch=(32, 32), batch_size=64)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "reach"
    return datasets.collect(ENV, episodes=2, seed=0, out=out, progress=False)


def test_bc_loss_falls_and_model_round_trips(dataset, tmp_path):
    model, losses = imitation.behaviour_cloning(dataset, ENV, batches=40, learning_rate=3e-3, seed=0, **SMALL)
    assert len(losses) == 40
    assert np.mean(losses[-5:]) < 0.5 * np.mean(losses[:5])
    obs, _ = datasets.to_arrays(dataset)
    extractor = model.policy.features_extractor
    assert isinstance(extractor, imitation.NormalizingExtractor)
    np.testing.assert_allclose(extractor.mean.numpy()[: obs.shape[1]], obs.mean(0), rtol=1e-4, atol=1e-5)
    path = tmp_path / "bc.zip"
    model.save(path)
    loaded = PPO.load(path, device="cpu")
    np.testing.assert_array_equal(loaded.policy.features_extractor.std.numpy(), extractor.std.numpy())
    np.testing.assert_array_equal(
        loaded.predict(obs[:64], deterministic=True)[0], model.predict(obs[:64], deterministic=True)[0]
    )


def test_relative_features_are_point_minus_tcp_and_old_zips_still_load(dataset, tmp_path):
    obs, _ = datasets.to_arrays(dataset)
    env = gym.make(ENV)
    layout = env.unwrapped.observation_layout
    env.close()
    pairs = imitation.relative_indices(layout)
    assert len(pairs) == len(imitation.RELATIVE_FIELDS) == 8
    goal, tcp = layout["goal/main"][0], layout["main/tool_pos"][0]
    assert pairs[0] == [goal, tcp]
    x = imitation.with_relative(torch.as_tensor(obs[:5]), torch.as_tensor(pairs)).numpy()
    assert x.shape == (5, obs.shape[1] + 24)
    np.testing.assert_allclose(
        x[:, obs.shape[1] : obs.shape[1] + 3], obs[:5, goal : goal + 3] - obs[:5, tcp : tcp + 3]
    )
    model, _ = imitation.behaviour_cloning(dataset, ENV, batches=2, seed=0, **SMALL)
    extractor = model.policy.features_extractor
    assert extractor.features_dim == obs.shape[1] + 24
    # the normalisation statistics are those of the relative features over the data
    full = imitation.with_relative(torch.as_tensor(obs), torch.as_tensor(pairs)).double().numpy()
    np.testing.assert_allclose(extractor.mean.numpy(), full.mean(0), rtol=1e-4, atol=1e-5)
    raw, _ = imitation.behaviour_cloning(dataset, ENV, batches=2, seed=0, features="raw", **SMALL)
    assert raw.policy.features_extractor.features_dim == obs.shape[1]
    raw.save(tmp_path / "raw.zip")
    loaded = PPO.load(tmp_path / "raw.zip", device="cpu")
    assert loaded.policy.features_extractor.features_dim == obs.shape[1]
    with pytest.raises(ValueError, match="features must be one of"):
        imitation.behaviour_cloning(dataset, ENV, batches=1, features="polar")
    with pytest.raises(ValueError, match="relative pairs must index"):
        imitation.NormalizingExtractor(env.observation_space, relative=[[134, 0]])


def test_inputs_limit_the_network_to_some_fields_and_their_relative_features(dataset, tmp_path):
    obs, _ = datasets.to_arrays(dataset)
    env = gym.make(ENV)
    layout = env.unwrapped.observation_layout
    env.close()
    n = obs.shape[1]
    inputs = ["secondary/tool_pos", "goal/secondary", "grasp/flags"]
    keep = imitation.input_indices(layout, inputs, imitation.relative_indices(layout), kinematic=False)
    fields = sorted(i for name in inputs for i in range(*layout[name]))
    # the four secondary pairs (goal, right hand, left hand, tube − secondary TCP) follow the main's four
    assert keep == fields + list(range(n + 12, n + 24))
    model, _ = imitation.behaviour_cloning(dataset, ENV, batches=20, seed=0, inputs=inputs, **SMALL)
    extractor = model.policy.features_extractor
    assert extractor.features_dim == len(keep)
    full = imitation.with_relative(torch.as_tensor(obs), extractor.pairs).double().numpy()
    np.testing.assert_allclose(extractor.mean.numpy(), full[:, keep].mean(0), rtol=1e-4, atol=1e-5)
    # a field left out does not move the action; a kept one does
    probe = np.repeat(obs[10:11], 2, axis=0)
    a, b = layout["avatar/channels"]
    probe[1, a:b] += 0.3

    def act(o):
        return model.predict(o, deterministic=True)[0]

    np.testing.assert_array_equal(act(probe[0]), act(probe[1]))
    a, b = layout["secondary/tool_pos"]
    probe[1, a:b] += 0.3
    assert np.abs(act(probe[0]) - act(probe[1])).max() > 1e-4
    model.save(tmp_path / "inputs.zip")
    loaded = PPO.load(tmp_path / "inputs.zip", device="cpu")
    np.testing.assert_array_equal(
        loaded.predict(obs[:32], deterministic=True)[0], model.predict(obs[:32], deterministic=True)[0]
    )
    with pytest.raises(ValueError, match="inputs must name observation fields"):
        imitation.behaviour_cloning(dataset, ENV, batches=1, inputs=["secondary/elbow"])
    with pytest.raises(ValueError, match="keep must list distinct"):
        imitation.NormalizingExtractor(env.observation_space, keep=[0, 0])


def test_kinematic_features_are_the_joint_target_tcp_lag_and_load_standalone(dataset, tmp_path):
    """Per arm: TCP(joint targets) − measured TCP (world axes) and sub-goal − TCP(joint targets), from
    the observation alone, checked against ``srl_gym.Gen3`` forward kinematics."""
    env = gym.make(ENV)
    obs, _ = env.reset(seed=1)
    for _ in range(5):
        obs, *_ = env.step(env.action_space.sample())
    layout = env.unwrapped.observation_layout
    env.close()
    chain = imitation.kinematic_chain(layout)
    gen3 = srl_gym.Gen3()
    got = imitation.with_kinematic(torch.as_tensor(obs[None]), chain).numpy()[0]
    assert got.shape == (12,)
    for a, arm in enumerate(("main", "secondary")):
        s, lim, tgt = (layout[f"{arm}/{f}"][0] for f in ("q_sincos", "q_limited", "joint_target"))
        q = np.zeros(7)
        q[0::2] = np.arctan2(obs[s : s + 8 : 2], obs[s + 1 : s + 8 : 2])
        q[1::2] = obs[lim : lim + 3]
        measured, commanded = gen3.forward_kinematics(q), gen3.forward_kinematics(obs[tgt : tgt + 7])
        r6 = obs[layout[f"{arm}/tool_rot6"][0] :][:6]
        world_tool = np.stack([r6[:3], r6[3:], np.cross(r6[:3], r6[3:])], 1)
        lag = world_tool @ measured[:3, :3].T @ (commanded[:3, 3] - measured[:3, 3])
        tool, goal = (obs[layout[k][0] :][:3] for k in (f"{arm}/tool_pos", f"goal/{arm}"))
        np.testing.assert_allclose(got[6 * a : 6 * a + 3], lag, atol=1e-5)
        np.testing.assert_allclose(got[6 * a + 3 : 6 * a + 6], goal - tool - lag, atol=1e-5)
    model, _ = imitation.behaviour_cloning(dataset, ENV, batches=2, seed=0, features="kinematic", **SMALL)
    assert model.policy.features_extractor.features_dim == len(obs) + 24 + 12
    model.save(tmp_path / "kin.zip")
    loaded = PPO.load(tmp_path / "kin.zip", device="cpu")
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


def test_bc_nll_on_arrays_and_bad_arguments(dataset):
    obs, actions = datasets.to_arrays(dataset)
    _, losses = imitation.behaviour_cloning((obs, actions), ENV, loss="nll", batches=30, seed=1, **SMALL)
    assert np.mean(losses[-5:]) < np.mean(losses[:5])
    with pytest.raises(ValueError, match="loss must be one of"):
        imitation.behaviour_cloning((obs, actions), ENV, loss="l1", batches=1)
    with pytest.raises(ValueError, match="need"):
        imitation.behaviour_cloning((obs, actions[:-1]), ENV, batches=1)
    with pytest.raises(ValueError, match="channel_weights must be 16 values"):
        imitation.behaviour_cloning((obs, actions), ENV, batches=1, channel_weights=[1.0] * 15)
    # weight 0 on every channel: nothing to fit, the loss is exactly 0
    _, zero = imitation.behaviour_cloning((obs, actions), ENV, batches=3, channel_weights=[0.0] * 16, **SMALL)
    assert zero == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="beta must be in"):
        imitation.dagger(ENV, beta=[1.5], rounds=1)


def test_same_seed_same_model(dataset):
    a, la = imitation.behaviour_cloning(dataset, ENV, batches=5, seed=7, **SMALL)
    b, lb = imitation.behaviour_cloning(dataset, ENV, batches=5, seed=7, **SMALL)
    assert la == lb
    for (name, x), (_, y) in zip(a.policy.state_dict().items(), b.policy.state_dict().items(), strict=True):
        assert torch.equal(x, y), name


def test_one_dagger_round_labels_visited_steps_with_the_expert(dataset):
    obs0, _ = datasets.to_arrays(dataset)
    seed = 100
    result = imitation.dagger(
        ENV,
        rounds=1,
        episodes_per_round=1,
        beta=[0.0],
        initial_data=dataset,
        batches_per_round=10,
        seed=seed,
        **SMALL,
    )
    (r,) = result.rounds
    assert r["seeds"] == [seed] and r["expert_steps"] == 0 and r["steps"] > 0
    assert r["dataset_size"] == len(obs0) + r["steps"] == len(result.observations) == len(result.labels)
    np.testing.assert_array_equal(result.observations[: len(obs0)], obs0)
    visited, labels = result.observations[len(obs0) :], result.labels[len(obs0) :]
    env = gym.make(ENV)
    first, _ = env.reset(seed=seed)
    np.testing.assert_array_equal(visited[0], first)
    expert = srl_gym.ExpertPolicy(env, seed=seed)
    expected = np.stack([expert.predict(o)[0] for o in visited])
    env.close()
    np.testing.assert_array_equal(labels, expected)


def test_dagger_on_round_can_stop_and_reset_options_pick_the_stage():
    seen = []

    def on_round(record, model):
        seen.append((record["round"], model))
        return False  # stop after the first round

    result = imitation.dagger(
        "srl_gym/Assembly-v0",
        rounds=3,
        episodes_per_round=1,
        batches_per_round=2,
        seed=3,
        on_round=on_round,
        reset_options=[{"stage": 7}],  # a list: episode k uses entry k % len
        epochs_per_round=0.5,
        **SMALL,
    )
    assert [r for r, _ in seen] == [0] and len(result.rounds) == 1 and seen[0][1] is result.model
    # epochs_per_round: at least half a pass over the aggregate (more than the 2-batch floor)
    (r,) = result.rounds
    assert r["batches"] == max(2, int(np.ceil(0.5 * r["dataset_size"] / SMALL["batch_size"]))) > 2
    env = gym.make("srl_gym/Assembly-v0")
    first, info = env.reset(seed=3, options={"stage": 7})
    env.close()
    assert info["stage"] == 7
    np.testing.assert_array_equal(result.observations[0], first)


def test_cli_bc_then_evaluate_writes_json(dataset, tmp_path):
    folder = tmp_path / "ds"
    assert cli.main(["collect", "--env", ENV, "--episodes", "1", "--out", str(folder), "--no-progress"]) == 0
    model = tmp_path / "bc.zip"
    assert cli.main(["bc", "--dataset", str(folder), "--batches", "3", "--out", str(model)]) == 0
    out = tmp_path / "eval.json"
    argv = ["evaluate", "--policy", str(model), "--env", ENV, "--episodes", "1", "--seed", "5"]
    assert cli.main([*argv, "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["summary"]["episodes"] == 1 and result["summary"]["env"] == ENV
    (episode,) = result["episodes"]
    assert episode["seed"] == 5 and episode["length"] > 0
    assert 2 <= episode["furthest_stage"] <= 8 and episode["inference_s_per_step"] > 0
    assert result["summary"]["furthest_stage_max"] == episode["furthest_stage"]


def test_load_model_falls_back_to_the_class_named_in_the_zip(tmp_path):
    from stable_baselines3 import TD3

    from srl_gym.evaluate import load_model

    env = gym.make(ENV)
    TD3("MlpPolicy", env, policy_kwargs=dict(net_arch=[8]), buffer_size=10, device="cpu").save(
        tmp_path / "td3"
    )
    env.close()
    assert type(load_model(str(tmp_path / "td3.zip"))) is TD3
    with pytest.raises(ValueError, match="could not load"):
        load_model(str(tmp_path / "missing.zip"))


def test_memoryless_stages_label_with_an_expert_reset_before_each_label():
    """In the listed stages every label is what a just-reset expert says on that observation alone."""
    env = gym.make("srl_gym/Trace-v0", control_mode="ee_delta", max_episode_steps=25)
    obs, _ = env.reset(seed=0)
    model = imitation.make_model("srl_gym/Trace-v0", obs[None], "ee_delta", net_arch=(8,))
    expert = srl_gym.ExpertPolicy(env, seed=0)
    rng = np.random.default_rng(0)
    visited, labels, _, _, _ = imitation._mixture_episode(
        env, expert, model, 0.5, 0, rng, None, frozenset({3, 4, 5, 6})
    )
    assert len(visited) == 25
    fresh = srl_gym.ExpertPolicy(env, seed=0)
    expected = []
    for o in visited:
        fresh.reset()
        expected.append(fresh.predict(o)[0])
    env.close()
    np.testing.assert_array_equal(np.stack(labels), np.stack(expected))
    with pytest.raises(ValueError, match="memoryless_stages must be stages"):
        imitation.dagger(ENV, rounds=1, memoryless_stages=[9])
    with pytest.raises(ValueError, match="reset_options must not be an empty list"):
        imitation.dagger(ENV, rounds=1, reset_options=[])


def test_env_kwargs_and_tracing_options_reach_the_mixture_and_its_labeller():
    """``env_kwargs`` build the mixture's env (here perturbed: its first observation is the perturbed
    env's reset, not the plain one's), and ``expert_options`` the labelling expert (its labels are a
    fresh expert's with those options, reset before each label in the memoryless stages)."""
    trace, seed, options = "srl_gym/Trace-v0", 7, {"options": {"orientation_catch_up": 0.01}}
    result = imitation.dagger(
        trace,
        rounds=1,
        episodes_per_round=1,
        batches_per_round=2,
        seed=seed,
        control_mode="ee_delta",
        memoryless_stages=(3, 4, 5, 6),
        expert_options=options,
        env_kwargs={"perturbation": "mild"},
        **SMALL,
    )
    mild = gym.make(trace, control_mode="ee_delta", perturbation="mild")
    plain = gym.make(trace, control_mode="ee_delta")
    np.testing.assert_array_equal(result.observations[0], mild.reset(seed=seed)[0])
    assert not np.array_equal(result.observations[0], plain.reset(seed=seed)[0])
    fresh = srl_gym.ExpertPolicy(mild, seed=seed, **options)
    for row in range(0, len(result.observations), 97):
        fresh.reset()
        np.testing.assert_array_equal(result.labels[row], fresh.predict(result.observations[row])[0])
    with pytest.raises(ValueError, match="expert=None"):
        imitation.dagger(trace, expert=fresh, rounds=1, expert_options=options)
