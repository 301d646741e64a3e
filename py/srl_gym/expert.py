"""The trajectory-based expert of the original study, as a Stable-Baselines3-style policy.

``ExpertPolicy(env)`` runs, per environment, goal-directional RRT-Connect to the pre-grasp pose, a
straight descent and grasp, the online hand tracer (IK per control step with warm start, redundancy
kept away from the joint limits) and holding, producing actions in the env's control mode. It reads
the observation only (plus the constant model), like a learned policy.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from . import _core


def _spec(env: Any) -> list[tuple[str, str]]:
    """(task, config_json) per sub-environment of a single env, a Gymnasium vector env or an SB3 VecEnv."""
    if hasattr(env, "srl_spec"):  # srl_gym vector envs and the SB3 adapter
        return list(env.srl_spec())
    base = getattr(env, "unwrapped", env)
    if hasattr(base, "TASK") and hasattr(base, "config"):
        return [(base.TASK, json.dumps(base.config))]
    raise ValueError(
        "ExpertPolicy needs an srl_gym environment: gymnasium.make('srl_gym/...'), "
        "gymnasium.make_vec('srl_gym/...') or srl_gym.sb3.make_vec_env(...)"
    )


class ExpertPolicy:
    """SB3-compatible ``predict`` over one or many srl_gym environments.

    Args:
        env: the environment(s) the expert will act in (their task and configuration).
        seed: seed of the experts' planners and IK restarts (expert i gets ``seed + i``).
        method: ``"gd_rrt_connect"`` (the study's), ``"rrt_connect"`` or ``"hybrid_rrt"``.
        options: numeric expert settings by name, each within its range (a ``ValueError`` lists
            them): ``velocity_scale``, ``max_acceleration``, ``pregrasp_height``, ``descend_time``,
            ``lookahead``, ``replan_threshold``, ``max_joint_jump``, ``null_space_step``,
            ``orientation_catch_up`` (docs/expert.md). ``None``: the study's expert.
        approach_from_observation: compute every approach step from the observation alone (re-plan
            from the observed joint targets with the RNG at its seed, one velocity-limited step along
            the new path; descend and close by the observed distance to the grasp point): a labelling
            mode for imitation learning, whose labels are a function of the observation (off by
            default; docs/expert.md).
    """

    def __init__(
        self,
        env: Any,
        seed: int = 0,
        method: str = "gd_rrt_connect",
        options: dict[str, float] | None = None,
        approach_from_observation: bool = False,
    ) -> None:
        self._experts = [
            _core.Expert(task, cfg, seed + i, method, options, approach_from_observation)
            for i, (task, cfg) in enumerate(_spec(env))
        ]

    @property
    def experts(self) -> list[Any]:
        """The per-environment experts (``plans``, ``targets``)."""
        return self._experts

    def reset(self) -> None:
        """Forgets every episode."""
        for e in self._experts:
            e.reset()

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions for one observation ``(obs,)`` or a batch ``(n, obs)``; resets at ``episode_start``."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        if batch.shape[0] != len(self._experts):
            raise ValueError(
                f"observation batch has {batch.shape[0]} rows, the policy drives {len(self._experts)} env(s)"
            )
        starts = (
            np.zeros(len(self._experts), dtype=bool)
            if episode_start is None
            else np.asarray(episode_start, dtype=bool).reshape(-1)
        )
        actions = np.empty((batch.shape[0], _core.ACTION_SIZE), dtype=np.float32)
        for i, (expert, o) in enumerate(zip(self._experts, batch, strict=True)):
            if starts[i]:
                expert.reset()
            actions[i] = expert.act(np.ascontiguousarray(o))
        return (actions[0] if single else actions), state
