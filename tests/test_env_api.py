"""The single Gymnasium envs: both checkers on every id and control mode, determinism, state round trip,
bad inputs, rendering, the spec docstrings."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import srl_gym
from srl_gym import _core
from srl_gym.envs import ENV_IDS, base

IDS = list(ENV_IDS)
MODES = list(_core.CONTROL_MODES)
#: Python type of each info dtype in the single env's dict.
SCALAR_TYPES = {"int64": int, "bool": bool, "float64": float, "str": str}


def check_info(info: dict[str, Any]) -> None:
    """``info`` holds exactly the keys of ``INFO_FIELDS``, in order, each of its dtype and shape."""
    assert list(info) == [name for name, *_ in _core.INFO_FIELDS]
    for name, dtype, shape, _ in _core.INFO_FIELDS:
        value = info[name]
        if name == "reward_terms":
            assert list(value) == list(_core.REWARD_TERMS)
            assert all(type(v) is float for v in value.values())
        elif shape:
            assert isinstance(value, np.ndarray) and value.shape == shape and value.dtype == dtype, name
        else:
            assert type(value) is SCALAR_TYPES[dtype], (name, value)
    assert info["stage_name"] == _core.STAGE_NAMES[info["stage"] - 1]
    # The sentinels: -1.0 outside stages 3-6 (or while the main gripper does not hold), "" for no failure.
    assert (info["tracking_error_yz"] >= 0.0) <= (3 <= info["stage"] <= 6)
    assert (info["error"] != "") <= (info["failure"] == "diverged")


def check_reset_info(info: dict[str, Any]) -> None:
    """A reset's info: the structure of every step's, nothing happened yet."""
    check_info(info)
    assert info["is_success"] is False and info["cost"] == 0.0
    assert info["failure"] == "" and info["error"] == ""
    assert not any(info["reward_terms"].values()) and not info["grasp_forces"].any()


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_checker(env_id: str, mode: str) -> None:
    env = gym.make(env_id, control_mode=mode, render_mode="rgb_array", width=64, height=48)
    gym_check_env(env.unwrapped, skip_render_check=False)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mode", MODES)
def test_sb3_checker(env_id: str, mode: str) -> None:
    env = gym.make(env_id, control_mode=mode)
    sb3_check_env(env, warn=True)


def test_registered_ids_and_spaces() -> None:
    steps = {
        "srl_gym/Assembly-v0": 4000,
        "srl_gym/Reach-v0": 600,
        "srl_gym/Trace-v0": 1800,
        "srl_gym/Secure-v0": 600,
    }
    for env_id, n in steps.items():
        env = gym.make(env_id)
        assert env.spec.max_episode_steps == n
        assert env.action_space == gym.spaces.Box(-1, 1, (16,), np.float32)
        assert env.observation_space.shape == (136,) and env.observation_space.dtype == np.float32
        assert env.metadata["render_fps"] == 50
        layout = env.unwrapped.observation_layout
        assert layout["main/q_sincos"] == (0, 8) and max(b for _, b in layout.values()) == 136


def test_step_types_and_info() -> None:
    env = gym.make("srl_gym/Assembly-v0")
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32
    check_reset_info(info)
    assert info["stage"] == 1 and info["stage_name"] == "squat" and info["tracking_error_yz"] == -1.0
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    check_info(info)
    assert info["stage"] == 1 and info["failure"] == "" and info["error"] == ""
    assert np.isclose(sum(info["reward_terms"].values()), reward)
    assert info["tracking_error_yz"] == -1.0  # defined in stages 3-6 only
    trace = gym.make("srl_gym/Trace-v0")
    _, info = trace.reset(seed=0)
    check_reset_info(info)
    assert info["stage"] == 3 and info["tracking_error_yz"] >= 0.0
    info = trace.step(np.zeros(_core.ACTION_SIZE, np.float32))[4]
    assert info["stage"] == 3 and info["tracking_error_yz"] >= 0.0


@pytest.mark.parametrize("env_id", IDS)
def test_info_structure_at_reset_and_every_step(env_id: str) -> None:
    """A property over random actions: the same keys, dtypes and shapes at reset and at every step,
    up to and including each episode's end."""
    env = gym.make(env_id, max_episode_steps=60)
    rng = np.random.default_rng(5)
    for episode in range(3):
        _, info = env.reset(seed=episode)
        check_reset_info(info)
        done = False
        while not done:
            action = rng.uniform(-1, 1, _core.ACTION_SIZE).astype(np.float32)
            *_, terminated, truncated, info = env.step(action)
            check_info(info)
            assert (info["failure"] != "") <= terminated
            done = terminated or truncated
    env.close()


