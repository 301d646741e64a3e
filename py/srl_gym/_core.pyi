"""Type stubs of the native module ``srl_gym._core`` (kept in sync with ``py/src``; checked by tests)."""

from typing import Final

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Float64Array = npt.NDArray[np.float64]

__version__: Final[str]

class SrlGymError(Exception):
    """Base class of every error raised by srl_gym."""

class InvalidModelError(SrlGymError, ValueError):
    """A model file could not be parsed or failed validation."""

class InvalidInputError(SrlGymError, ValueError):
    """An argument has the wrong shape or contains NaN/inf."""

class JointLimitError(InvalidInputError):
    """A joint value lies outside its position limits."""

class InvalidOptionError(SrlGymError, ValueError):
    """An option or keyword has a value that is not allowed."""

class InvalidStateError(SrlGymError, ValueError):
    """A serialized state could not be parsed or does not match the model."""

class InvalidCallError(SrlGymError, RuntimeError):
    """An operation was called in a state where it is not allowed."""

class SimulationDivergedError(SrlGymError, RuntimeError):
    """The simulation state became invalid (NaN, explosion)."""

class InternalError(SrlGymError, RuntimeError):
    """A bug in srl_gym (a Rust panic caught at the boundary); please report it."""

class Gen3:
    """The Kinova Gen3 7-DoF arm (Gen3-lite gripper base merged into the bracelet), fixed base.

    All quantities are in the arm's base frame (``base_link``), SI units, float64. Inputs are any
    array-like convertible to float64 of the stated shape; a wrong shape or a NaN/inf raises
    :class:`InvalidInputError` (a ``ValueError``) naming the argument. Joint limits are reported,
    not enforced, by these methods.
    """

    def __init__(self) -> None: ...
    @staticmethod
    def from_json(text: str) -> Gen3:
        """A Gen3-like arm from a model file's text; raises :class:`InvalidModelError`."""
    @property
    def dof(self) -> int:
        """Number of joints (7)."""
    @property
    def name(self) -> str:
        """Model name."""
    @property
    def joint_names(self) -> list[str]:
        """``joint_1`` … ``joint_7``."""
    @property
    def link_names(self) -> list[str]:
        """``base_link`` … ``bracelet_link`` (8), the order of :meth:`link_poses`."""
    @property
    def lower_limits(self) -> Float64Array:
        """(7,) rad; ``-inf`` for continuous joints."""
    @property
    def upper_limits(self) -> Float64Array:
        """(7,) rad; ``+inf`` for continuous joints."""
    @property
    def velocity_limits(self) -> Float64Array:
        """(7,) rad/s."""
    @property
    def torque_limits(self) -> Float64Array:
        """(7,) N·m."""
    def forward_kinematics(self, q: ArrayLike) -> Float64Array:
        """(4, 4) pose of the tool centre point in the base frame."""
    def link_poses(self, q: ArrayLike) -> Float64Array:
        """(8, 4, 4) frames of ``base_link`` … ``bracelet_link`` in the base frame."""
    def jacobian(self, q: ArrayLike) -> Float64Array:
        """(6, 7) geometric tool Jacobian, rows linear then angular, base axes."""
    def mass_matrix(self, q: ArrayLike) -> Float64Array:
        """(7, 7) joint-space mass matrix ``M(q)`` (rigid-body terms only)."""
    def bias_forces(
        self, q: ArrayLike, qd: ArrayLike, gravity: ArrayLike | None = (0.0, 0.0, -9.81)
    ) -> Float64Array:
        """(7,) ``C(q, qd) qd + g(q)`` in N·m."""
    def inverse_dynamics(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        gravity: ArrayLike | None = (0.0, 0.0, -9.81),
    ) -> Float64Array:
        """(7,) ``M(q) qdd + C(q, qd) qd + g(q)`` in N·m (RNEA)."""
    def forward_dynamics(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        gravity: ArrayLike | None = (0.0, 0.0, -9.81),
    ) -> Float64Array:
        """(7,) ``M(q)^-1 (tau - C(q, qd) qd - g(q))`` in rad/s² (ABA, rigid-body only)."""
    def to_mjcf(self) -> str:
        """A standalone MuJoCo MJCF document of this arm (body frames = link frames)."""
