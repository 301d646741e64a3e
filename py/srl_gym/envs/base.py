"""The shared Gymnasium env over ``srl_gym._core.Env``; one subclass per env id (see ``assembly_v0`` etc.).

Constructor keywords are translated into an ``EnvConfig`` JSON override by :func:`config_overrides`; the
Rust core validates every value (ranges, names) and raises ``InvalidOptionError`` (a ``ValueError``)
naming the field. Defaults live in one place, the Rust ``EnvConfig``: a keyword left at ``None`` keeps it.
An unknown keyword raises :class:`UnknownArgumentError`, both a ``TypeError`` (Python's convention, which
clients such as TorchRL probe for) and a ``ValueError``.

An env pickles, cloudpickles and deep-copies: its configuration, simulation state (``get_state``),
``np_random`` and render settings travel, and the copy continues bit-identically. Seeds are any
non-negative integer (:func:`core_seed`); a ``reset`` that raises changes nothing, ``np_random`` included.
"""

from __future__ import annotations

import importlib.util
import json
import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from srl_gym import _core

#: Keywords that configure the simulation (forwarded to the Rust ``EnvConfig``).
CONFIG_KWARGS = (
    "control_mode",
    "frame_skip",
    "randomize",
    "randomization",
    "reward_weights",
    "terminate_on_contact",
    "contact_margin",
    "tracing_tolerance",
    "gravity_feedforward",
    "max_joint_delta",
    "tube",
    "max_ee_delta",
    "max_ee_swivel",
    "perturbation",
    "compliance",
)
#: Values of ``control_mode`` (the core's).
CONTROL_MODES: tuple[str, ...] = _core.CONTROL_MODES
#: Keywords of the Gymnasium wrapper itself.
RENDER_KWARGS = ("render_mode", "width", "height", "camera")
#: Every keyword a single env accepts.
ALLOWED_KWARGS = CONFIG_KWARGS + RENDER_KWARGS

#: Physics time step (s), the Rust default; frames per second = 1 / (DT * frame_skip).
DT: float = _core.DT
#: Seeds handed to the Rust core are drawn from ``[0, SEED_BOUND)`` when ``reset(seed=None)``.
SEED_BOUND = 2**63
#: The Rust core takes seeds below this (u64); larger seeds are mapped into ``[0, SEED_BOUND)``.
CORE_SEED_LIMIT = 2**64
#: Whether ``render_mode="human"`` can work here (it draws with Matplotlib, the ``human`` extra).
HAS_MATPLOTLIB = importlib.util.find_spec("matplotlib") is not None
#: What to install for ``render_mode="human"``.
HUMAN_EXTRA_HINT = "pip install 'srl-gym[human]' (or pip install matplotlib)"
#: A step limit the core never reaches: the single env leaves truncation to its wrappers
#: (:class:`srl_gym.envs.time_limit.DurationLimit`, Gymnasium's ``TimeLimit``).
NO_LIMIT = 2**53

#: ``EnvConfig`` field of each keyword whose name differs.
_RENAMED = {"reward_weights": "reward"}


class UnknownArgumentError(_core.SrlGymError, TypeError, ValueError):
    """An unknown keyword argument: a ``TypeError`` as Python's own functions raise (clients such as
    TorchRL probe keywords and catch that), and a ``ValueError`` as documented before; the message lists
    the allowed keywords."""


def check_kwargs(kwargs: dict[str, Any], allowed: tuple[str, ...], what: str) -> None:
    """Raises :class:`UnknownArgumentError` listing the allowed keywords if ``kwargs`` has any other."""
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        # Python's own wording, which clients match (TorchRL drops ``frameskip`` on exactly this).
        raise UnknownArgumentError(
            f"{what} got an unexpected keyword argument {unknown[0]!r}: unknown keyword argument(s) "
            f"{', '.join(map(repr, unknown))}; allowed: {', '.join(allowed)}"
        )


