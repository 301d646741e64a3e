"""The shared Gymnasium env over ``srl_gym._core.Env``; one subclass per env id (see ``assembly_v0`` etc.).

Constructor keywords are translated into an ``EnvConfig`` JSON override by :func:`config_overrides`; the
Rust core validates every value (ranges, names) and raises ``InvalidOptionError`` (a ``ValueError``)
naming the field. Defaults live in one place, the Rust ``EnvConfig``: a keyword left at ``None`` keeps it.
"""

from __future__ import annotations

import json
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
#: A step limit the core never reaches: the single env leaves truncation to Gymnasium's ``TimeLimit``.
NO_LIMIT = 2**53

#: ``EnvConfig`` field of each keyword whose name differs.
_RENAMED = {"reward_weights": "reward"}


def check_kwargs(kwargs: dict[str, Any], allowed: tuple[str, ...], what: str) -> None:
    """Raises ``ValueError`` listing the allowed keywords if ``kwargs`` has any other."""
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise ValueError(
            f"{what} got unknown keyword argument(s) {', '.join(map(repr, unknown))}; "
            f"allowed: {', '.join(allowed)}"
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
    out: dict[str, Any] = {}
    for key, value in kwargs.items():
        if value is None or key == "randomize":
            continue
        if key in ("randomization", "reward_weights", "tube") and not isinstance(value, dict):
            raise ValueError(f"{key} must be a dict of fields, got {type(value).__name__}")
        out[_RENAMED.get(key, key)] = dict(value) if isinstance(value, dict) else value
    if kwargs.get("randomize") is not None:
        out.setdefault("randomization", {})["enabled"] = bool(kwargs["randomize"])
    return out


def check_render_args(render_mode: str | None, width: int, height: int, camera: dict | None) -> None:
    """Raises ``ValueError`` for an unknown render mode, a bad size or a camera that is not a dict."""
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
            raise RuntimeError(
                "render_mode='human' needs matplotlib (pip install matplotlib); "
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
    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"], "render_fps": 50}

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
        )
        overrides["max_episode_steps"] = NO_LIMIT
        self._core = _core.Env(self.TASK, json.dumps(overrides))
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
        super().reset(seed=seed)
        core_seed = seed if seed is not None else int(self.np_random.integers(SEED_BOUND))
        obs = self._core.reset(core_seed, stage)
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

    # -- SRL extras ------------------------------------------------------------------------------------

    def get_state(self) -> str:
        """The whole simulation state as JSON (resume, inspect, or reset to it with :meth:`set_state`)."""
        return self._core.get_state()

    def set_state(self, state: str) -> None:
        """Restores a state from :meth:`get_state`; the episode then continues bit-identically."""
        self._core.set_state(state)

    @property
    def metrics(self) -> dict[str, Any] | None:
        """The episode's running measures (max/RMS tracing error, contact steps, stage start times...)."""
        return self._core.metrics

    @property
    def observation(self) -> np.ndarray:
        """The current observation (a copy)."""
        return self._core.observation()
