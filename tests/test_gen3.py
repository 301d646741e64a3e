"""srl_gym.Gen3: shapes, dtypes, limits, input checking and internal consistency of the algorithms."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import numpy as np
import pytest

import srl_gym
from srl_gym import Gen3, InvalidInputError, InvalidModelError, SrlGymError

Q0 = np.zeros(7)


def test_core_reexports_the_native_class():
    from srl_gym import _core, core

    assert core.Gen3 is _core.Gen3 is srl_gym.Gen3


def test_limits(arm: Gen3):
    assert arm.dof == 7
    assert len(arm.joint_names) == 7 and len(arm.link_names) == 8
    assert arm.link_names[0] == "base_link" and arm.link_names[-1] == "bracelet_link"
    limited = np.isfinite(arm.lower_limits)
    np.testing.assert_array_equal(limited, [False, True, False, True, False, True, False])
    np.testing.assert_array_equal(np.isfinite(arm.upper_limits), limited)
    assert np.all(arm.lower_limits[~limited] == -np.inf) and np.all(arm.upper_limits[~limited] == np.inf)
    assert np.all(arm.lower_limits[limited] < arm.upper_limits[limited])
    for lim in (arm.velocity_limits, arm.torque_limits):
        assert lim.shape == (7,) and lim.dtype == np.float64 and np.all(lim > 0)


def test_output_shapes_and_dtypes(arm: Gen3):
    outs = {
        (4, 4): arm.forward_kinematics(Q0),
        (8, 4, 4): arm.link_poses(Q0),
        (6, 7): arm.jacobian(Q0),
        (7, 7): arm.mass_matrix(Q0),
    }
    outs[(7,)] = arm.bias_forces(Q0, Q0)
    for shape, value in outs.items():
        assert value.shape == shape and value.dtype == np.float64
    for value in (arm.inverse_dynamics(Q0, Q0, Q0), arm.forward_dynamics(Q0, Q0, Q0)):
        assert value.shape == (7,) and value.dtype == np.float64


def test_accepts_any_float_array_like(arm: Gen3):
    expected = arm.mass_matrix(Q0)
    for q in ([0] * 7, (0.0,) * 7, np.zeros(7, dtype=np.float32), np.zeros(7, dtype=int), np.zeros(14)[::2]):
        np.testing.assert_array_equal(arm.mass_matrix(q), expected)


@pytest.mark.parametrize("bad, got", [(np.zeros(6), "(6,)"), (np.zeros((7, 1)), "(7, 1)"), (1.0, "()")])
def test_wrong_shape_names_the_argument(arm: Gen3, bad, got):
    with pytest.raises(ValueError, match=rf"q must have shape \(7,\), got {re.escape(got)}"):
        arm.forward_kinematics(bad)
    with pytest.raises(ValueError, match=rf"qd must have shape \(7,\), got {re.escape(got)}"):
        arm.bias_forces(Q0, bad)
    with pytest.raises(ValueError, match=rf"qdd must have shape \(7,\), got {re.escape(got)}"):
        arm.inverse_dynamics(Q0, Q0, bad)
    with pytest.raises(ValueError, match=rf"tau must have shape \(7,\), got {re.escape(got)}"):
        arm.forward_dynamics(Q0, Q0, bad)
    with pytest.raises(ValueError, match=r"gravity must have shape \(3,\)"):
        arm.forward_dynamics(Q0, Q0, Q0, gravity=bad)


@pytest.mark.parametrize("bad_value", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize(
    "method, nargs, names",
    [
        ("forward_kinematics", 1, ["q"]),
        ("link_poses", 1, ["q"]),
        ("jacobian", 1, ["q"]),
        ("mass_matrix", 1, ["q"]),
        ("bias_forces", 2, ["q", "qd"]),
        ("inverse_dynamics", 3, ["q", "qd", "qdd"]),
        ("forward_dynamics", 3, ["q", "qd", "tau"]),
    ],
)
def test_non_finite_names_the_argument(arm: Gen3, method, nargs, names, bad_value):
    fn = getattr(arm, method)
    for k, name in enumerate(names):
        args = [Q0.copy() for _ in range(nargs)]
        args[k][3] = bad_value
        with pytest.raises(InvalidInputError, match=rf"^{name} must be finite.*index 3"):
            fn(*args)


def test_errors_are_value_errors_and_package_errors(arm: Gen3):
    with pytest.raises(InvalidInputError) as info:
        arm.jacobian([1.0, 2.0])
    assert isinstance(info.value, ValueError) and isinstance(info.value, SrlGymError)
    with pytest.raises(InvalidInputError, match=r"^q must be a float array-like of shape \(7,\)"):
        arm.jacobian(["a"] * 7)
    with pytest.raises(InvalidModelError, match="invalid model file"):
        Gen3.from_json("{}")
    assert issubclass(InvalidModelError, ValueError) and issubclass(InvalidModelError, SrlGymError)
    assert InvalidInputError.__module__ == "srl_gym"


def test_gravity_default_and_none(arm: Gen3, states):
    q, qd, _ = states[0]
    g = arm.bias_forces(q, qd)
    np.testing.assert_array_equal(g, arm.bias_forces(q, qd, gravity=(0.0, 0.0, -9.81)))
    np.testing.assert_array_equal(g, arm.bias_forces(q, qd, None))
    assert not np.allclose(g, arm.bias_forces(q, qd, gravity=[0.0, 0.0, 0.0]))


def test_link_poses_are_rigid_and_tool_follows_bracelet(arm: Gen3, states):
    for q, _, _ in states[:16]:
        poses = arm.link_poses(q)
        np.testing.assert_array_equal(poses[0], np.eye(4))
        for x in poses:
            np.testing.assert_allclose(x[:3, :3] @ x[:3, :3].T, np.eye(3), atol=1e-12)
            np.testing.assert_array_equal(x[3], [0, 0, 0, 1])
        tool = arm.forward_kinematics(q)
        # The tool sits 0.21525 m along the bracelet's -z, its z axis the approach direction.
        np.testing.assert_allclose(tool[:3, 3], poses[7][:3, 3] - 0.21525 * poses[7][:3, 2], atol=1e-12)
        np.testing.assert_allclose(tool[:3, 2], -poses[7][:3, 2], atol=1e-12)


def test_jacobian_matches_finite_differences(arm: Gen3, states):
    h = 1e-6
    for q, qd, _ in states[:16]:
        jac = arm.jacobian(q)
        x0 = arm.forward_kinematics(q)
        x1 = arm.forward_kinematics(q + h * qd)
        v = (x1[:3, 3] - x0[:3, 3]) / h
        dr = (x1[:3, :3] - x0[:3, :3]) / h @ x0[:3, :3].T  # [ω]×
        w = np.array([dr[2, 1], dr[0, 2], dr[1, 0]])
        np.testing.assert_allclose(jac @ qd, np.concatenate([v, w]), atol=1e-5)


def test_dynamics_agree_with_each_other(arm: Gen3, states):
    for q, qd, tau in states[:32]:
        m = arm.mass_matrix(q)
        np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-15)
        assert np.all(np.linalg.eigvalsh(m) > 0)
        b = arm.bias_forces(q, qd)
        qdd = arm.forward_dynamics(q, qd, tau)
        np.testing.assert_allclose(m @ qdd + b, tau, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(arm.inverse_dynamics(q, qd, qdd), tau, rtol=1e-10, atol=1e-10)


def test_many_threads_share_one_arm(arm: Gen3, states):
    from concurrent.futures import ThreadPoolExecutor

    expected = [arm.forward_dynamics(*s) for s in states]
    with ThreadPoolExecutor(4) as pool:
        got = list(pool.map(lambda s: arm.forward_dynamics(*s), states * 4))
    for k, value in enumerate(got):
        np.testing.assert_array_equal(value, expected[k % len(states)])


def test_stub_lists_the_runtime_api():
    """``_core.pyi`` declares exactly the public members of the native classes and module."""
    stub = ast.parse((Path(srl_gym.__file__).parent / "_core.pyi").read_text())
    classes = {node.name: node for node in stub.body if isinstance(node, ast.ClassDef)}
    gen3_stub = {
        n.name for n in classes["Gen3"].body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")
    }
    gen3_runtime = {name for name, _ in inspect.getmembers(Gen3) if not name.startswith("_")}
    assert gen3_stub == gen3_runtime
    from srl_gym import _core

    runtime = {name for name in dir(_core) if not name.startswith("_")}
    functions = {node.name for node in stub.body if isinstance(node, ast.FunctionDef)}
    constants = {
        n.target.id
        for n in stub.body
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name) and not n.target.id.startswith("_")
    }
    assert set(classes) | functions | constants == runtime
    assert (Path(srl_gym.__file__).parent / "py.typed").exists()


def test_cli_bench_dynamics_times_every_engine_and_writes_json(tmp_path: Path, capsys):
    """``srl-gym bench dynamics`` does what its help says: times FK/Jacobian/M/RNEA/ABA in srl_gym and in
    MuJoCo and Pinocchio (those installed), prints the table and writes ``--json FILE``."""
    import importlib.util
    import json

    from srl_gym.cli import main

    out = tmp_path / "bench" / "dynamics.json"
    argv = ["bench", "dynamics", "--states", "2", "--repeats", "1", "--min-time", "0.0001"]
    assert main([*argv, "--json", str(out), "--target-dir", str(tmp_path / "no-criterion")]) == 0
    printed = capsys.readouterr().out
    result = json.loads(out.read_text())
    assert result["benchmark"] == "dynamics" and (result["states"], result["repeats"]) == (2, 1)
    installed = {"MuJoCo": "mujoco", "Pinocchio": "pinocchio"}
    engines = ["srl_gym"] + [e for e, m in installed.items() if importlib.util.find_spec(m)]
    assert set(result["results"]) == {"srl_gym", *installed}
    for engine in engines:
        times = result["results"][engine]
        assert list(times) == ["FK", "Jacobian", "M(q)", "RNEA", "ABA"], engine
        assert all(0 < t < 1e-2 for t in times.values()), (engine, times)
        assert f"{engine} (µs)" in printed
    assert result["versions"]["srl_gym"] == srl_gym.__version__
