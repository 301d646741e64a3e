"""The SB3-style ``predict`` of policies whose action is a function of the observation alone
(:class:`srl_gym.teachers.GraspTeacher`, :class:`srl_gym.stage_gated.HoldPolicy`): they define ``act``
for one observation, and ``predict`` maps it over a batch."""

from __future__ import annotations

from typing import Any

import numpy as np


class ObservationPolicy:
    """A memoryless policy: ``act(obs) -> action``; ``predict`` and ``reset`` as SB3 and
    :class:`srl_gym.ExpertPolicy` have them."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action for one observation."""
        raise NotImplementedError

    def reset(self) -> None:
        """Nothing to forget: every action is a function of its observation."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions for one observation ``(obs,)`` or a batch ``(n, obs)``; ``state`` stays ``None``."""
        obs = np.asarray(observation)
        if obs.ndim == 1:
            return self.act(obs), None
        return np.stack([self.act(o) for o in obs]), None
