"""Scripted task-space teachers: simple controllers whose actions are a smooth function of the
observation, written to be imitated (docs/teachers.md).

The study's expert plans its approaches with RRT-Connect in joint space. Its routes differ between
nearly identical scenes (a sampling planner is not continuous in its inputs), so its approach labels
are not a function a network can fit: every learner trained on them reached stage 8 at most a few
times and touched the worker in about half the episodes (``baselines/results``). In task space the
secondary arm's approach of Secure-v0 is a straight line: :class:`SecureGraspTeacher` moves the tool
centre point straight to the pre-grasp pose, descends, closes and holds, with the ``ee_delta``
controller's differential IK placing the joints and the elbow swivel keeping the arm clear of the
worker. Its labels depend on the tool pose, the grasp point and the grasp flag only.

It is a teacher, not a replacement for the expert: it solves one task in one control mode, and the
learned policies are compared with the study's expert either way.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from .expert import _spec
from .policy import ObservationPolicy

#: The secondary arm's grasp orientation (world; columns: tool x, y, z): the tool's x along the tube,
#: approaching from the worker's left (tool z along −y). It is the grasp pose (``task/poses.rs``) tilted
#: by 90° about the tube axis toward the secondary arm's side and turned by π about the approach axis,
#: the candidate the study's expert picks in most Secure-v0 scenes.
SECONDARY_GRASP_ROTATION = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]])

#: The main arm's grasp orientation (world): the grasp pose itself, from above (tool x along the tube,
#: z down), the orientation in which ``Trace-v0`` episodes start holding the tube.
MAIN_GRASP_ROTATION = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])

#: The gripper closes within the first distance of the tube's axis (m), or within the second once at
#: the bottom of the descent (within :data:`BOTTOM` of it), and stays closed within the third (the
#: grasp's capture distance: a grasp anchors at the nearest axis point, so the offset along the axis
#: does not matter to it); in every case within the third of the grasp point along the axis.
CLOSE_DISTANCE = (0.003, 0.01, 0.02)

#: How near the bottom of the descent line (m) the wider closing distance applies: a learner that
#: stops a few millimetres off the axis there still closes, where the teacher itself is on the axis.
BOTTOM = 0.005

#: The tool turns from the folded start pose toward the grasp orientation about an axis with a
#: component along this one (world −z: clockwise seen from above). The secondary arm's start pose is
#: almost half a turn from its grasp orientation, where the shortest turn's direction is a tie that the
#: smallest change of scene flips; one of the two ways swings the tool into the worker.
TURN_AXIS = np.array([0.0, 0.0, -1.0])

#: Largest distance from the descent line (m) and angle from the grasp orientation (rad) at which the
#: tool counts as descending; beyond, it heads for the pre-grasp pose.
DESCENT_TOLERANCE = (0.01, 0.1)


def _rotation(rot6: np.ndarray) -> np.ndarray:
    """The rotation matrix of an observation's ``rot6`` (its first two columns)."""
    x, y = rot6[:3], rot6[3:6]
    return np.column_stack([x, y, np.cross(x, y)])


def _turn(r: np.ndarray, turn_axis: np.ndarray = TURN_AXIS) -> np.ndarray:
    """The rotation vector (axis × angle, rad) of ``r``, the one of the two ways round whose axis has
    a non-negative component along ``turn_axis`` where the turn is more than a quarter: the
    shortest way, or the longer one (angle 2π − θ about the opposite axis) near half a turn, so that
    the label does not jump there."""
    w = _rotation_vector(r)
    angle = float(np.linalg.norm(w))
    if angle > np.pi / 2 and w @ turn_axis < 0:
        return -w / angle * (2 * np.pi - angle)
    return w


def _rotation_vector(r: np.ndarray) -> np.ndarray:
    """``log(r)`` as an axis × angle vector (rad), the angle in [0, π]."""
    angle = float(np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)))
    if angle < 1e-9:
        return np.zeros(3)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle > np.pi - 1e-6:  # sin ≈ 0: r + I = 2 a aᵀ, its largest column is along the axis
        column = (r + np.eye(3))[:, int(np.argmax(np.diag(r)))]
        return angle * column / np.linalg.norm(column)
    return angle * axis / (2.0 * np.sin(angle))


