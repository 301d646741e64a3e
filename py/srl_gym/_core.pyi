"""Type stubs of the native module ``srl_gym._core`` (kept in sync with ``py/src``; checked by tests)."""

from typing import Any, Final, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Self, disjoint_base

_ArrayLike = npt.ArrayLike
_Float64Array = npt.NDArray[np.float64]

__all__ = [
    "ACTION_SIZE",
    "AVATAR_POSES",
    "CONTROL_MODES",
    "DT",
    "INFO_FIELDS",
    "REWARD_TERMS",
    "STAGE_NAMES",
    "TASK_VARIANTS",
    "BatchEnv",
    "Env",
    "EnvSpec",
    "Expert",
    "Gen3",
    "InternalError",
    "InvalidCallError",
    "InvalidInputError",
    "InvalidModelError",
    "InvalidOptionError",
    "InvalidStateError",
    "JointLimitError",
    "SimulationDivergedError",
    "SrlGymError",
    "__version__",
    "is_valid",
    "plan",
    "planner_benchmark",
]

__version__: Final[str]

#: Number of action channels: per arm 7 joints and 1 gripper (16).
ACTION_SIZE: Final[int]
#: The stages' names; stage ``k`` (1..8) is ``STAGE_NAMES[k - 1]``.
STAGE_NAMES: Final[tuple[str, ...]]
#: Values of ``control_mode``: ``"torque"``, ``"joint_delta"``, ``"joint_position"``, ``"ee_delta"``.
CONTROL_MODES: Final[tuple[str, ...]]
#: Default physics time step (s).
DT: Final[float]
#: Task variants (``Env(task)``): ``"assembly"``, ``"reach"``, ``"trace"``, ``"secure"``.
TASK_VARIANTS: Final[tuple[str, ...]]
#: Names of the reward terms, the keys of ``info["reward_terms"]``, in the core's order.
REWARD_TERMS: Final[tuple[str, ...]]
#: Worker postures of the planning queries: ``"standing"``, ``"squatting"``.
AVATAR_POSES: Final[tuple[str, ...]]
#: Every key of a step's (and a reset's) info: ``(name, dtype, shape, doc)``; dtype ``"int64"``,
#: ``"bool"``, ``"float64"``, ``"str"`` or ``"dict[str, float64]"`` (``reward_terms``), shape of one
#: value (``()`` for scalars).
INFO_FIELDS: Final[tuple[tuple[str, str, tuple[int, ...], str], ...]]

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

@final
class Gen3:
    """The Kinova Gen3 7-DoF arm (Gen3-lite gripper base merged into the bracelet), fixed base.

    All quantities are in the arm's base frame (``base_link``), SI units, float64. Inputs are any
    array-like convertible to float64 of the stated shape; a wrong shape or a NaN/inf raises
    :class:`InvalidInputError` (a ``ValueError``) naming the argument. Joint limits are reported,
    not enforced, by these methods.
    """

    def __new__(cls) -> Self: ...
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
    def lower_limits(self) -> _Float64Array:
        """(7,) rad; ``-inf`` for continuous joints."""
    @property
    def upper_limits(self) -> _Float64Array:
        """(7,) rad; ``+inf`` for continuous joints."""
    @property
    def velocity_limits(self) -> _Float64Array:
        """(7,) rad/s."""
    @property
    def torque_limits(self) -> _Float64Array:
        """(7,) N·m."""
    def forward_kinematics(self, q: _ArrayLike) -> _Float64Array:
        """(4, 4) pose of the tool centre point in the base frame."""
    def link_poses(self, q: _ArrayLike) -> _Float64Array:
        """(8, 4, 4) frames of ``base_link`` … ``bracelet_link`` in the base frame."""
    def jacobian(self, q: _ArrayLike) -> _Float64Array:
        """(6, 7) geometric tool Jacobian, rows linear then angular, base axes."""
    def mass_matrix(self, q: _ArrayLike) -> _Float64Array:
        """(7, 7) joint-space mass matrix ``M(q)`` (rigid-body terms only)."""
    def bias_forces(
        self, q: _ArrayLike, qd: _ArrayLike, gravity: _ArrayLike | None = (0.0, 0.0, -9.81)
    ) -> _Float64Array:
        """(7,) ``C(q, qd) qd + g(q)`` in N·m."""
    def inverse_dynamics(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        qdd: _ArrayLike,
        gravity: _ArrayLike | None = (0.0, 0.0, -9.81),
    ) -> _Float64Array:
        """(7,) ``M(q) qdd + C(q, qd) qd + g(q)`` in N·m (RNEA)."""
    def forward_dynamics(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        tau: _ArrayLike,
        gravity: _ArrayLike | None = (0.0, 0.0, -9.81),
    ) -> _Float64Array:
        """(7,) ``M(q)^-1 (tau - C(q, qd) qd - g(q))`` in rad/s² (ABA, rigid-body only)."""
    def inverse_kinematics(
        self, target: _ArrayLike, q_seed: _ArrayLike | None = None, seed: int = 0
    ) -> tuple[_Float64Array, bool]: ...
    def to_mjcf(self) -> str:
        """A standalone MuJoCo MJCF document of this arm (body frames = link frames)."""

_Float32Array = npt.NDArray[np.float32]
_BoolArray = npt.NDArray[np.bool_]
_UInt8Array = npt.NDArray[np.uint8]
_Camera = dict[str, Any]

_Info = dict[str, Any]

