"""Gen3 against independent engines on the project's own exported model (``Gen3().to_mjcf()``).

MuJoCo (from PyPI) loads the MJCF; each MJCF body frame is the URDF link frame, so body ``xpos``/``xmat``
are ``link_poses``. Compared on seeded random states strictly inside the joint limits (no active limit
constraint, no contacts): link poses, the tool site, the site Jacobian, ``M(q)`` (``mj_fullM``), the bias
forces (``qfrc_bias``), forward dynamics (``qacc`` with ``qfrc_applied = tau``) and inverse dynamics
(``mj_rne``), to 1e-9 relative. Pinocchio, built in code from the same numbers, is a second peer.
"""

from __future__ import annotations

import numpy as np
import pytest

from srl_gym import Gen3
from srl_gym.bench.peers import chain_from_mjcf

mujoco = pytest.importorskip("mujoco")

RTOL = 1e-9
GRAVITIES = [(0.0, 0.0, -9.81), (1.5, -2.0, -7.0)]


def close(actual, desired, scale: float, rtol: float = RTOL, what: str = ""):
    """``assert_allclose`` with ``atol = rtol · scale`` (scale: the quantity's typical magnitude)."""
    np.testing.assert_allclose(actual, desired, rtol=rtol, atol=rtol * scale, err_msg=what)


def max_rel(actual, desired, scale: float) -> float:
    return float(np.max(np.abs(np.asarray(actual) - desired) / (np.abs(desired) + scale)))


@pytest.fixture(scope="module")
def mj(arm: Gen3):
    model = mujoco.MjModel.from_xml_string(arm.to_mjcf())
    return model, mujoco.MjData(model)


def test_exported_model_structure(arm: Gen3, mj):
    model, _ = mj
    assert (model.nq, model.nv, model.nu, model.nbody) == (7, 7, 7, 1 + 8)
    assert [model.body(i).name for i in range(1, 9)] == arm.link_names
    assert [model.joint(i).name for i in range(7)] == arm.joint_names
    np.testing.assert_array_equal(model.jnt_limited, np.isfinite(arm.lower_limits))
    limited = np.isfinite(arm.lower_limits)
    np.testing.assert_array_equal(model.jnt_range[limited, 0], arm.lower_limits[limited])
    np.testing.assert_array_equal(model.jnt_range[limited, 1], arm.upper_limits[limited])
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    assert np.all(model.dof_armature == 0) and np.all(model.dof_damping == 0)
    assert model.opt.timestep == 0.002 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    np.testing.assert_array_equal(model.actuator_ctrlrange[:, 1], arm.torque_limits)


def test_link_poses_and_tool_match_mujoco(arm: Gen3, mj, states):
    model, data = mj
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool_center_point")
    jacp, jacr = np.zeros((3, 7)), np.zeros((3, 7))
    worst = 0.0
    for q, _, _ in states:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        poses = arm.link_poses(q)
        close(poses[:, :3, 3], data.xpos[1:], scale=1.0, what="link origins")
        close(poses[:, :3, :3], data.xmat[1:].reshape(-1, 3, 3), scale=1.0, what="link rotations")
        tool = arm.forward_kinematics(q)
        close(tool[:3, 3], data.site_xpos[site], scale=1.0, what="tool position")
        close(tool[:3, :3], data.site_xmat[site].reshape(3, 3), scale=1.0, what="tool rotation")
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        close(arm.jacobian(q), np.vstack([jacp, jacr]), scale=1.0, what="tool Jacobian")
        worst = max(worst, max_rel(poses[:, :3, 3], data.xpos[1:], 1.0))
    print(f"link origins: max error {worst:.2e} m")


