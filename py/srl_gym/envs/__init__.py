"""The Gymnasium envs of SRL Gym, one module per env id, registered by :func:`register_envs`
(called on ``import srl_gym``).

=====================  =========================  ======================  ==================
env id                 class                      stages                  max_episode_steps
=====================  =========================  ======================  ==================
``srl_gym/Assembly-v0``  :class:`AssemblyEnv`     1-8 (the whole task)    4000
``srl_gym/Reach-v0``     :class:`ReachEnv`        2 (main arm grasps)     600
``srl_gym/Trace-v0``     :class:`TraceEnv`        3-6 (trace the hand)    1800
``srl_gym/Secure-v0``    :class:`SecureEnv`       7-8 (secondary grasps)  600
=====================  =========================  ======================  ==================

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
from srl_gym.envs.trace_v0 import TraceEnv

#: ``env id → (env class, max_episode_steps)``.
ENV_IDS: dict[str, tuple[type[SrlEnv], int]] = {
    "srl_gym/Assembly-v0": (AssemblyEnv, assembly_v0.MAX_EPISODE_STEPS),
    "srl_gym/Reach-v0": (ReachEnv, reach_v0.MAX_EPISODE_STEPS),
    "srl_gym/Trace-v0": (TraceEnv, trace_v0.MAX_EPISODE_STEPS),
    "srl_gym/Secure-v0": (SecureEnv, secure_v0.MAX_EPISODE_STEPS),
}


def register_envs() -> None:
    """Registers every id with Gymnasium (idempotent)."""
    import gymnasium

    for env_id, (cls, steps) in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=f"{cls.__module__}:{cls.__name__}",
            vector_entry_point=f"srl_gym.vector:{cls.__name__.removesuffix('Env')}VectorEnv",
            max_episode_steps=steps,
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
    "ReachEnv",
    "SecureEnv",
    "SrlEnv",
    "TraceEnv",
    "env_class",
    "register_envs",
]