@disjoint_base
class EnvSpec:
    """What :class:`Env` and :class:`BatchEnv` share about their configuration (their base class)."""

    @property
    def obs_size(self) -> int:
        """Length of the observation vector."""
    @property
    def action_size(self) -> int:
        """Number of action channels (:data:`ACTION_SIZE`)."""
    @property
    def observation_layout(self) -> dict[str, tuple[int, int]]:
        """``{field: (start, stop)}``."""
    @property
    def observation_docs(self) -> dict[str, str]:
        """``{field: meaning with units}``."""
    @property
    def config_json(self) -> str:
        """The complete configuration as JSON."""

@final
class Env(EnvSpec):
    """One SRL environment: ``Env(task, overrides_json)``, task ``"assembly"|"reach"|"trace"|"secure"``,
    overrides a JSON object of ``EnvConfig`` fields (unknown fields raise :class:`InvalidOptionError`)."""

    def __new__(cls, task: str, overrides_json: str = "{}") -> Self: ...
    def reset(self, seed: int, stage: int | None = None) -> _Float32Array:
        """Starts an episode from ``seed`` (at ``stage`` 1..8 if given); the observation."""
    def info(self) -> _Info | None:
        """The info of the last reset or step (every key of :data:`INFO_FIELDS`); ``None`` before the
        first reset."""
    def step(self, action: _ArrayLike) -> tuple[_Float32Array, float, bool, bool, _Info]:
        """``(obs, reward, terminated, truncated, info)``; bad shape/NaN: :class:`InvalidInputError`,
        nothing changed; after the end or before reset: :class:`InvalidCallError`."""
    def observation(self) -> _Float32Array:
        """The current observation (a copy)."""
    @property
    def done(self) -> bool:
        """Whether ``step`` would raise (episode ended or never started)."""
    @property
    def metrics(self) -> dict[str, Any] | None:
        """The episode's running measures (``None`` before the first reset)."""
    def get_state(self) -> str:
        """The whole simulation state as JSON."""
    def set_state(self, state: str) -> None:
        """Restores a state from :meth:`get_state` (bit-exact); :class:`InvalidStateError` if bad."""
    def render(self, width: int = 480, height: int = 480, camera: _Camera | None = None) -> _UInt8Array:
        """``(height, width, 3)`` RGB; camera: ``None`` or a dict of distance, azimuth, elevation, fovy,
        target."""

@final
class BatchEnv(EnvSpec):
    """N environments stepped in parallel: ``BatchEnv(task, overrides_json, num_envs, threads)``; env ``i``
    is reset with ``seed + i``."""

    def __new__(cls, task: str, overrides_json: str = "{}", num_envs: int = 1, threads: int = 1) -> Self: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def threads(self) -> int: ...
    def reset(self, seed: int, stage: int | None = None) -> _Float32Array:
        """Resets every env (``seed + i``); ``(N, obs)`` (a copy)."""
    def reset_one(self, i: int, seed: int, stage: int | None = None) -> _Float32Array:
        """Resets env ``i``; its observation (also written into the obs buffer)."""
    def step(
        self, actions: _ArrayLike, active: _BoolArray | None = None
    ) -> tuple[_Float32Array, _Float64Array, _BoolArray, _BoolArray]:
        """Steps every env (or the ``active`` ones) with ``actions`` ``(N, 16)``; returns the preallocated
        buffers ``(obs, rewards, terminated, truncated)``, overwritten by the next call."""
    def observations(self) -> _Float32Array:
        """``(N, obs)`` (a copy)."""
    def infos(self, masks: bool = False) -> dict[str, Any]:
        """Every env's info of its last reset or step as columns, one per key of :data:`INFO_FIELDS`
        (``(N, ...)`` arrays; ``reward_terms`` a dict of ``(N,)`` arrays); with ``masks`` an all-``True``
        ``_key`` bool array beside every key (nested ones included; one read-only array, shared by the
        masks of one call); :class:`InvalidCallError` before every env was reset."""
    def info_dicts(self) -> list[_Info]:
        """Every env's info of its last reset or step in the single-env format, one dict per env;
        :class:`InvalidCallError` before every env was reset."""
    def info(self, i: int) -> _Info | None:
        """Env ``i``'s info of its last reset or step in the single-env format (``None`` before its
        first reset)."""
    def done(self) -> _BoolArray:
        """``(N,)``: which envs need a reset."""
    def any_done(self) -> bool:
        """Whether any env needs a reset (``done().any()`` without the array)."""
    def metrics(self, i: int) -> dict[str, Any] | None: ...
    def get_state(self, i: int) -> str: ...
    def set_state(self, i: int, state: str) -> None: ...
    def render(
        self, i: int = 0, width: int = 480, height: int = 480, camera: _Camera | None = None
    ) -> _UInt8Array: ...

@final
class Expert:
    """The trajectory-based expert for one environment (acts on observations only)."""

    def __new__(
        cls,
        task_name: str,
        overrides_json: str = "{}",
        seed: int = 0,
        method_name: str = "gd_rrt_connect",
        options: dict[str, float] | None = None,
        approach_from_observation: bool = False,
    ) -> Self: ...
    def reset(self) -> None: ...
    def act(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]: ...
    @property
    def targets(self) -> _Float64Array: ...
    @property
    def plans(self) -> list[dict[str, Any]]: ...

def plan(
    start: _ArrayLike,
    goal: _ArrayLike,
    obstacles_json: str = "[]",
    method_name: str = "gd_rrt_connect",
    seed: int = 0,
    max_iterations: int = 2000,
    step_size: float = 0.04,
    avatar_pose: str = "standing",
) -> dict[str, Any]: ...
def is_valid(q: _ArrayLike, obstacles_json: str = "[]", avatar_pose: str = "standing") -> bool: ...
def planner_benchmark(
    runs: int, method_name: str, max_iterations: int = 2000, step_size: float = 0.04
) -> tuple[list[dict[str, Any]], _Float64Array, _Float64Array, str]: ...
