"""The ``perturbation=`` keyword (docs/perturbations.md): presets and fields, errors naming the field,
determinism per seed, sensing noise that leaves the true state alone, a restored perturbed episode
that continues identically, and the command-line helpers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401  (registers the ids)
from srl_gym import evaluate, robustness
from srl_gym.expert import ExpertPolicy

ZERO = np.zeros(16, np.float32)


def _run(env: gym.Env, steps: int, seed: int = 3) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, *_ = env.step(ZERO)
        out.append(obs)
    return out


def test_default_and_none_are_the_unperturbed_env() -> None:
    plain = gym.make("srl_gym/Trace-v0")
    none = gym.make("srl_gym/Trace-v0", perturbation="none")
    assert plain.unwrapped.config["perturbation"] == none.unwrapped.config["perturbation"]
    assert all(v == 0 for v in plain.unwrapped.config["perturbation"].values())
    for a, b in zip(_run(plain, 20), _run(none, 20), strict=True):
        assert a.tobytes() == b.tobytes()
    assert "perturbation" not in plain.unwrapped.get_state()


def test_fields_over_a_preset() -> None:
    env = gym.make("srl_gym/Trace-v0", perturbation={"preset": "mild", "mocap_latency_steps": 4})
    p = env.unwrapped.config["perturbation"]
    assert p["mocap_latency_steps"] == 4
    assert p == robustness.preset("mild") | {"mocap_latency_steps": 4}
    only = gym.make("srl_gym/Trace-v0", perturbation={"hand_position_noise": 0.002}).unwrapped.config
    assert only["perturbation"] == robustness.preset("none") | {"hand_position_noise": 0.002}


@pytest.mark.parametrize(
    ("value", "named"),
    [
        ("medium", "none"),
        ({"mocap_dropout": 2.0}, "perturbation.mocap_dropout"),
        ({"sensor_noise": 1.0}, "encoder_angle_noise"),
        ({"action_latency_steps": -1}, "perturbation.action_latency_steps"),
        ({"preset": "harsh", "tube_impulse_force": -5.0}, "perturbation.tube_impulse_force"),
        ({"tube_length_spread": 0.3}, r"perturbation.tube_length_spread.*\[0, 0.2\]"),
        (3, "perturbation"),
    ],
)
def test_bad_values_raise_value_error_naming_the_allowed(value: object, named: str) -> None:
    with pytest.raises(ValueError, match=named):
        gym.make("srl_gym/Trace-v0", perturbation=value)


def test_presets_are_deterministic_per_seed_and_differ_across_seeds() -> None:
    a = _run(gym.make("srl_gym/Trace-v0", perturbation="harsh"), 30, seed=5)
    b = _run(gym.make("srl_gym/Trace-v0", perturbation="harsh"), 30, seed=5)
    c = _run(gym.make("srl_gym/Trace-v0", perturbation="harsh"), 30, seed=6)
    assert all(x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))
    assert any(x.tobytes() != y.tobytes() for x, y in zip(a, c, strict=True))


def test_encoder_noise_changes_observations_not_the_true_state() -> None:
    clean = gym.make("srl_gym/Trace-v0")
    noisy = gym.make("srl_gym/Trace-v0", perturbation={"encoder_angle_noise": 0.01})
    layout = clean.unwrapped.observation_layout
    joints = set()
    for name in ("main/q_sincos", "main/q_limited", "secondary/q_sincos", "secondary/q_limited"):
        start, length = layout[name]
        joints.update(range(start, start + length))
    for a, b in zip(_run(clean, 15), _run(noisy, 15), strict=True):
        changed = set(np.flatnonzero(a != b).tolist())
        assert changed and changed <= joints
    # The true state (info, metrics) is the same.
    assert clean.unwrapped.metrics == noisy.unwrapped.metrics


def test_a_restored_perturbed_episode_continues_identically() -> None:
    env = gym.make("srl_gym/Trace-v0", perturbation="mild")
    expert = ExpertPolicy(env, seed=0)
    obs, _ = env.reset(seed=12)
    for _ in range(25):
        obs, _, terminated, truncated, _ = env.step(expert.predict(obs)[0])
        assert not (terminated or truncated)
    saved = env.unwrapped.get_state()
    # Small actions: the episode runs on through all of them.
    actions = [np.full(16, 0.002 * (k % 3) - 0.002, np.float32) for k in range(20)]
    for a in actions:
        for channel, field in ((7, "main/gripper"), (15, "secondary/gripper")):
            a[channel] = 2 * obs[env.unwrapped.observation_layout[field][0]] - 1  # grippers stay
    first = [env.step(a)[0] for a in actions]
    other = gym.make("srl_gym/Trace-v0", perturbation="mild")
    other.reset(seed=1)
    other.unwrapped.set_state(saved)
    second = [other.step(a)[0] for a in actions]
    assert all(x.tobytes() == y.tobytes() for x, y in zip(first, second, strict=True))


def test_command_line_perturbation_argument() -> None:
    assert evaluate.perturbation_arg(None, None, None) is None
    assert evaluate.perturbation_arg("mild", None, None) == "mild"
    assert evaluate.perturbation_arg("mild", '{"mocap_dropout": 0.2}', ["action_latency_steps=2"]) == {
        "preset": "mild",
        "mocap_dropout": 0.2,
        "action_latency_steps": 2,
    }
    with pytest.raises(ValueError, match="key=value"):
        evaluate.perturbation_arg(None, None, ["mocap_dropout"])
    with pytest.raises(ValueError, match="JSON object"):
        evaluate.perturbation_arg(None, "[1]", None)


def test_robustness_grid_scales_one_family() -> None:
    mild = robustness.preset("mild")
    fields = robustness.family_fields("delays", 2.0)
    assert fields == {"preset": "none", "action_latency_steps": 2, "control_delay_substeps": 2}
    assert robustness.family_fields("mocap", 0.0) == {"preset": "none"}
    assert (
        robustness.family_fields("disturbances", 3.0)["tube_impulse_duration"]
        == mild["tube_impulse_duration"]
    )
    with pytest.raises(ValueError, match="encoders"):
        robustness.family_fields("sensors", 1.0)


def test_robustness_sweep_writes_json_and_plot(tmp_path) -> None:
    result = robustness.robustness(
        "srl_gym/Reach-v0", "zero", levels=(0.0, 1.0), families=("encoders",), episodes=1, progress=False
    )
    assert set(result["presets"]) == {"none", "mild", "harsh"}
    assert [r["level"] for r in result["families"]["encoders"]] == [0.0, 1.0]
    robustness.plot(result, tmp_path / "sweep.png")
    assert (tmp_path / "sweep.png").stat().st_size > 1000


def test_a_perturbed_env_pickles_and_continues_identically() -> None:
    import pickle

    env = gym.make("srl_gym/Trace-v0", perturbation="harsh").unwrapped
    env.reset(seed=4)
    for _ in range(5):
        env.step(ZERO)
    copy = pickle.loads(pickle.dumps(env))
    assert copy.config["perturbation"] == robustness.preset("harsh")
    for _ in range(10):
        a, b = env.step(ZERO)[0], copy.step(ZERO)[0]
        assert a.tobytes() == b.tobytes()


def test_robustness_field_sweep_over_a_preset(tmp_path) -> None:
    assert robustness.field_values("tube_length_spread=0,0.1") == ("tube_length_spread", (0.0, 0.1))
    assert robustness.field_point("mocap_latency_steps", 3.0, "mild") == {
        "preset": "mild",
        "mocap_latency_steps": 3,
    }
    for bad, named in [
        ("tube_length=0.1", "allowed: encoder_angle_noise"),
        ("tube_length_spread", "NAME=V1"),
        ("tube_length_spread=a", "numbers"),
        ("action_latency_steps=1.5", "whole numbers"),
    ]:
        with pytest.raises(ValueError, match=named):
            robustness.field_values(bad)
    with pytest.raises(ValueError, match="none"):
        robustness.robustness(
            "srl_gym/Reach-v0", "zero", families=(), fields=("mocap_dropout=0.1",), over="x"
        )
    result = robustness.robustness(
        "srl_gym/Trace-v0",
        "zero",
        families=(),
        presets=("none",),
        episodes=1,
        progress=False,
        fields=("tube_length_spread=0,0.2",),
        over="mild",
    )
    sweep = result["fields"]["tube_length_spread"]
    assert sweep["over"] == "mild"
    assert [r["value"] for r in sweep["rows"]] == [0.0, 0.2]
    assert sweep["rows"][1]["perturbation"] == {"preset": "mild", "tube_length_spread": 0.2}
    robustness.plot(result, tmp_path / "fields.png")
    assert (tmp_path / "fields.png").stat().st_size > 1000
    # Presets only (no family, no field) still plots its one row of axes.
    robustness.plot(result | {"fields": {}}, tmp_path / "presets.png")
    assert (tmp_path / "presets.png").stat().st_size > 1000
