"""Ray RLlib: the SRL Gym ids by name in every Ray worker, and each env runner on the Rust batch env.

RLlib's env runners are separate processes (on any node of a cluster) that never ``import srl_gym``, so a
bare id string given to ``.environment("srl_gym/Reach-v0")`` is unknown there. :func:`register` registers
each id with ``ray.tune.registry.register_env`` under its own name (Ray keeps the registry in the cluster's
key-value store, so every worker finds it); the creator imports :mod:`srl_gym` in whichever process builds
the env and passes RLlib's ``env_config`` on as ``gymnasium`` keywords.

:func:`batch_env` points an algorithm config at the batched Rust env: each env runner builds one
:class:`srl_gym.vector.SrlVectorEnv` of ``num_envs`` envs stepped by ``threads`` threads (RLlib's
``gym_env_vectorize_mode="vector_entry_point"``: the creator returns the vector env itself), instead of
``num_envs`` Python envs in a ``SyncVectorEnv``::

    import srl_gym.rllib
    from ray.rllib.algorithms.ppo import PPOConfig

    config = srl_gym.rllib.batch_env(PPOConfig(), "srl_gym/Reach-v0", num_envs=8, threads=2)
    config = config.env_runners(num_env_runners=2).debugging(seed=0)
    algo = config.build_algo()
    algo.train()

Seeds (reproducible runs): RLlib gives env runner ``k`` (1, 2, ...; the local one is 0) the seed
``s_k = seed + k`` (evaluation runners ``seed + 1_000_000 + k``) and resets its env with it once;
:class:`RunnerSeeds` then seeds the runner's env ``i`` with ``s_k * num_envs + i``, so no two envs of any
runners share a seed (plain RLlib vectorisation would give env ``i`` of runner ``k`` the seed
``seed + k + i``, the same as env ``i - 1`` of runner ``k + 1``). Later episodes draw their seeds from each
env's generator, as the vector env always does. Without ``.debugging(seed=...)`` every env draws its seed.

Without :func:`register`, the ``module:id`` form works for single envs:
``.environment("srl_gym:srl_gym/Reach-v0")`` (Gymnasium imports ``srl_gym`` before making the id).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import VectorEnv, VectorWrapper

from srl_gym.envs import ENV_IDS

#: The ``env_config`` key RLlib adds when it asks the creator for a vector env.
NUM_ENVS_KEY = "num_envs"


class RunnerSeeds(VectorWrapper):
    """Maps the one seed RLlib gives an env runner to disjoint per-env seeds: ``reset(seed=s)`` seeds env
    ``i`` with ``s * num_envs + i`` (``None`` and per-env seed lists pass through unchanged)."""

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Resets the wrapped vector env with the runner's seeds (see the class doc)."""
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            if seed < 0:
                raise ValueError(f"seed must be a non-negative integer, got {seed}")
            seed = int(seed) * self.num_envs
        return self.env.reset(seed=seed, options=options)


def make_env(env_id: str, env_config: Any = None) -> gymnasium.Env | VectorEnv:
    """``gymnasium.make(env_id, **env_config)`` after importing :mod:`srl_gym` (registers the ids); when
    ``env_config`` holds ``num_envs`` (RLlib's ``vector_entry_point`` mode), the batched Rust vector env of
    that many envs instead, in :class:`RunnerSeeds` (``threads`` and the other keys are its keywords)."""
    import srl_gym  # noqa: F401  (registration in an env-runner process)

    kwargs = dict(env_config or {})
    if NUM_ENVS_KEY not in kwargs:
        return gymnasium.make(env_id, **kwargs)
    num_envs = kwargs.pop(NUM_ENVS_KEY)
    envs = gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    return RunnerSeeds(envs)


class EnvCreator:
    """A picklable RLlib env creator for one id (RLlib ships it to every env-runner process)."""

    def __init__(self, env_id: str) -> None:
        self.env_id = env_id

    def __call__(self, env_config: Any = None) -> gymnasium.Env | VectorEnv:
        return make_env(self.env_id, env_config)


def _check_ids(env_ids: Iterable[str]) -> list[str]:
    ids = list(env_ids)
    for env_id in ids:
        if env_id not in ENV_IDS:
            raise ValueError(f"unknown SRL Gym env id {env_id!r}; known: {', '.join(ENV_IDS)}")
    return ids


def register(env_ids: Iterable[str] | None = None) -> list[str]:
    """Registers ``env_ids`` (default: every SRL Gym id) with ``ray.tune.registry.register_env``, each
    under its Gymnasium id; returns the ids. Needs Ray RLlib (``pip install "srl-gym[ray]"``)."""
    ids = _check_ids(ENV_IDS if env_ids is None else env_ids)
    try:
        from ray.tune.registry import register_env
    except ImportError as e:
        raise ImportError('srl_gym.rllib.register() needs Ray RLlib: pip install "srl-gym[ray]"') from e
    for env_id in ids:
        register_env(env_id, EnvCreator(env_id))
    return ids


def ppo_training(
    train_batch: int | None = None, minibatch: int | None = None, epochs: int | None = None
) -> dict[str, Any]:
    """The keywords of PPO's ``config.training(...)`` for the given batch size per learner, minibatch size
    and epochs, leaving out those that are ``None`` (RLlib's defaults stand)."""
    options = {"train_batch_size_per_learner": train_batch, "minibatch_size": minibatch, "num_epochs": epochs}
    return {k: v for k, v in options.items() if v is not None}


def batch_env(
    config: Any,
    env_id: str,
    num_envs: int = 8,
    threads: int | None = None,
    env_config: dict[str, Any] | None = None,
) -> Any:
    """``config`` (an RLlib ``AlgorithmConfig``) with every env runner stepping ``num_envs`` envs of
    ``env_id`` in one Rust batch env (registers the id; returns the config for chaining).

    Args:
        config: the algorithm config, e.g. ``PPOConfig()``.
        env_id: an SRL Gym id.
        num_envs: envs per env runner (RLlib's ``num_envs_per_env_runner``).
        threads: threads stepping each runner's batch, which is also the CPUs Ray reserves per env runner
            (``num_cpus_per_env_runner``); default: that setting as it stands (1 unless changed).
        env_config: the env's keywords (``control_mode``, ``frame_skip``, ``time_limit``, ...).
    """
    (env_id,) = register([env_id])
    if threads is None:
        threads = max(1, int(config.num_cpus_per_env_runner))
    elif isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be a positive integer, got {threads!r}")
    env_config = dict(env_config or {})
    for key in (NUM_ENVS_KEY, "threads"):
        if key in env_config:
            raise ValueError(f"give {key!r} as batch_env's argument, not in env_config")
    return config.environment(env_id, env_config={**env_config, "threads": threads}).env_runners(
        num_envs_per_env_runner=num_envs,
        num_cpus_per_env_runner=threads,
        gym_env_vectorize_mode="vector_entry_point",
    )


__all__ = ["NUM_ENVS_KEY", "EnvCreator", "RunnerSeeds", "batch_env", "make_env", "register"]
