"""Independent engines on the project's own exported model: MuJoCo and Pinocchio built from ``to_mjcf()``.

Used by the dynamics benchmark and by the cross-check tests. Only standard-library XML parsing is done
here; the engines are imported lazily so that importing this module needs neither.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np


def quat_to_matrix(wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix of a (not necessarily normalised) quaternion ``w x y z``."""
    w, x, y, z = np.asarray(wxyz, dtype=np.float64) / np.linalg.norm(wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _floats(text: str | None, default: list[float]) -> np.ndarray:
    return np.array([float(v) for v in text.split()] if text else default, dtype=np.float64)


@dataclass(frozen=True)
class Link:
    """One moving body of the exported chain: placement in its parent at q = 0 and its inertia."""

    name: str
    joint: str
    parent_r: np.ndarray  # (3, 3) parent_R_child at q = 0
    parent_p: np.ndarray  # (3,)
    mass: float
    com: np.ndarray  # (3,) in the link frame
    inertia_com: np.ndarray  # (3, 3) about the CoM, link axes


def chain_from_mjcf(xml: str) -> list[Link]:
    """The serial chain of hinge bodies in an MJCF exported by ``Gen3.to_mjcf()``, base to tip."""
    body = ET.fromstring(xml).find("worldbody/body")  # the fixed base link
    links: list[Link] = []
    while body is not None:
        child = body.find("body")
        if child is None:
            break
        inertial = child.find("inertial")
        joint = child.find("joint")
        axes = quat_to_matrix(_floats(inertial.get("quat"), [1, 0, 0, 0]))
        diag = _floats(inertial.get("diaginertia"), [0, 0, 0])
        links.append(
            Link(
                name=child.get("name"),
                joint=joint.get("name"),
                parent_r=quat_to_matrix(_floats(child.get("quat"), [1, 0, 0, 0])),
                parent_p=_floats(child.get("pos"), [0, 0, 0]),
                mass=float(inertial.get("mass")),
                com=_floats(inertial.get("pos"), [0, 0, 0]),
                inertia_com=axes @ np.diag(diag) @ axes.T,
            )
        )
        body = child
    return links


def mujoco_model(xml: str):
    """``(MjModel, MjData)`` of the exported arm."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(xml)
    return model, mujoco.MjData(model)


def pinocchio_model(xml: str, gravity=(0.0, 0.0, -9.81)):
    """``(pin.Model, pin.Data)`` of the same chain, built in code (revolute-z joints, link inertias)."""
    import pinocchio as pin

    model = pin.Model()
    model.gravity.linear = np.asarray(gravity, dtype=np.float64)
    parent = 0
    for link in chain_from_mjcf(xml):
        placement = pin.SE3(link.parent_r, link.parent_p)
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, link.joint)
        model.appendBodyToJoint(jid, pin.Inertia(link.mass, link.com, link.inertia_com), pin.SE3.Identity())
        parent = jid
    return model, model.createData()