@pytest.mark.parametrize("gravity", GRAVITIES)
def test_dynamics_match_mujoco(arm: Gen3, mj, states, gravity):
    model, data = mj
    model.opt.gravity[:] = gravity
    mass = np.zeros((7, 7))
    rne = np.zeros(7)
    worst = {"M": 0.0, "bias": 0.0, "qacc": 0.0, "rnea": 0.0}
    try:
        for q, qd, tau in states:
            data.qpos[:] = q
            data.qvel[:] = qd
            data.qfrc_applied[:] = tau
            data.ctrl[:] = 0.0
            mujoco.mj_forward(model, data)
            assert data.nefc == 0, "a joint-limit or contact constraint is active"

            mujoco.mj_fullM(model, data, mass)
            m = arm.mass_matrix(q)
            m_scale = float(np.max(np.abs(mass)))
            close(m, mass, scale=m_scale, what="M(q)")
            worst["M"] = max(worst["M"], max_rel(m, mass, m_scale))

            b = arm.bias_forces(q, qd, gravity=gravity)
            b_scale = float(np.max(np.abs(data.qfrc_bias))) + 1.0
            close(b, data.qfrc_bias, scale=b_scale, what="bias forces")
            worst["bias"] = max(worst["bias"], max_rel(b, data.qfrc_bias, b_scale))

            qdd = arm.forward_dynamics(q, qd, tau, gravity=gravity)
            a_scale = float(np.max(np.abs(data.qacc))) + 1.0
            close(qdd, data.qacc, scale=a_scale, what="forward dynamics")
            worst["qacc"] = max(worst["qacc"], max_rel(qdd, data.qacc, a_scale))

            mujoco.mj_rne(model, data, 1, rne)  # M qacc + bias at MuJoCo's own qacc
            tau_id = arm.inverse_dynamics(q, qd, data.qacc, gravity=gravity)
            t_scale = float(np.max(np.abs(rne))) + 1.0
            close(tau_id, rne, scale=t_scale, what="inverse dynamics")
            worst["rnea"] = max(worst["rnea"], max_rel(tau_id, rne, t_scale))
    finally:
        model.opt.gravity[:] = (0.0, 0.0, -9.81)
    print("max relative error vs MuJoCo:", {k: f"{v:.1e}" for k, v in worst.items()})


def test_forward_dynamics_via_ctrl_matches(arm: Gen3, mj, states):
    """Torques through the exported motors (unit gear) give the same accelerations."""
    model, data = mj
    for q, qd, tau in states[:16]:
        data.qpos[:] = q
        data.qvel[:] = qd
        data.qfrc_applied[:] = 0.0
        data.ctrl[:] = tau  # within ctrlrange by construction
        mujoco.mj_forward(model, data)
        scale = float(np.max(np.abs(data.qacc))) + 1.0
        close(arm.forward_dynamics(q, qd, tau), data.qacc, scale=scale)
    data.ctrl[:] = 0.0


def test_mjcf_inertias_are_the_data_file_ones(arm: Gen3, mj):
    """The principal-axis form written to the MJCF gives back the data file's CoM inertias (links 1-6;
    the bracelet carries the merged gripper base), and MuJoCo's total mass is the model's."""
    import json
    from pathlib import Path

    spec = json.loads((Path(__file__).parents[1] / "env-core" / "data" / "gen3.json").read_text())
    links = chain_from_mjcf(arm.to_mjcf())
    for link, joint in zip(links[:6], spec["joints"][:6], strict=True):
        ixx, iyy, izz, ixy, ixz, iyz = joint["inertial"]["inertia"]
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        np.testing.assert_allclose(link.inertia_com, tensor, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(link.com, joint["inertial"]["com"])
        assert link.mass == joint["inertial"]["mass"]
    model, _ = mj
    total = sum(j["inertial"]["mass"] for j in spec["joints"]) + spec["attachments"][0]["inertial"]["mass"]
    assert abs(model.body_subtreemass[2] - total) < 1e-12


def test_dynamics_match_pinocchio(arm: Gen3, states):
    pin = pytest.importorskip("pinocchio")
    from srl_gym.bench.peers import pinocchio_model

    model, data = pinocchio_model(arm.to_mjcf())
    for q, qd, tau in states:
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        close(arm.mass_matrix(q), m, scale=float(np.max(np.abs(m))))
        nle = pin.nonLinearEffects(model, data, q, qd)
        close(arm.bias_forces(q, qd), nle, scale=float(np.max(np.abs(nle))) + 1.0)
        a = pin.aba(model, data, q, qd, tau)
        close(arm.forward_dynamics(q, qd, tau), a, scale=float(np.max(np.abs(a))) + 1.0)
        pin.forwardKinematics(model, data, q)
        poses = arm.link_poses(q)
        for k in range(1, 8):
            close(poses[k][:3, 3], data.oMi[k].translation, scale=1.0)
            close(poses[k][:3, :3], data.oMi[k].rotation, scale=1.0)
