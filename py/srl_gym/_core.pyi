"""Type stubs of the native module ``srl_gym._core`` (kept in sync with ``py/src``; checked by tests)."""

from typing import Any, Final

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Float64Array = npt.Float64Array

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
    def inverse_kinematics(
        self, target: ArrayLike, q_seed: ArrayLike | None = None, seed: int = 0
    ) -> tuple[Float64Array, bool]: ...
    def to_mjcf(self) -> str:
        """A standalone MuJoCo MJCF document of this arm (body frames = link frames)."""

Float32Array = npt.NDArray[np.float32]
BoolArray = npt.NDArray[np.bool_]
UInt8Array = npt.NDArray[np.uint8]
Camera = dict[str, Any]

class Env:
    """One SRL environment: ``Env(task, overrides_json)``, task ``"assembly"|"reach"|"trace"|"secure"``,
    overrides a JSON object of ``EnvConfig`` fields (unknown fields raise :class:`InvalidOptionError`)."""

    def __init__(self, task: str, overrides_json: str = "{}") -> None: ...
    def reset(self, seed: int, stage: int | None = None) -> Float32Array:
        """Starts an episode from ``seed`` (at ``stage`` 1..8 if given); the observation."""
    def step(self, action: ArrayLike) -> tuple[Float32Array, float, bool, bool, dict[str, Any]]:
        """``(obs, reward, terminated, truncated, info)``; bad shape/NaN: :class:`InvalidInputError`,
        nothing changed; after the end or before reset: :class:`InvalidCallError`."""
    def observation(self) -> Float32Array:
        """The current observation (a copy)."""
    @property
    def obs_size(self) -> int: ...
    @property
    def action_size(self) -> int: ...
    @property
    def observation_layout(self) -> dict[str, tuple[int, int]]:
        """``{field: (start, stop)}``."""
    @property
    def observation_docs(self) -> dict[str, str]:
        """``{field: meaning with units}``."""
    @property
    def config_json(self) -> str:
        """The complete configuration as JSON."""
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
    def render(self, width: int = 480, height: int = 480, camera: Camera | None = None) -> UInt8Array:
        """``(height, width, 3)`` RGB; camera: ``None`` or a dict of distance, azimuth, elevation, fovy,
        target."""

class BatchEnv:
    """N environments stepped in parallel: ``BatchEnv(task, overrides_json, num_envs, threads)``; env ``i``
    is reset with ``seed + i``."""

    def __init__(
        self, task: str, overrides_json: str = "{}", num_envs: int = 1, threads: int = 1
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def threads(self) -> int: ...
    @property
    def obs_size(self) -> int: ...
    @property
    def observation_layout(self) -> dict[str, tuple[int, int]]: ...
    @property
    def observation_docs(self) -> dict[str, str]: ...
    @property
    def config_json(self) -> str: ...
    def reset(self, seed: int, stage: int | None = None) -> Float32Array:
        """Resets every env (``seed + i``); ``(N, obs)`` (a copy)."""
    def reset_one(self, i: int, seed: int, stage: int | None = None) -> Float32Array:
        """Resets env ``i``; its observation (also written into the obs buffer)."""
    def step(
        self, actions: ArrayLike, active: BoolArray | None = None
    ) -> tuple[Float32Array, Float64Array, BoolArray, BoolArray]:
        """Steps every env (or the ``active`` ones) with ``actions`` ``(N, 16)``; returns the preallocated
        buffers ``(obs, rewards, terminated, truncated)``, overwritten by the next call."""
    def observations(self) -> Float32Array:
        """``(N, obs)`` (a copy)."""
    def infos(self) -> dict[str, Any]:
        """The last step's infos as arrays (``valid`` marks envs that stepped since their reset)."""
    def info(self, i: int) -> dict[str, Any] | None:
        """Env ``i``'s last info in the single-env format."""
    def done(self) -> BoolArray:
        """``(N,)``: which envs need a reset."""
    def metrics(self, i: int) -> dict[str, Any] | None: ...
    def get_state(self, i: int) -> str: ...
    def set_state(self, i: int, state: str) -> None: ...
    def render(
        self, i: int = 0, width: int = 480, height: int = 480, camera: Camera | None = None
    ) -> UInt8Array: ...

class Expert:
    """The trajectory-based expert for one environment (acts on observations only)."""

    def __init__(
        self, task_name: str, overrides_json: str = "{}", seed: int = 0, method_name: str = "gd_rrt_connect"
    ) -> None: ...
    def reset(self) -> None: ...
    def act(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]: ...
    @property
    def targets(self) -> Float64Array: ...
    @property
    def plans(self) -> list[dict[str, Any]]: ...

def plan(
    start: ArrayLike,
    goal: ArrayLike,
    obstacles_json: str = "[]",
    method_name: str = "gd_rrt_connect",
    seed: int = 0,
    max_iterations: int = 2000,
    step_size: float = 0.04,
    avatar_pose: str = "standing",
) -> dict[str, Any]: ...
def is_valid(q: ArrayLike, obstacles_json: str = "[]", avatar_pose: str = "standing") -> bool: ...
def planner_benchmark(
    runs: int, method_name: str, max_iterations: int = 2000, step_size: float = 0.04
) -> tuple[list[dict[str, Any]], Float64Array, Float64Array, str]: ...