def test_core_constants() -> None:
    assert _core.ACTION_SIZE == 16 and len(_core.STAGE_NAMES) == 8 and _core.STAGE_NAMES[0] == "squat"
    assert base.CONTROL_MODES == _core.CONTROL_MODES and "joint_delta" in _core.CONTROL_MODES
    assert base.DT == _core.DT == json_config("srl_gym/Reach-v0")["dt"]
    assert {cls.TASK for cls, _ in ENV_IDS.values()} == set(_core.TASK_VARIANTS)
    assert _core.REWARD_TERMS == tuple(json_config("srl_gym/Reach-v0")["reward"])
    for env_id in IDS:
        assert gym.make(env_id).action_space.shape == (_core.ACTION_SIZE,)


def json_config(env_id: str) -> dict[str, Any]:
    return gym.make(env_id).unwrapped.config


def _rollout(env: gym.Env, seed: int, n: int) -> list:
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(n):
        obs, r, te, tr, _ = env.step(rng.uniform(-1, 1, 16).astype(np.float32))
        out.append((obs, r, te, tr))
        if te or tr:
            obs, _ = env.reset()
            out.append(obs)
    return out


def _same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(x, y)
        if isinstance(x, np.ndarray)
        else all(np.array_equal(u, v) for u, v in zip(x, y, strict=False))
        for x, y in zip(a, b, strict=False)
    )


def test_seeded_determinism_500_steps() -> None:
    a = _rollout(gym.make("srl_gym/Assembly-v0"), 7, 500)
    b = _rollout(gym.make("srl_gym/Assembly-v0"), 7, 500)
    assert _same(a, b)
    c = _rollout(gym.make("srl_gym/Assembly-v0"), 8, 20)
    assert not np.array_equal(a[0], c[0])


def test_reset_without_seed_draws_from_np_random() -> None:
    env = gym.make("srl_gym/Reach-v0")
    env.reset(seed=11)
    first, _ = env.reset()
    env2 = gym.make("srl_gym/Reach-v0")
    env2.reset(seed=11)
    again, _ = env2.reset()
    assert np.array_equal(first, again)


def test_state_round_trip() -> None:
    env = gym.make("srl_gym/Trace-v0")
    env.reset(seed=5)
    for _ in range(10):
        env.step(np.zeros(16, np.float32))
    state = env.unwrapped.get_state()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.1, 0.1, (30, 16)).astype(np.float32)
    ref = [env.step(a)[:4] for a in actions]
    other = gym.make("srl_gym/Trace-v0")
    other.reset(seed=99)
    other.unwrapped.set_state(state)
    assert other.unwrapped.get_state() == state  # bit-exact (serde_json float_roundtrip)
    for r, a in zip(ref, actions, strict=False):
        got = other.step(a)[:4]
        assert np.array_equal(r[0], got[0]) and r[1:] == got[1:]
    with pytest.raises(srl_gym.InvalidStateError):
        other.unwrapped.set_state("{not json")


def test_mid_task_reset_and_bad_stage() -> None:
    env = gym.make("srl_gym/Assembly-v0")
    obs, _ = env.reset(seed=0, options={"stage": 5})
    a, b = env.unwrapped.observation_layout["stage/one_hot"]
    assert obs[a:b].argmax() == 4
    for bad in (0, 9):
        with pytest.raises(ValueError, match="stage"):
            env.reset(seed=0, options={"stage": bad})
    with pytest.raises(ValueError, match="stage"):
        gym.make("srl_gym/Reach-v0").reset(seed=0, options={"stage": 5})
    with pytest.raises(ValueError, match="allowed: stage"):
        env.reset(seed=0, options={"stag": 5})