def config_overrides(**kwargs: Any) -> dict[str, Any]:
    """The ``EnvConfig`` JSON override (a dict) for the given :data:`CONFIG_KWARGS` (``None``: default).

    >>> config_overrides(control_mode="torque", randomize=False)
    {'control_mode': 'torque', 'randomization': {'enabled': False}}
    """
    check_kwargs(kwargs, CONFIG_KWARGS, "srl_gym env")
    mode = kwargs.get("control_mode")
    if mode is not None and mode not in CONTROL_MODES:
        # Checked here so the message names the keyword (the core's serde error names only `config`).
        raise _core.InvalidOptionError(
            f"control_mode must be one of {', '.join(map(repr, CONTROL_MODES))}, got {mode!r}"
        )
    if kwargs.get("max_ee_delta") is not None:
        kwargs = {**kwargs, "max_ee_delta": _ee_delta_pair(kwargs["max_ee_delta"])}
    swivel = kwargs.get("max_ee_swivel")
    if swivel is not None and not (isinstance(swivel, int | float) and math.isfinite(swivel)):
        # JSON has no NaN/inf: checked here so the message names the keyword.
        raise _core.InvalidOptionError(f"max_ee_swivel must be a finite number in (0, 1] rad, got {swivel!r}")
    out: dict[str, Any] = {}
    for key, value in kwargs.items():
        if value is None or key == "randomize":
            continue
        if key in ("randomization", "reward_weights", "tube") and not isinstance(value, dict):
            raise ValueError(f"{key} must be a dict of fields, got {type(value).__name__}")
        if key == "perturbation" and not isinstance(value, str | dict):
            raise ValueError(
                "perturbation must be a preset name ('none', 'mild', 'harsh') or a dict of fields, "
                f"got {type(value).__name__}"
            )
        if key == "compliance" and not isinstance(value, str | dict):
            raise ValueError(
                "compliance must be a preset name ('none', 'admittance') or a dict of fields, "
                f"got {type(value).__name__}"
            )
        out[_RENAMED.get(key, key)] = dict(value) if isinstance(value, dict) else value
    if kwargs.get("randomize") is not None:
        out.setdefault("randomization", {})["enabled"] = bool(kwargs["randomize"])
    return out


def _ee_delta_pair(value: Any) -> list[float]:
    """``max_ee_delta`` as the core's ``[translation_m, rotation_rad]``: a pair of real numbers (the core
    checks their range); anything else raises ``InvalidOptionError`` naming the keyword."""
    try:
        pair = [float(v) for v in value]
    except (TypeError, ValueError):
        pair = []
    if len(pair) != 2 or isinstance(value, str | bytes | dict) or not all(map(math.isfinite, pair)):
        raise _core.InvalidOptionError(
            f"max_ee_delta must be a pair (translation_m, rotation_rad) of numbers in (0, 1], got {value!r}"
        )
    return pair


