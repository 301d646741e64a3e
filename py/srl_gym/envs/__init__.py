"""The Gymnasium envs of SRL Gym, one module per env id, registered by :func:`register_envs`
(called on ``import srl_gym``).

=====================  =========================  ======================  ==========  =====================
env id                 class                      stages                  time limit  steps (frame_skip 10)
=====================  =========================  ======================  ==========  =====================
``srl_gym/Assembly-v0``  :class:`AssemblyEnv`     1-8 (the whole task)    80 s        4000
``srl_gym/Reach-v0``     :class:`ReachEnv`        2 (main arm grasps)     12 s        600
``srl_gym/Trace-v0``     :class:`TraceEnv`        3-6 (trace the hand)    36 s        1800
``srl_gym/Secure-v0``    :class:`SecureEnv`       7-8 (secondary grasps)  12 s        600
=====================  =========================  ======================  ==========  =====================

The time limit is simulated time (:mod:`srl_gym.envs.time_limit`), so the step limit follows
``frame_skip``; the ``time_limit`` keyword changes it, and a ``max_episode_steps`` given to
``gymnasium.make`` also applies (the first limit reached truncates).

Each id also has a ``vector_entry_point`` (:class:`srl_gym.vector.SrlVectorEnv` subclasses over the
batched Rust env):
``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point", threads=2)``.
"""

from __future__ import annotations

from srl_gym.envs import assembly_v0, reach_v0, secure_v0, trace_v0
from srl_gym.envs.assembly_v0 import AssemblyEnv
from srl_gym.envs.base import SrlEnv
from srl_gym.envs.reach_v0 import ReachEnv
from srl_gym.envs.secure_v0 import SecureEnv
from srl_gym.envs.time_limit import DurationLimit
from srl_gym.envs.trace_v0 import TraceEnv

#: ``env id → (env class, time limit in simulated seconds)``.
ENV_IDS: dict[str, tuple[type[SrlEnv], float]] = {
    "srl_gym/Assembly-v0": (AssemblyEnv, assembly_v0.EPISODE_SECONDS),
    "srl_gym/Reach-v0": (ReachEnv, reach_v0.EPISODE_SECONDS),
    "srl_gym/Trace-v0": (TraceEnv, trace_v0.EPISODE_SECONDS),
    "srl_gym/Secure-v0": (SecureEnv, secure_v0.EPISODE_SECONDS),
}


def register_envs() -> None:
    """Registers every id with Gymnasium (idempotent)."""
    import gymnasium

    for env_id, (cls, _) in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        # No max_episode_steps: the entry point wraps the env in its DurationLimit (see time_limit).
        gymnasium.register(
            id=env_id,
            entry_point=f"{cls.__module__}:entry_point",
            vector_entry_point=f"srl_gym.vector:{cls.__name__.removesuffix('Env')}VectorEnv",
        )


def env_class(env_id: str) -> type[SrlEnv]:
    """The env class of a registered id (``ValueError`` listing the ids otherwise)."""
    try:
        return ENV_IDS[env_id][0]
    except KeyError:
        raise ValueError(f"unknown SRL Gym env id {env_id!r}; known: {', '.join(ENV_IDS)}") from None


__all__ = [
    "ENV_IDS",
    "AssemblyEnv",
    "DurationLimit",
    "ReachEnv",
    "SecureEnv",
    "SrlEnv",
    "TraceEnv",
    "env_class",
    "register_envs",
]
