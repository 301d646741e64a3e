"""Time limits in simulated seconds: each id's limit is a duration, so the step limit follows
``frame_skip`` (``ceil(seconds / (dt * frame_skip))`` steps).

Each id's entry point is a :class:`TimedEntryPoint`: it builds the env and wraps it in
:class:`DurationLimit` (a ``TimeLimit`` whose step count comes from the duration), so that
``env.spec.max_episode_steps`` is the step count in force. The ids register no ``max_episode_steps``
(Gymnasium's ``make_vec`` refuses a ``vector_entry_point`` next to ``additional_wrappers``, and a
registered step count could not follow ``frame_skip``). ``gymnasium.make(id, max_episode_steps=N)``
adds Gymnasium's own ``TimeLimit(N)`` on top: the episode ends at whichever limit comes first. The
``time_limit`` keyword sets the duration (seconds; ``None``: none, e.g. to let a larger
``max_episode_steps`` rule).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
from gymnasium.wrappers import TimeLimit

#: ``time_limit`` keyword value meaning "the id's own duration".
DEFAULT = "default"


def episode_steps(seconds: float, step_dt: float) -> int:
    """The number of env steps of ``step_dt`` seconds that lasts at least ``seconds`` (at least 1)."""
    return max(1, math.ceil(seconds / step_dt - 1e-9))


def check_seconds(seconds: Any) -> float:
    """``seconds`` as a positive finite float, else ``ValueError``."""
    ok = not isinstance(seconds, bool) and isinstance(seconds, int | float) and 0 < seconds < math.inf
    if not ok:
        raise ValueError(f"time_limit must be a positive number of seconds or None, got {seconds!r}")
    return float(seconds)


class DurationLimit(TimeLimit):
    """Truncates an SRL Gym env after ``seconds`` of simulated time (``env.unwrapped.dt`` per step).

    Args:
        env: an SRL Gym env (possibly wrapped); its ``unwrapped.dt`` is the step duration.
        seconds: the duration (> 0).
    """

    def __init__(self, env: gym.Env, seconds: float) -> None:
        seconds = check_seconds(seconds)
        gym.utils.RecordConstructorArgs.__init__(self, seconds=seconds)
        gym.Wrapper.__init__(self, env)
        self.seconds = seconds
        self._max_episode_steps = episode_steps(seconds, env.unwrapped.dt)
        self._elapsed_steps = None


class TimedEntryPoint:
    """The Gymnasium entry point of one id: ``env_class(**kwargs)`` wrapped in :class:`DurationLimit`.

    Args:
        env_class: the id's env class (an :class:`srl_gym.envs.SrlEnv` subclass).
    """

    def __init__(self, env_class: type) -> None:
        self.env_class = env_class
        #: The class's metadata, read by ``gymnasium.make`` (render modes).
        self.metadata = env_class.metadata

    def __call__(self, time_limit: float | str | None = DEFAULT, **kwargs: Any) -> gym.Env:
        """The env; ``time_limit``: seconds of simulated time (default: the id's), ``None``: no limit."""
        if isinstance(time_limit, str) and time_limit == DEFAULT:
            seconds: float | None = self.env_class.EPISODE_SECONDS
        else:
            seconds = None if time_limit is None else check_seconds(time_limit)
        env = self.env_class(**kwargs)
        return env if seconds is None else DurationLimit(env, seconds)

    def __repr__(self) -> str:
        return f"TimedEntryPoint({self.env_class.__name__})"