class GraspTeacher(ObservationPolicy):
    """One arm's approach, grasp and hold in ``ee_delta``, the other arm holding still; SB3-style
    ``predict``. Subclasses name the arm, the tasks, the grasp orientation and the other arm's gripper.

    Per control step, from the observation: holding (``grasp/flags`` of the arm) → no motion, gripper
    closed. On the descent line (within :data:`DESCENT_TOLERANCE` of the segment from the pre-grasp
    point, ``pregrasp_height`` behind the grasp point ``goal/<arm>`` along the approach axis, in the
    grasp orientation) → ``descent_step`` down it, closing near the tube's axis
    (:data:`CLOSE_DISTANCE`). Otherwise → straight toward the pre-grasp point while turning toward the
    grasp orientation (:func:`_turn`), both scaled to arrive together at ``speed`` × the largest
    ``ee_delta`` step, with the elbow swivel channel at ``swivel``.

    Args:
        env: an environment of one of the teacher's tasks in ``control_mode="ee_delta"`` (single,
            Gymnasium vector or SB3 VecEnv): its ``max_ee_delta`` scales the actions.
        speed: fraction of the largest ``ee_delta`` step of the approach, in (0, 1].
        pregrasp_height: distance of the pre-grasp point from the grasp point (m), in [0.02, 0.3].
        descent_step: TCP travel per step on the descent (m), in (0, 0.02].
        swivel: elbow swivel channel during the approach, in [−1, 1] (``None``: the teacher's own).
    """

    #: 0 main, 1 secondary.
    ARM = 1
    #: The core tasks (``env.unwrapped.TASK``) the teacher acts in.
    TASKS: tuple[str, ...] = ("secure", "assembly")
    #: The env ids of those tasks, for error messages.
    IDS = "srl_gym/Secure-v0 or srl_gym/Assembly-v0 (stages 7-8)"
    #: The grasp orientation (world, columns tool x, y, z).
    GRASP_ROTATION = SECONDARY_GRASP_ROTATION
    #: The other arm's gripper channel while this one works (−1 open … +1 closed).
    OTHER_GRIPPER = 1.0
    #: Default elbow swivel of the approach.
    SWIVEL = 0.3

    def __init__(
        self,
        env: Any,
        speed: float = 0.5,
        pregrasp_height: float = 0.10,
        descent_step: float = 0.004,
        swivel: float | None = None,
    ) -> None:
        name = type(self).__name__
        specs = _spec(env)
        for task, cfg in specs:
            config = json.loads(cfg)
            if task not in self.TASKS or config.get("control_mode") != "ee_delta":
                raise ValueError(
                    f"{name} acts in {self.IDS} with control_mode='ee_delta', got task "
                    f"{task!r} in control_mode {config.get('control_mode')!r}"
                )
        swivel = self.SWIVEL if swivel is None else swivel
        for key, value, lo, hi, lo_open in (
            ("speed", speed, 0.0, 1.0, True),
            ("pregrasp_height", pregrasp_height, 0.02, 0.3, False),
            ("descent_step", descent_step, 0.0, 0.02, True),
            ("swivel", swivel, -1.0, 1.0, False),
        ):
            ok = np.isfinite(value) and (lo < value if lo_open else lo <= value) and value <= hi
            if not ok:
                bound = "(" if lo_open else "["
                raise ValueError(f"{key} must be in {bound}{lo}, {hi}], got {value!r}")
        config = json.loads(specs[0][1])
        self.max_translation, self.max_rotation = (float(v) for v in config["max_ee_delta"])
        self.speed, self.pregrasp_height = float(speed), float(pregrasp_height)
        self.descent_step, self.swivel = float(descent_step), float(swivel)
        from . import _core

        layout = _core.Env(specs[0][0], specs[0][1]).observation_layout
        self._slices = {k: slice(a, b) for k, (a, b) in layout.items()}
        arm = ("main", "secondary")[self.ARM]
        self._tool, self._rot, self._gripper = f"{arm}/tool_pos", f"{arm}/tool_rot6", f"{arm}/gripper"
        self._goal = f"goal/{arm}"
        # action channels: this arm's 8 (7 motion + gripper) and the other arm's gripper
        self._base = 8 * self.ARM
        self._other_gripper = 8 * (1 - self.ARM) + 7

    def _field(self, obs: np.ndarray, name: str) -> np.ndarray:
        return np.asarray(obs[self._slices[name]], np.float64)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action for one observation."""
        action = np.zeros(16, np.float32)
        action[self._other_gripper] = self.OTHER_GRIPPER  # gripper channels: −1 open … +1 closed
        b = self._base
        action[b + 7] = -1.0
        if self._field(obs, "grasp/flags")[2 + self.ARM] > 0.5:
            action[b + 7] = 1.0
            return action
        p = self._field(obs, self._tool)
        r = _rotation(self._field(obs, self._rot))
        goal = self._field(obs, self._goal)
        down = self.GRASP_ROTATION[:, 2]
        pre = goal - down * self.pregrasp_height
        along = float((p - pre) @ down)
        lateral = float(np.linalg.norm((p - pre) - down * along))
        turn = _turn(self.GRASP_ROTATION @ r.T)
        descending = (
            lateral < DESCENT_TOLERANCE[0]
            and along > -DESCENT_TOLERANCE[0]
            and np.linalg.norm(turn) < DESCENT_TOLERANCE[1]
        )
        if descending:
            move = pre + down * min(along + self.descent_step, self.pregrasp_height) - p
            axis = self._field(obs, "tube/rot6")[:3]
            offset = p - goal
            along_axis = float(offset @ axis)
            to_axis = float(np.linalg.norm(offset - axis * along_axis))
            gripper_closed = self._field(obs, self._gripper)[0] > 0.5
            at_bottom = along >= self.pregrasp_height - BOTTOM
            reach = CLOSE_DISTANCE[2 if gripper_closed else 1 if at_bottom else 0]
            if to_axis <= reach and abs(along_axis) <= CLOSE_DISTANCE[2]:
                action[b + 7] = 1.0
            steps = max(
                np.linalg.norm(move) / self.max_translation, np.linalg.norm(turn) / self.max_rotation, 1.0
            )
        else:
            move = pre - p
            steps = max(
                np.linalg.norm(move) / (self.speed * self.max_translation),
                np.linalg.norm(turn) / (self.speed * self.max_rotation),
                1.0,
            )
            action[b + 6] = self.swivel
        action[b : b + 3] = move / steps / self.max_translation
        action[b + 3 : b + 6] = turn / steps / self.max_rotation
        return np.clip(action, -1.0, 1.0)


class SecureGraspTeacher(GraspTeacher):
    """Secure-v0: the secondary arm reaches the tube's front part from the worker's left, grasps and
    holds it; the main arm holds still with its gripper closed. The elbow swivels outward during the
    approach (0.3), which keeps the arm ≥ 5 cm from the worker's head (docs/teachers.md)."""


class ReachGraspTeacher(GraspTeacher):
    """Reach-v0 (and Assembly-v0's stage 2): the main arm reaches the tube on the floor, grasps it from
    above in the orientation ``Trace-v0`` starts in, and holds it; the secondary arm holds still with
    its gripper open. No elbow swivel."""

    ARM = 0
    TASKS = ("reach", "assembly")
    IDS = "srl_gym/Reach-v0 or srl_gym/Assembly-v0 (stage 2)"
    GRASP_ROTATION = MAIN_GRASP_ROTATION
    OTHER_GRIPPER = -1.0
    SWIVEL = 0.0


#: The teachers by name (the ``teacher`` entry of ``baselines/imitate.py``'s configs).
TEACHERS: dict[str, type[GraspTeacher]] = {
    "secure_grasp": SecureGraspTeacher,
    "reach_grasp": ReachGraspTeacher,
}


def make_teacher(name: str, env: Any, **kwargs: Any) -> GraspTeacher:
    """The teacher ``name`` (one of :data:`TEACHERS`) for ``env``, with its keyword arguments."""
    if name not in TEACHERS:
        raise ValueError(f"unknown teacher {name!r}; the teachers are {sorted(TEACHERS)}")
    return TEACHERS[name](env, **kwargs)
