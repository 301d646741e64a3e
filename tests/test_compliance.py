"""The ``compliance=`` keyword (docs/compliance.md): "none" is the default env bit for bit, presets
and fields, errors naming the field and its range, a yielding gripper under pushes, a restored
admittance episode that continues identically, and determinism per seed."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401  (registers the ids)
from srl_gym import _core
from srl_gym.expert import ExpertPolicy

PUSHES = {"tube_impulse_rate": 3.0, "tube_impulse_force": 40.0, "tube_impulse_duration": 0.3}


def _expert_run(env: gym.Env, steps: int, seed: int = 3) -> list[tuple[bytes, float, bytes]]:
    policy = ExpertPolicy(env.unwrapped, seed=0)
    obs, _ = env.reset(seed=seed)
    out = []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy.predict(obs)[0])
        out.append((obs.tobytes(), reward, np.asarray(info["grasp_forces"]).tobytes()))
        if terminated or truncated:
            break
    return out


def _main_offset(env: gym.Env) -> np.ndarray:
    import json

    state = json.loads(env.unwrapped.get_state())["state"]
    return np.array(state["compliance"]["arms"][0]["offset"])


def test_default_and_none_are_the_position_controlled_env() -> None:
    plain = gym.make("srl_gym/Trace-v0")
    none = gym.make("srl_gym/Trace-v0", compliance="none")
    assert plain.unwrapped.config == none.unwrapped.config
    assert plain.unwrapped.config["compliance"]["enabled"] is False
    assert _expert_run(plain, 60) == _expert_run(none, 60)
    assert "compliance" not in plain.unwrapped.get_state()


def test_preset_and_fields() -> None:
    env = gym.make("srl_gym/Trace-v0", compliance="admittance")
    c = env.unwrapped.config["compliance"]
    assert c["enabled"] and c["arms"] == "main" and c["stages"] == [3, 6]
    env = gym.make("srl_gym/Trace-v0", compliance={"stiffness": 250.0, "arms": "both"})
    c = env.unwrapped.config["compliance"]
    assert c["enabled"] and c["stiffness"] == 250.0 and c["arms"] == "both"


@pytest.mark.parametrize(
    ("value", "words"),
    [
        ("soft", ["compliance", "admittance"]),
        (3, ["compliance", "dict of fields"]),
        ({"virtual_mass": -1.0}, ["compliance.virtual_mass", "(0, 100] kg"]),
        ({"max_offset": 1.0}, ["compliance.max_offset", "(0, 0.1] m"]),
        ({"stages": [1, 6]}, ["compliance.stages", "3 <= first <= last <= 6"]),
        ({"arms": "left"}, ["compliance.arms", '"both"']),
        ({"mass": 1.0}, ["compliance.mass", "virtual_mass"]),
    ],
)
def test_bad_values_name_the_field(value: object, words: list[str]) -> None:
    with pytest.raises(ValueError) as e:
        gym.make("srl_gym/Trace-v0", compliance=value)
    for w in words:
        assert w in str(e.value), str(e.value)


def test_the_gripper_yields_under_pushes_within_its_bound() -> None:
    env = gym.make("srl_gym/Trace-v0", compliance="admittance", perturbation=PUSHES)
    bound = env.unwrapped.config["compliance"]["max_offset"]
    policy = ExpertPolicy(env.unwrapped, seed=0)
    obs, _ = env.reset(seed=1)
    assert np.all(_main_offset(env) == 0.0)
    largest = 0.0
    for _ in range(150):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        largest = max(largest, float(np.linalg.norm(_main_offset(env))))
        if terminated or truncated:
            break
    assert 1e-3 < largest <= bound + 1e-12


def test_a_restored_episode_continues_identically() -> None:
    a = gym.make("srl_gym/Trace-v0", compliance="admittance", perturbation=PUSHES)
    b = gym.make("srl_gym/Trace-v0", compliance="admittance", perturbation=PUSHES)
    policy = ExpertPolicy(a.unwrapped, seed=0)
    obs, _ = a.reset(seed=2)
    b.reset(seed=9)
    for _ in range(50):
        obs, *_ = a.step(policy.predict(obs)[0])
    b.unwrapped.set_state(a.unwrapped.get_state())
    assert b.unwrapped.get_state() == a.unwrapped.get_state()
    action = policy.predict(obs)[0]
    for _ in range(20):
        ra, rb = a.step(action), b.step(action)
        assert ra[0].tobytes() == rb[0].tobytes() and ra[1] == rb[1]
    plain = gym.make("srl_gym/Trace-v0")
    plain.reset(seed=2)
    with pytest.raises(_core.InvalidStateError, match="compliance"):
        plain.unwrapped.set_state(a.unwrapped.get_state())


def test_the_same_seed_gives_the_same_episode() -> None:
    make = lambda: gym.make("srl_gym/Trace-v0", compliance="admittance", perturbation=PUSHES)  # noqa: E731
    assert _expert_run(make(), 80, seed=4) == _expert_run(make(), 80, seed=4)


def test_cli_evaluate_with_compliance_records_it(tmp_path) -> None:
    """``srl-gym evaluate --compliance`` runs the env with it (a preset or a JSON object of fields) and
    records it in the summary; a bad value raises before any episode, naming the option."""
    import json

    from srl_gym import evaluate
    from srl_gym.cli import main

    out = tmp_path / "eval.json"
    argv = ["evaluate", "--policy", "zero", "--env", "srl_gym/Reach-v0", "--episodes", "1", "--seed", "3"]
    assert main([*argv, "--compliance", '{"stiffness": 300}', "--json", str(out)]) == 0
    summary = json.loads(out.read_text())["summary"]
    assert summary["compliance"] == {"stiffness": 300}
    assert main([*argv, "--json", str(out)]) == 0
    assert "compliance" not in json.loads(out.read_text())["summary"]
    assert evaluate.compliance_arg("admittance") == "admittance"
    with pytest.raises(ValueError, match="--compliance"):
        evaluate.compliance_arg("{not json")
    with pytest.raises(ValueError, match="compliance"):
        main([*argv, "--compliance", "springy"])
