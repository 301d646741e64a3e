"""Stable-Baselines3 adapter: a :class:`~stable_baselines3.common.vec_env.VecEnv` over the batched Rust env.

    >>> from stable_baselines3 import PPO
    >>> from srl_gym.sb3 import make_vec_env
    >>> venv = make_vec_env("srl_gym/Reach-v0", n_envs=8, seed=0, threads=2)
    >>> model = PPO("MlpPolicy", venv).learn(2048)  # doctest: +SKIP

Same-step autoreset as SB3 expects: when env ``i`` ends, ``step_wait`` returns the first observation of
its next episode, with ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``
(its reset's info in ``reset_infos[i]``). Every info holds every key of ``srl_gym._core.INFO_FIELDS``,
as the single env's does (absent values are their documented sentinels).
Seeds: env ``i`` starts from ``seed + i`` (as :class:`srl_gym.vector.SrlVectorEnv`), later episodes draw
their seeds from env ``i``'s generator, so a run is reproducible for any ``n_envs`` and ``threads``.
Any non-negative integer seed works (a bad one raises ``ValueError`` and leaves the env as it was).
The adapter pickles, cloudpickles and deep-copies, and a copy continues bit-identically.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from srl_gym.envs import env_class
from srl_gym.envs.base import check_render_args, check_seed
from srl_gym.vector import BatchDriver

#: Per-env methods reachable through :meth:`SrlVecEnv.env_method`.
ENV_METHODS = ("get_state", "set_state", "metrics", "render", "observation")


class SrlVecEnv(VecEnv):
    """N SRL envs of one id in the batched Rust core, as an SB3 ``VecEnv``.

    Args:
        env_id: a registered SRL Gym id, e.g. ``"srl_gym/Assembly-v0"``.
        n_envs: number of environments.
        threads: threads that step the batch, the calling one included (default: one per env, at most
            the CPU count).
        max_episode_steps: truncation after this many steps (default: no step limit).
        time_limit: truncation after this many seconds of simulated time (default: the id's, as
            ``gymnasium.make``; ``None``: none); the first limit reached truncates.
        render_mode, width, height, camera: as the single env (``"rgb_array"`` only).
        **kwargs: the single env's configuration keywords (``control_mode``, ``frame_skip``, ...).
    """

    def __init__(
        self,
        env_id: str,
        n_envs: int = 1,
        threads: int | None = None,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera: dict[str, Any] | None = None,
        **kwargs: Any,
    ) -> None:
        cls = env_class(env_id)
        check_render_args(render_mode, width, height, camera)
        self.env_id = env_id
        self.driver = BatchDriver(cls.TASK, n_envs, threads, max_episode_steps, **kwargs)
        self.core = self.driver.core
        self.width, self.height, self.camera = int(width), int(height), camera
        observation_space = spaces.Box(-np.inf, np.inf, (self.core.obs_size,), np.float32)
        action_space = spaces.Box(-1.0, 1.0, (self.driver.action_size,), np.float32)
        self.num_envs = self.driver.num_envs
        self.render_mode = render_mode
        super().__init__(self.num_envs, observation_space, action_space)
        self.observation_layout: dict[str, tuple[int, int]] = self.core.observation_layout
        self.config = self.driver.config
        self.metadata = {
            "render_modes": ["rgb_array"],
            "render_fps": round(1 / (self.config["dt"] * self.config["frame_skip"])),
        }
        self._actions: np.ndarray | None = None

    # -- VecEnv API ----------------------------------------------------------------------------------------

    def srl_spec(self) -> list[tuple[str, str]]:
        """(task, config overrides JSON) per sub-env, for :class:`srl_gym.ExpertPolicy`."""
        return [(self.driver.task, self.driver.overrides_json)] * self.num_envs

    def reset(self) -> VecEnvObs:
        """Resets every env: with the seeds of the last :meth:`seed` call, else drawn from each env's
        generator; ``set_options({"stage": k})`` starts at stage ``k``."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options[0] if self._options and self._options[0] else {}
        obs = self.driver.reset(seeds, options.get("stage"))
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = self.core.info_dicts()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = self.driver.check_actions(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        obs, rewards, terminated, truncated = self.core.step(self._actions)
        self._actions = None
        obs = obs.copy()
        dones = terminated | truncated
        # Every key of `_core.INFO_FIELDS` at every step; an ending step adds SB3's two keys.
        infos: list[dict[str, Any]] = self.core.info_dicts()
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = obs[i].copy()
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            obs[i] = self.core.reset_one(int(i), self.driver.next_seed(int(i)))
            self.reset_infos[i] = self.driver.info(int(i))
        return obs, rewards.astype(np.float32), dones.copy(), infos

    def close(self) -> None:
        self.closed = True

    def __getstate__(self) -> dict[str, Any]:
        """Everything but the native batch (it travels inside :attr:`driver`)."""
        state = self.__dict__.copy()
        del state["core"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.core = self.driver.core

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seeds the next :meth:`reset`: env ``i`` gets ``seed + i`` (a random base if ``None``); any
        non-negative integer, else ``ValueError`` (nothing changes)."""
        seed = check_seed(seed)
        if seed is None:
            seed = int(np.random.default_rng().integers(2**31))
        self._seeds = [seed + i for i in range(self.num_envs)]
        return list(self._seeds)

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [self.core.render(i, self.width, self.height, self.camera) for i in range(self.num_envs)]

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """A tiled ``rgb_array`` of every env (SB3's convention)."""
        mode = mode or self.render_mode
        if mode != "rgb_array":
            raise ValueError(f"SrlVecEnv renders mode 'rgb_array' only, got {mode!r}")
        self.render_mode = "rgb_array"
        return super().render("rgb_array")

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """An attribute of the batch (shared by every env), once per index; ``"spec"`` is the id's."""
        value = gymnasium.spec(self.env_id) if attr_name == "spec" else getattr(self, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Sets an attribute of the batch (shared by every env: ``indices`` must cover all)."""
        if sorted(self._indices(indices)) != list(range(self.num_envs)):
            raise ValueError("attributes of the batched env are shared; set them for every env")
        setattr(self, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        """Calls a per-env method (:data:`ENV_METHODS`) for each index."""
        if method_name not in ENV_METHODS:
            raise AttributeError(f"env_method supports {', '.join(ENV_METHODS)}, got {method_name!r}")
        core = self.core
        calls = {
            "get_state": lambda i: core.get_state(i),
            "set_state": lambda i: core.set_state(i, *method_args, **method_kwargs),
            "metrics": lambda i: core.metrics(i),
            "render": lambda i: core.render(i, self.width, self.height, self.camera),
            "observation": lambda i: core.observations()[i],
        }
        return [calls[method_name](i) for i in self._indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gymnasium.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """Always ``False``: the envs live in Rust, unwrapped (use :class:`VecMonitor` for statistics)."""
        return [False for _ in self._indices(indices)]


def make_vec_env(
    env_id: str,
    n_envs: int = 1,
    seed: int | None = 0,
    threads: int | None = None,
    monitor: bool = True,
    info_keywords: Iterable[str] = ("is_success",),
    **kwargs: Any,
) -> VecEnv:
    """The SB3 ``VecEnv`` of ``n_envs`` batched envs of ``env_id`` seeded ``seed + i``.

    With ``monitor`` (default, like SB3's own ``make_vec_env``) it is wrapped in :class:`VecMonitor`
    (episode returns and lengths in ``infos[i]["episode"]``, ``info_keywords`` recorded at episode end).
    Other keywords go to :class:`SrlVecEnv`.
    """
    venv: VecEnv = SrlVecEnv(env_id, n_envs=n_envs, threads=threads, **kwargs)
    venv.seed(seed)
    if monitor:
        venv = VecMonitor(venv, info_keywords=tuple(info_keywords))
    return venv


__all__ = ["SrlVecEnv", "make_vec_env"]
