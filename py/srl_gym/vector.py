"""Vector envs over the batched Rust env (``srl_gym._core.BatchEnv``): N envs stepped in parallel by the
calling thread and a rayon pool with the GIL released, one Python call per batch step, into preallocated
NumPy buffers.

:class:`SrlVectorEnv` is a :class:`gymnasium.vector.VectorEnv`, the ``vector_entry_point`` of every id::

    envs = gymnasium.make_vec("srl_gym/Assembly-v0", num_envs=8, vectorization_mode="vector_entry_point",
                              threads=2, autoreset_mode="next_step")

Env ``i`` is seeded with ``seed + i`` (its episode does not depend on ``num_envs`` or ``threads``) and
equals a single ``gymnasium.make(id)`` env reset with that seed, step for step: after an episode ends,
the next episode's core seed is drawn from env ``i``'s own ``np_random`` exactly as the single env's
``reset(seed=None)`` does. Truncation happens inside the Rust batch, at the id's time limit in
simulated seconds (``time_limit``) or after ``max_episode_steps``, whichever comes first (as the single env).

The vector envs and :class:`BatchDriver` pickle, cloudpickle and deep-copy (configuration, every env's
simulation state and generator); a copy continues bit-identically.

:class:`BatchDriver` holds what the Gymnasium and the Stable-Baselines3 adapters (:mod:`srl_gym.sb3`)
share: construction from keywords, seeding, autoreset and info conversion.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from srl_gym import _core
from srl_gym.envs import assembly_v0, reach_v0, secure_v0, trace_v0
from srl_gym.envs.base import (
    CONFIG_KWARGS,
    CORE_SEED_LIMIT,
    NO_LIMIT,
    SEED_BOUND,
    check_kwargs,
    check_options,
    check_render_args,
    check_seed,
    config_overrides,
    core_seed,
)
from srl_gym.envs.time_limit import DEFAULT, check_seconds, episode_steps

#: Keywords of the vector envs besides the single env's.
VECTOR_KWARGS = ("threads", "max_episode_steps", "time_limit", "autoreset_mode", "copy")
#: Each task variant's time limit in simulated seconds (the single envs' ``EPISODE_SECONDS``).
EPISODE_SECONDS = {
    "assembly": assembly_v0.EPISODE_SECONDS,
    "reach": reach_v0.EPISODE_SECONDS,
    "trace": trace_v0.EPISODE_SECONDS,
    "secure": secure_v0.EPISODE_SECONDS,
}


#: Bounds that catch absurd sizes before the core tries to allocate them (split bigger batches).
MAX_NUM_ENVS = 2**16
MAX_THREADS = 1024


def default_threads(num_envs: int) -> int:
    """One worker thread per env, at most one per CPU core."""
    return max(1, min(num_envs, os.cpu_count() or 1))


class BatchDriver:
    """A ``_core.BatchEnv`` plus per-env NumPy generators for autoreset seeds.

    Args:
        task: Rust task variant (``"assembly"``, ``"reach"``, ``"trace"``, ``"secure"``).
        num_envs: number of environments (>= 1).
        threads: worker threads (default: :func:`default_threads`).
        max_episode_steps: truncation inside the core after this many steps (``None``: none).
        time_limit: and after this many seconds of simulated time (default: the task's; ``None``:
            none); the first limit reached truncates, as ``gymnasium.make``'s stack.
        **config: the single env's configuration keywords (:data:`srl_gym.envs.base.CONFIG_KWARGS`).
    """

    def __init__(
        self,
        task: str,
        num_envs: int,
        threads: int | None = None,
        max_episode_steps: int | None = None,
        time_limit: float | str | None = DEFAULT,
        **config: Any,
    ) -> None:
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, int | np.integer)
            or not 1 <= num_envs <= MAX_NUM_ENVS
        ):
            raise ValueError(f"num_envs must be an integer in 1..{MAX_NUM_ENVS}, got {num_envs!r}")
        threads = default_threads(int(num_envs)) if threads is None else threads
        if (
            isinstance(threads, bool)
            or not isinstance(threads, int | np.integer)
            or not 1 <= threads <= MAX_THREADS
        ):
            raise ValueError(f"threads must be an integer in 1..{MAX_THREADS}, got {threads!r}")
        overrides = config_overrides(**config)
        limits = [] if max_episode_steps is None else [_check_steps(max_episode_steps)]
        if isinstance(time_limit, str) and time_limit == DEFAULT:
            time_limit = EPISODE_SECONDS[task]
        if time_limit is not None:
            seconds = check_seconds(time_limit)
            # The core's defaults give dt and frame_skip; the limit follows the simulated duration.
            defaults = json.loads(_core.Env(task, json.dumps(overrides)).config_json)
            limits.append(episode_steps(seconds, defaults["dt"] * defaults["frame_skip"]))
        max_episode_steps = min(limits, default=NO_LIMIT)
        overrides["max_episode_steps"] = max_episode_steps
        self.task = task
        self.overrides_json = json.dumps(overrides)
        self.threads = int(threads)
        self.core = _core.BatchEnv(task, self.overrides_json, int(num_envs), self.threads)
        self.num_envs = int(num_envs)
        self.max_episode_steps = int(max_episode_steps)
        self.config: dict[str, Any] = json.loads(self.core.config_json)
        self.rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self.action_size: int = self.core.action_size

    # -- seeding and resets ------------------------------------------------------------------------------

    def next_seed(self, i: int) -> int:
        """Draws env ``i``'s next core seed from its generator (as the single env's ``reset(seed=None)``)."""
        return int(self.rngs[i].integers(SEED_BOUND))

    def reset(self, seed: int | Sequence[int | None] | None = None, stage: int | None = None) -> np.ndarray:
        """Resets every env: ``seed`` an int (env ``i`` gets ``seed + i``), a sequence of per-env seeds
        (``None`` entries draw) or ``None`` (every env draws). Returns the observations (a copy).

        Seeds are any non-negative integers (as the single env's, see :func:`core_seed`); a bad seed or
        stage raises ``ValueError`` before anything changes, the generators included."""
        n = self.num_envs
        if seed is None or (isinstance(seed, int | np.integer) and not isinstance(seed, bool)):
            base = check_seed(seed)
            if base is not None and base + n <= CORE_SEED_LIMIT:
                self.core.reset(base, stage)  # one parallel call; the generators follow on success
                self.rngs = [seeding.np_random(base + i)[0] for i in range(n)]
                return self.core.observations()
            seeds: list[int | None] = [None if base is None else base + i for i in range(n)]
        elif isinstance(seed, Sequence | np.ndarray) and not isinstance(seed, str | bytes):
            seeds = [check_seed(s) for s in (seed.tolist() if isinstance(seed, np.ndarray) else seed)]
            if len(seeds) != n:
                raise ValueError(f"seed must be an int, None or a sequence of {n} seeds, got {len(seeds)}")
        else:
            raise ValueError(f"seed must be None, a non-negative integer or a sequence of them, got {seed!r}")
        # New generators are committed only once every env has reset (the first reset checks the stage).
        rngs = [
            seeding.np_random(s)[0] if s is not None else _copy_rng(self.rngs[i]) for i, s in enumerate(seeds)
        ]
        for i, s in enumerate(seeds):
            self.core.reset_one(i, core_seed(s, rngs[i]), stage)
        self.rngs = rngs
        return self.core.observations()

    # -- pickling ----------------------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        """Everything but the native batch, whose envs travel as their ``get_state`` JSON."""
        state = self.__dict__.copy()
        del state["core"]
        state["_sim_states"] = [_state_or_none(self.core.get_state, i) for i in range(self.num_envs)]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        sim_states = state.pop("_sim_states")
        self.__dict__.update(state)
        self.core = _core.BatchEnv(self.task, self.overrides_json, self.num_envs, self.threads)
        for i, sim_state in enumerate(sim_states):
            if sim_state is not None:
                self.core.set_state(i, sim_state)

    def reset_done(self, done: np.ndarray) -> None:
        """Resets the envs where ``done`` with their next seeds (their obs rows are overwritten)."""
        for i in np.flatnonzero(done):
            self.core.reset_one(int(i), self.next_seed(int(i)))

    def check_actions(self, actions: Any) -> np.ndarray:
        """``(N, ACTION_SIZE)`` float32 finite actions, or ``InvalidInputError`` (a ``ValueError``)."""
        a = np.asarray(actions, dtype=np.float32)
        shape = (self.num_envs, self.action_size)
        if a.shape != shape:
            raise _core.InvalidInputError(f"actions must have shape {shape}, got {a.shape}")
        if not np.isfinite(a).all():
            row = int(np.flatnonzero(~np.isfinite(a).all(axis=1))[0])
            raise _core.InvalidInputError(f"actions must be finite, got a NaN or inf in row {row}")
        return a

    # -- infos -------------------------------------------------------------------------------------------

    def vector_infos(self) -> dict[str, Any]:
        """The info of every env's last reset or step in Gymnasium's dict-of-arrays form: every key of
        ``_core.INFO_FIELDS`` (``reward_terms`` a dict of arrays), each with an all-``True`` ``_key``
        mask (every env has an info, so the keys never vary; the masks of one call are one read-only
        array)."""
        return self.core.infos(masks=True)

    def info(self, i: int) -> dict[str, Any]:
        """Env ``i``'s info of its last reset or step in the single-env form."""
        info = self.core.info(i)
        if info is None:
            raise _core.InvalidCallError(f"env {i} has no info before its first reset")
        return info


def _check_steps(steps: Any) -> int:
    """A positive step count, else ``ValueError``."""
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise ValueError(f"max_episode_steps must be a positive integer or None, got {steps!r}")
    return int(steps)


def _copy_rng(rng: np.random.Generator) -> np.random.Generator:
    """An independent generator in the same state (draws from it leave ``rng`` as it is)."""
    bit_generator = type(rng.bit_generator)()
    bit_generator.state = rng.bit_generator.state
    return np.random.Generator(bit_generator)


def _state_or_none(get_state: Any, i: int) -> str | None:
    """``get_state(i)``, or ``None`` for an env never reset."""
    try:
        return get_state(i)
    except _core.InvalidCallError:
        return None


def _select(infos: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """``infos`` with every ``_key`` mask restricted to ``mask`` (nested dicts included)."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_"):
            out[key] = value & mask
        elif isinstance(value, dict):
            out[key] = _select(value, mask)
        else:
            out[key] = value
    return out


def _spec_of(driver: BatchDriver) -> list[tuple[str, str]]:
    return [(driver.task, driver.overrides_json)] * driver.num_envs


class SrlVectorEnv(VectorEnv):
    """N SRL envs of one id in the batched Rust core (a :class:`gymnasium.vector.VectorEnv`).

    Args:
        num_envs: number of environments.
        threads: threads that step the batch, the calling one included (default: one per env, at most
            the CPU count).
        max_episode_steps: truncation inside the batch after this many steps (default: no step limit).
        time_limit: truncation after this many seconds of simulated time (default: the id's; ``None``:
            none); as in ``gymnasium.make``'s stack, the first limit reached truncates.
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default; the step after an episode's end resets that
            env and ignores its action) or ``SAME_STEP`` (reset within the ending step; its final
            observation and info are in ``infos["final_obs"]`` / ``infos["final_info"]``); also as strings.
        copy: return copies of the preallocated buffers (default ``True``); ``False`` returns the
            buffers themselves, overwritten by the next step.
        **kwargs: the single env's keywords (``control_mode``, ``frame_skip``, ..., ``render_mode``,
            ``width``, ``height``, ``camera``); unknown ones raise ``ValueError``.
    """

    TASK: ClassVar[str] = "assembly"
    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 50,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        threads: int | None = None,
        max_episode_steps: int | None = None,
        time_limit: float | str | None = DEFAULT,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        copy: bool = True,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera: dict[str, Any] | None = None,
        **config: Any,
    ) -> None:
        check_kwargs(
            config,
            CONFIG_KWARGS + VECTOR_KWARGS + ("render_mode", "width", "height", "camera"),
            type(self).__name__,
        )
        check_render_args(render_mode, width, height, camera)
        if render_mode == "human":
            raise ValueError("the vector env renders 'rgb_array' frames only (one per env)")
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be NEXT_STEP or SAME_STEP, got {mode}")
        self.driver = BatchDriver(self.TASK, num_envs, threads, max_episode_steps, time_limit, **config)
        self.num_envs = self.driver.num_envs
        self.copy = copy
        self.render_mode = render_mode
        self.width, self.height, self.camera = int(width), int(height), camera
        cfg = self.driver.config
        self.dt = cfg["dt"] * cfg["frame_skip"]
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.dt), "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.driver.action_size,), np.float32)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (self.driver.core.obs_size,), np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.observation_layout: dict[str, tuple[int, int]] = self.driver.core.observation_layout
        self.observation_docs: dict[str, str] = self.driver.core.observation_docs
        self.config = cfg
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def srl_spec(self) -> list[tuple[str, str]]:
        """(task, config overrides JSON) per sub-env, for :class:`srl_gym.ExpertPolicy`."""
        return _spec_of(self.driver)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every env (``seed + i`` for an int seed); ``options={"stage": k}`` as the single env."""
        stage = check_options(options)
        obs = self.driver.reset(seed, stage)
        if seed is not None and isinstance(seed, int | np.integer):
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        self._autoreset[:] = False
        return obs, self.driver.vector_infos()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        core = self.driver.core
        # `core.any_done()`: whether an env ended last step and waits for its reset, without a NumPy
        # reduction over `_autoreset` (~0.6 µs a call).
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and core.any_done():
            # Envs whose episode ended last step are reset now, their actions ignored.
            actions = self.driver.check_actions(actions)
            resetting = self._autoreset.copy()
            self.driver.reset_done(resetting)
            obs, rewards, terminated, truncated = core.step(actions, ~resetting)
            rewards[resetting] = 0.0
            terminated[resetting] = False
            truncated[resetting] = False
        else:
            obs, rewards, terminated, truncated = core.step(actions)
        # The resetting envs' rows hold their reset infos, as Gymnasium's SyncVectorEnv reports them.
        infos = self.driver.vector_infos()
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = obs[i].copy()
            # As Gymnasium's SyncVectorEnv: the ending step's info moves to final_info, the reset's
            # info takes its place at the top level.
            final_info = _select(infos, done)
            self.driver.reset_done(done)
            obs = core.observations()
            infos = self.driver.vector_infos()
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._autoreset = done  # a new array, not a buffer of the core
        if self.copy:
            return obs.copy(), rewards.copy(), terminated.copy(), truncated.copy(), infos
        return obs, rewards, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """``rgb_array``: one ``(height, width, 3)`` uint8 frame per env."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        return tuple(
            self.driver.core.render(i, self.width, self.height, self.camera) for i in range(self.num_envs)
        )

    def get_state(self, i: int) -> str:
        """Env ``i``'s simulation state as JSON."""
        return self.driver.core.get_state(i)

    def set_state(self, i: int, state: str) -> None:
        """Restores env ``i`` from :meth:`get_state` JSON."""
        self.driver.core.set_state(i, state)
        self._autoreset[i] = False

    def metrics(self, i: int) -> dict[str, Any] | None:
        """Env ``i``'s running measures."""
        return self.driver.core.metrics(i)


class AssemblyVectorEnv(SrlVectorEnv):
    """``srl_gym/Assembly-v0`` batched (see :class:`SrlVectorEnv`, :class:`srl_gym.envs.AssemblyEnv`)."""

    TASK = "assembly"


class ReachVectorEnv(SrlVectorEnv):
    """``srl_gym/Reach-v0`` batched (see :class:`SrlVectorEnv`, :class:`srl_gym.envs.ReachEnv`)."""

    TASK = "reach"


class TraceVectorEnv(SrlVectorEnv):
    """``srl_gym/Trace-v0`` batched (see :class:`SrlVectorEnv`, :class:`srl_gym.envs.TraceEnv`)."""

    TASK = "trace"


class SecureVectorEnv(SrlVectorEnv):
    """``srl_gym/Secure-v0`` batched (see :class:`SrlVectorEnv`, :class:`srl_gym.envs.SecureEnv`)."""

    TASK = "secure"