def check_seed(seed: Any) -> int | None:
    """``seed`` as a Python int (``None`` stays ``None``): any non-negative integer, NumPy's included;
    a negative value, a ``bool``, a float or any other type raises ``ValueError``."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(f"seed must be None or a non-negative integer, got {type(seed).__name__} {seed!r}")
    if seed < 0:
        raise ValueError(f"seed must be None or a non-negative integer, got {seed}")
    return int(seed)


def core_seed(seed: int | None, rng: np.random.Generator) -> int:
    """The Rust core's u64 seed for a (checked) reset ``seed``: the seed itself below 2**64, else (and
    for ``None``) a draw from ``rng``, which Gymnasium has just seeded from it (deterministic)."""
    if seed is not None and seed < CORE_SEED_LIMIT:
        return seed
    return int(rng.integers(SEED_BOUND))


def render_modes() -> list[str]:
    """The render modes that work in this installation (``"human"`` only with Matplotlib)."""
    return ["rgb_array", "human"] if HAS_MATPLOTLIB else ["rgb_array"]


def check_render_args(render_mode: str | None, width: int, height: int, camera: dict | None) -> None:
    """Raises ``ValueError`` for an unknown render mode, a bad size or a camera that is not a dict."""
    if render_mode == "human" and not HAS_MATPLOTLIB:
        raise gym.error.DependencyNotInstalled(
            f"render_mode='human' needs matplotlib, not installed: {HUMAN_EXTRA_HINT}; "
            "render_mode='rgb_array' returns the frames as arrays"
        )
    if render_mode not in (None, "rgb_array", "human"):
        raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
    ints = isinstance(width, int | np.integer) and isinstance(height, int | np.integer)
    if not ints or min(width, height) < 1:
        raise ValueError(f"width and height must be positive integers, got {width!r}, {height!r}")
    if camera is not None and not isinstance(camera, dict):
        raise ValueError(
            f"camera must be None or a dict(distance, azimuth, elevation, fovy, target), got {camera!r}"
        )


def check_options(options: dict[str, Any] | None) -> int | None:
    """The ``stage`` reset option (``None`` if absent); other keys raise ``ValueError``."""
    if not options:
        return None
    check_kwargs(options, ("stage",), "reset(options=...)")
    stage = options.get("stage")
    if stage is None:
        return None
    if isinstance(stage, bool) or not isinstance(stage, int | np.integer) or stage < 1:
        raise ValueError(f"options['stage'] must be an integer stage number 1..8, got {stage!r}")
    return int(stage)


def observation_table(layout: dict[str, tuple[int, int]], docs: dict[str, str]) -> str:
    """The observation layout as a reStructuredText table (for docstrings and the README)."""
    rows = [(f"{a}:{b}", name, docs[name]) for name, (a, b) in layout.items()]
    titles = ("slice", "field", "meaning (units)")
    widths = [max(len(r[k]) for r in [*rows, titles]) for k in range(3)]
    rule = "  ".join("=" * w for w in widths)
    header = "  ".join(h.ljust(w) for h, w in zip(titles, widths, strict=True)).rstrip()
    lines = [rule, header, rule]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    return "\n".join([*lines, rule])


class HumanViewer:
    """Shows ``rgb_array`` frames in a Matplotlib window (``render_mode="human"``), never blocking."""

    def __init__(self, fps: float) -> None:
        try:
            import matplotlib.pyplot as plt
        except ImportError as e:  # pragma: no cover - depends on the installation
            raise gym.error.DependencyNotInstalled(
                f"render_mode='human' needs matplotlib: {HUMAN_EXTRA_HINT}; "
                "use render_mode='rgb_array' to get frames as arrays"
            ) from e
        self._plt = plt
        self._fps = fps
        self._fig = None
        self._image = None

    def show(self, frame: np.ndarray) -> None:
        plt = self._plt
        if self._fig is None or not plt.fignum_exists(self._fig.number):
            plt.ion()
            self._fig, ax = plt.subplots(num="SRL Gym")
            ax.set_axis_off()
            self._image = ax.imshow(frame)
            self._fig.tight_layout()
        else:
            self._image.set_data(frame)
        self._fig.canvas.draw_idle()
        plt.pause(1e-3)

    def close(self) -> None:
        if self._fig is not None:
            self._plt.close(self._fig)
            self._fig = None


class SrlEnv(gym.Env[np.ndarray, np.ndarray]):
    """Base class of the SRL Gym envs; subclasses set :attr:`TASK` and document the variant.

    See :mod:`srl_gym.envs.assembly_v0` for the full specification (shared by every variant).
    """

    #: Rust task variant: ``"assembly"``, ``"reach"``, ``"trace"`` or ``"secure"``.
    TASK: ClassVar[str] = "assembly"
    #: The id's time limit in simulated seconds (``srl_gym.envs.time_limit``); set by each variant.
    EPISODE_SECONDS: ClassVar[float] = 80.0
    metadata: ClassVar[dict[str, Any]] = {"render_modes": render_modes(), "render_fps": 50}

    def __init__(
        self,
        control_mode: str | None = None,
        frame_skip: int | None = None,
        randomize: bool | None = None,
        randomization: dict[str, Any] | None = None,
        reward_weights: dict[str, float] | None = None,
        terminate_on_contact: bool | None = None,
        contact_margin: float | None = None,
        tracing_tolerance: float | None = None,
        gravity_feedforward: bool | None = None,
        max_joint_delta: float | None = None,
        tube: dict[str, float] | None = None,
        max_ee_delta: tuple[float, float] | None = None,
        max_ee_swivel: float | None = None,
        perturbation: str | dict[str, Any] | None = None,
        compliance: str | dict[str, Any] | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera: dict[str, Any] | None = None,
        **unknown: Any,
    ) -> None:
        check_kwargs(unknown, ALLOWED_KWARGS, type(self).__name__)
        check_render_args(render_mode, width, height, camera)
        overrides = config_overrides(
            control_mode=control_mode,
            frame_skip=frame_skip,
            randomize=randomize,
            randomization=randomization,
            reward_weights=reward_weights,
            terminate_on_contact=terminate_on_contact,
            contact_margin=contact_margin,
            tracing_tolerance=tracing_tolerance,
            gravity_feedforward=gravity_feedforward,
            max_joint_delta=max_joint_delta,
            tube=tube,
            max_ee_delta=max_ee_delta,
            max_ee_swivel=max_ee_swivel,
            perturbation=perturbation,
            compliance=compliance,
        )
        overrides["max_episode_steps"] = NO_LIMIT
        self._overrides_json = json.dumps(overrides)
        self._core = _core.Env(self.TASK, self._overrides_json)
        self.config: dict[str, Any] = json.loads(self._core.config_json)
        self.observation_layout: dict[str, tuple[int, int]] = self._core.observation_layout
        self.observation_docs: dict[str, str] = self._core.observation_docs
        self.dt = self.config["dt"] * self.config["frame_skip"]
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.dt)}
        self.action_space = spaces.Box(-1.0, 1.0, (self._core.action_size,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self._core.obs_size,), np.float32)
        self.render_mode = render_mode
        self.width, self.height, self.camera = int(width), int(height), camera
        self._viewer: HumanViewer | None = None

    # -- Gymnasium API ---------------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode. ``seed=None`` draws the core's seed from ``self.np_random``;
        ``options={"stage": k}`` starts at stage ``k`` (within the variant's stages)."""
        stage = check_options(options)
        seed = check_seed(seed)
        # A reset that raises must change nothing: keep the generator (and its state) to restore.
        saved_rng, saved_seed = self._np_random, self._np_random_seed
        saved_rng_state = None if saved_rng is None else saved_rng.bit_generator.state
        try:
            super().reset(seed=seed)
            obs = self._core.reset(core_seed(seed, self.np_random), stage)
        except BaseException:
            if saved_rng is not None:
                saved_rng.bit_generator.state = saved_rng_state
            self._np_random, self._np_random_seed = saved_rng, saved_seed
            raise
        info = self._core.info()
        if info is None:  # every reset sets it
            raise _core.InternalError("no info after reset (a bug in srl_gym: please report)")
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self._core.step(action)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the frame ``(height, width, 3)`` uint8; ``human``: shows it; ``None``: nothing."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human' to make()"
            )
            return None
        frame = self._core.render(self.width, self.height, self.camera)
        if self.render_mode == "rgb_array":
            return frame
        if self._viewer is None:
            self._viewer = HumanViewer(self.metadata["render_fps"])
        self._viewer.show(frame)
        return None

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # -- pickling and copies --------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        """Everything but the native core (its config and simulation state travel as JSON) and the
        viewer window (a copy opens its own)."""
        state = self.__dict__.copy()
        del state["_core"]
        state["_viewer"] = None
        try:
            state["_sim_state"] = self._core.get_state()
        except _core.InvalidCallError:  # never reset: the copy is fresh too
            state["_sim_state"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        sim_state = state.pop("_sim_state")
        self.__dict__.update(state)
        self._core = _core.Env(self.TASK, self._overrides_json)
        if sim_state is not None:
            self._core.set_state(sim_state)

    # -- SRL extras ------------------------------------------------------------------------------------

    def get_state(self) -> str:
        """The whole simulation state as JSON (resume, inspect, or reset to it with :meth:`set_state`)."""
        return self._core.get_state()

    def set_state(self, state: str) -> None:
        """Restores a state from :meth:`get_state`; the episode then continues bit-identically.

        A state of another id, another state-format version or a corrupted text raises
        ``InvalidStateError`` (a ``ValueError``) naming why, and changes nothing."""
        self._core.set_state(state)

    @property
    def metrics(self) -> dict[str, Any] | None:
        """The episode's running measures (max/RMS tracing error, contact steps, stage start times...)."""
        return self._core.metrics

    @property
    def observation(self) -> np.ndarray:
        """The current observation (a copy)."""
        return self._core.observation()