def test_bad_actions_change_nothing() -> None:
    env = gym.make("srl_gym/Reach-v0").unwrapped
    env.reset(seed=1)
    before = env.get_state()
    with pytest.raises(ValueError, match=r"action must have shape \(16,\), got \(15,\)"):
        env.step(np.zeros(15))
    with pytest.raises(ValueError, match=r"shape \(16,\), got \(2, 16\)"):
        env.step(np.zeros((2, 16)))
    nan = np.zeros(16, np.float32)
    nan[4] = np.nan
    with pytest.raises(ValueError, match=r"finite.*index 4"):
        env.step(nan)
    with pytest.raises(ValueError, match="action must be a float array-like"):
        env.step("left")
    assert env.get_state() == before
    env.step(np.full(16, 5.0))  # clipped, not an error


def test_bad_kwargs() -> None:
    with pytest.raises(ValueError, match=r"unknown keyword.*'colour'.*allowed: control_mode"):
        gym.make("srl_gym/Reach-v0", colour="red")
    with pytest.raises(ValueError, match=r"control_mode.*torque"):
        gym.make("srl_gym/Reach-v0", control_mode="velocity")
    with pytest.raises(ValueError, match="frame_skip"):
        gym.make("srl_gym/Reach-v0", frame_skip=0)
    with pytest.raises(ValueError, match=r"randomization\.wobble.*allowed.*tremor"):
        gym.make("srl_gym/Reach-v0", randomization={"wobble": 1})
    with pytest.raises(ValueError, match="render_mode"):
        gym.make("srl_gym/Reach-v0", render_mode="video")
    env = gym.make(
        "srl_gym/Reach-v0",
        randomize=False,
        reward_weights={"progress": 1.0},
        tube={"mass": 2.0},
        frame_skip=5,
        terminate_on_contact=False,
    )
    cfg = env.unwrapped.config
    assert not cfg["randomization"]["enabled"] and cfg["reward"]["progress"] == 1.0
    assert cfg["tube"]["mass"] == 2.0 and cfg["tube"]["length"] == 2.5
    assert env.metadata["render_fps"] == 100


def test_step_after_done_raises() -> None:
    env = gym.make("srl_gym/Reach-v0").unwrapped
    with pytest.raises(srl_gym.InvalidCallError, match="before reset"):
        env.step(np.zeros(16, np.float32))
    env._core = srl_gym._core.Env("reach", '{"max_episode_steps": 2}')
    env.reset(seed=0)
    env.step(np.zeros(16, np.float32))
    *_, truncated, _ = env.step(np.zeros(16, np.float32))
    assert truncated
    with pytest.raises(srl_gym.InvalidCallError, match="after the episode ended"):
        env.step(np.zeros(16, np.float32))


