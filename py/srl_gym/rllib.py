"""Ray RLlib: the SRL Gym ids by name in every process.

RLlib's env runners are separate processes that never ``import srl_gym``, so a bare id string given to
``.environment("srl_gym/Reach-v0")`` is unknown there. :func:`register` registers each id with
``ray.tune.registry.register_env`` under its own name; the creator imports :mod:`srl_gym` in whichever
process builds the env, and passes RLlib's ``env_config`` on as ``gymnasium.make`` keywords::

    import srl_gym.rllib
    from ray.rllib.algorithms.ppo import PPOConfig

    srl_gym.rllib.register()
    config = PPOConfig().environment("srl_gym/Reach-v0", env_config={"frame_skip": 10})
    algo = config.env_runners(num_env_runners=1).build_algo()
    algo.train()

Without :func:`register`, the ``module:id`` form works as well: ``.environment("srl_gym:srl_gym/Reach-v0")``
(Gymnasium imports ``srl_gym`` before making the id).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import gymnasium

from srl_gym.envs import ENV_IDS


def make_env(env_id: str, env_config: Any = None) -> gymnasium.Env:
    """``gymnasium.make(env_id, **env_config)`` after importing :mod:`srl_gym` (registers the ids)."""
    import srl_gym  # noqa: F401  (registration in an env-runner process)

    return gymnasium.make(env_id, **dict(env_config or {}))


class EnvCreator:
    """A picklable RLlib env creator for one id (RLlib ships it to every env-runner process)."""

    def __init__(self, env_id: str) -> None:
        self.env_id = env_id

    def __call__(self, env_config: Any = None) -> gymnasium.Env:
        return make_env(self.env_id, env_config)


def register(env_ids: Iterable[str] | None = None) -> list[str]:
    """Registers ``env_ids`` (default: every SRL Gym id) with ``ray.tune.registry.register_env``, each
    under its Gymnasium id; returns the ids. Needs ``ray`` (``pip install "ray[rllib]"``)."""
    ids = list(ENV_IDS) if env_ids is None else list(env_ids)
    for env_id in ids:
        if env_id not in ENV_IDS:
            raise ValueError(f"unknown SRL Gym env id {env_id!r}; known: {', '.join(ENV_IDS)}")
    try:
        from ray.tune.registry import register_env
    except ImportError as e:
        raise ImportError('srl_gym.rllib.register() needs Ray RLlib: pip install "ray[rllib]"') from e
    for env_id in ids:
        register_env(env_id, EnvCreator(env_id))
    return ids


__all__ = ["EnvCreator", "make_env", "register"]
