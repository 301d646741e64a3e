"""`srl_gym.stage_gated`: a manifest of per-stage model zips, checked on load, routing every observation
to its stage's model, and evaluated like a single zip."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from srl_gym.stage_gated import FORMAT, StageGatedPolicy, read_manifest

ROOT = Path(__file__).resolve().parents[1]
TRACE_MODEL = ROOT / "baselines" / "models" / "dagger-ee_trace_s0.zip"


def _write(tmp_path, manifest):
    path = tmp_path / "composite.json"
    path.write_text(json.dumps(manifest))
    return path


@pytest.mark.parametrize(
    "manifest, needle",
    [
        ({"format": "other", "control_mode": "ee_delta", "stages": {"1-8": "m.zip"}}, "'format' must be"),
        ({"format": FORMAT, "stages": {"1-8": "m.zip"}}, "control_mode"),
        ({"format": FORMAT, "control_mode": "ee_delta", "stages": {"1-7": "m.zip"}}, r"stages \[8\] have no"),
        ({"format": FORMAT, "control_mode": "ee_delta", "stages": {"1-8": "a", "3": "b"}}, "mapped twice"),
        ({"format": FORMAT, "control_mode": "ee_delta", "stages": {"0-8": "m.zip"}}, "1 <= k <= m <= 8"),
        ({"format": FORMAT, "control_mode": "ee_delta", "stages": {"one": "m.zip"}}, "must be 'k' or 'k-m'"),
    ],
)
def test_bad_manifests_raise_naming_the_problem(tmp_path, manifest, needle):
    with pytest.raises(ValueError, match=needle):
        read_manifest(_write(tmp_path, manifest))


def test_relative_model_paths_are_taken_from_the_manifest_folder(tmp_path):
    m = read_manifest(
        _write(tmp_path, {"format": FORMAT, "control_mode": "ee_delta", "stages": {"1-8": "x.zip"}})
    )
    assert set(m["by_stage"]) == set(range(1, 9)) and m["by_stage"][5] == str((tmp_path / "x.zip").resolve())


class _Constant:
    """A stand-in model whose action is its stage number (to see which one was asked)."""

    def __init__(self, value):
        self.value = value

    def predict(self, obs, deterministic=True):
        return np.full(16, self.value, np.float32), None


def test_each_observation_goes_to_its_stage_model():
    env = gym.make("srl_gym/Assembly-v0", control_mode="ee_delta")
    layout = env.unwrapped.observation_layout
    policy = StageGatedPolicy({k: _Constant(k) for k in range(1, 9)}, tuple(layout["stage/one_hot"]))
    obs, info = env.reset(seed=0)
    lo = layout["stage/one_hot"][0]
    batch = []
    for stage in range(1, 9):
        o = obs.copy()
        o[lo : lo + 8] = 0.0
        o[lo + stage - 1] = 1.0
        assert policy.stage_of(o) == stage
        assert policy.predict(o)[0][0] == stage
        batch.append(o)
    np.testing.assert_array_equal(policy.predict(np.stack(batch))[0][:, 0], np.arange(1, 9))
    assert policy.stage_of(obs) == info["stage"]


@pytest.mark.skipif(not TRACE_MODEL.exists(), reason="the committed Trace-v0 model is absent")
def test_a_manifest_evaluates_like_its_model(tmp_path):
    pytest.importorskip("stable_baselines3")
    from srl_gym.evaluate import control_mode_of, evaluate

    path = _write(
        tmp_path, {"format": FORMAT, "control_mode": "ee_delta", "stages": {"1-8": str(TRACE_MODEL)}}
    )
    assert control_mode_of(str(path)) == "ee_delta"
    composite = evaluate(str(path), "srl_gym/Trace-v0", episodes=1, seed=10000)
    single = evaluate(str(TRACE_MODEL), "srl_gym/Trace-v0", episodes=1, seed=10000)
    for key in ("success", "return", "length", "max_tracking_error_yz_m"):
        assert composite["episodes"][0][key] == single["episodes"][0][key], key
    with pytest.raises(ValueError, match="the env is in 'joint_delta'"):
        StageGatedPolicy.load(path, gym.make("srl_gym/Trace-v0"))


MANIFESTS = sorted((ROOT / "baselines" / "models").glob("*.json"))


@pytest.mark.parametrize("path", MANIFESTS, ids=[p.stem for p in MANIFESTS])
def test_committed_manifests_name_committed_models_of_their_control_mode(path):
    from srl_gym.evaluate import control_mode_of

    manifest = read_manifest(path)
    for model in set(manifest["by_stage"].values()) - {"hold"}:
        assert Path(model).is_file(), model
        assert control_mode_of(model) == manifest["control_mode"], model


def test_hold_keeps_the_arms_and_grippers_and_only_in_delta_modes(tmp_path):
    path = _write(
        tmp_path,
        {"format": FORMAT, "control_mode": "ee_delta", "stages": {"1-8": "hold"}},
    )
    assert read_manifest(path)["by_stage"][1] == "hold"
    env = gym.make("srl_gym/Secure-v0", control_mode="ee_delta")
    layout = env.unwrapped.observation_layout
    policy = StageGatedPolicy.load(path, env)
    obs, _ = env.reset(seed=0)
    # ee_delta holds the TCP (the posture term may move the joints in the null space)
    tool = slice(*layout["secondary/tool_pos"])
    start = obs[tool].copy()
    for _ in range(20):
        action = policy.predict(obs)[0]
        obs, *_ = env.step(action)
    # the main gripper holds the tube (closed, +1), the secondary one stays open (−1)
    assert action[7] == pytest.approx(1.0, abs=0.01) and action[15] == pytest.approx(-1.0, abs=0.01)
    assert np.all(action[:7] == 0) and np.all(action[8:15] == 0)
    np.testing.assert_allclose(obs[tool], start, atol=1e-3)
    torque = gym.make("srl_gym/Secure-v0", control_mode="torque")
    path = _write(tmp_path, {"format": FORMAT, "control_mode": "torque", "stages": {"1-8": "hold"}})
    with pytest.raises(ValueError, match="'hold' holds the arms in"):
        StageGatedPolicy.load(path, torque)