def test_time_limit_truncates() -> None:
    env = gym.make("srl_gym/Reach-v0", max_episode_steps=3)
    env.reset(seed=0)
    flags = [env.step(np.zeros(16, np.float32))[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_render_rgb_array() -> None:
    env = gym.make("srl_gym/Assembly-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    assert frame.std() > 5 and len(np.unique(frame.reshape(-1, 3), axis=0)) > 50
    orbit = gym.make(
        "srl_gym/Assembly-v0",
        render_mode="rgb_array",
        width=96,
        height=64,
        camera={"distance": 5.0, "azimuth": 90.0, "elevation": 20.0},
    )
    orbit.reset(seed=0)
    assert orbit.render().shape == (64, 96, 3)
    bad = gym.make("srl_gym/Assembly-v0", render_mode="rgb_array", camera={"zoom": 2})
    bad.reset(seed=0)
    with pytest.raises(ValueError, match="zoom"):
        bad.render()


def test_render_human_with_agg(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    env = gym.make("srl_gym/Reach-v0", render_mode="human", width=32, height=32)
    env.reset(seed=0)
    env.step(np.zeros(16, np.float32))
    env.close()


def test_metrics() -> None:
    env = gym.make("srl_gym/Reach-v0").unwrapped
    assert env.metrics is None
    env.reset(seed=0)
    env.step(np.zeros(16, np.float32))
    m = env.metrics
    assert m["steps"] == 1 and m["stage"] == 2 and np.isfinite(m["min_human_distance"])


def test_docstrings_are_specs() -> None:
    env = gym.make("srl_gym/Assembly-v0").unwrapped
    table = base.observation_table(env.observation_layout, env.observation_docs)
    for cls, _ in ENV_IDS.values():
        doc = cls.__doc__
        for section in (
            "Description",
            "Action Space",
            "Observation Space",
            "Rewards",
            "Starting State",
            "Episode End",
            "Arguments",
            "Version History",
        ):
            assert f"## {section}" in doc, (cls, section)
        assert "\n".join(line.strip() for line in table.splitlines()) in "\n".join(
            line.strip() for line in doc.splitlines()
        )


def test_state_round_trip_right_after_reset() -> None:
    env = gym.make("srl_gym/Secure-v0").unwrapped
    env.reset(seed=0)
    state = env.get_state()  # min_human_distance is +inf here (JSON null)
    env.set_state(state)
    assert env.get_state() == state


def test_stub_lists_env_and_batch_api() -> None:
    import ast
    import inspect
    from pathlib import Path

    stub = ast.parse((Path(srl_gym.__file__).parent / "_core.pyi").read_text())
    classes = {node.name: node for node in stub.body if isinstance(node, ast.ClassDef)}

    def members(cls: ast.ClassDef) -> set[str]:
        own = {n.name for n in cls.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
        bases = [classes[b.id] for b in cls.bases if isinstance(b, ast.Name) and b.id in classes]
        return own.union(*(members(b) for b in bases))

    for name in ("Env", "BatchEnv"):
        declared = members(classes[name])
        runtime = {m for m, _ in inspect.getmembers(getattr(srl_gym._core, name)) if not m.startswith("_")}
        assert declared == runtime, name


def _strict_json(text: str) -> dict:
    """Parses RFC 8259 JSON: ``NaN``/``Infinity`` (which Python's json writes by default) raise."""
    import json

    def reject(constant: str) -> None:
        raise ValueError(f"not valid JSON: {constant}")

    return json.loads(text, parse_constant=reject)


def test_cli_bench_env_measures_throughput_and_writes_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``srl-gym bench env --json FILE`` prints the throughput table and writes the same rows as JSON."""
    from srl_gym.cli import main

    out = tmp_path / "bench" / "env.json"
    assert main(["bench", "env", "--min-time", "0.001", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    result = _strict_json(out.read_text())
    assert result["benchmark"] == "env" and result["srl_gym"] == srl_gym.__version__
    rows = {r["name"]: r for r in result["rows"]}
    core, gymnasium, sb3 = "core env.step, frame_skip 1", "gymnasium env.step, joint_delta", "SB3 adapter N=8"
    for name in (core, gymnasium, f"{sb3}, threads=2"):
        assert rows[name]["unit"].endswith("steps/s") and rows[name]["value"] > 100, rows[name]
    assert all(r["name"] in printed for r in result["rows"])


def test_cli_evaluate_runs_the_episodes_and_writes_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``srl-gym evaluate --episodes N --json FILE`` runs N seeded episodes and writes one row each plus a
    summary that agrees with them."""
    from srl_gym.cli import main

    out = tmp_path / "eval.json"
    argv = ["evaluate", "--policy", "random", "--env", "srl_gym/Trace-v0", "--episodes", "2", "--seed", "5"]
    assert main([*argv, "--json", str(out)]) == 0
    assert "random on srl_gym/Trace-v0, 2 episodes" in capsys.readouterr().out
    result = _strict_json(out.read_text())
    rows, summary = result["episodes"], result["summary"]
    assert [r["seed"] for r in rows] == [5, 6]
    assert (summary["policy"], summary["env"], summary["episodes"]) == ("random", "srl_gym/Trace-v0", 2)
    assert summary["success_rate"] == np.mean([r["success"] for r in rows])
    assert np.isclose(summary["return_mean"], np.mean([r["return"] for r in rows]))
    assert summary["length_mean"] == np.mean([r["length"] for r in rows]) > 0
    assert summary["robot_human_contacts"] == sum(r["robot_human_contacts"] for r in rows)
    # Replaying seed 5 with the same random actions gives the same return: the episodes are the seeded ones.
    env = gym.make("srl_gym/Trace-v0")
    env.reset(seed=5)
    rng, ret, done = np.random.default_rng(5), 0.0, False
    while not done:
        _, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 16).astype(np.float32))
        ret, done = ret + float(reward), terminated or truncated
    assert ret == rows[0]["return"]
