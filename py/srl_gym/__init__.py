"""SRL Gym: two Kinova Gen3 arms worn on a worker's back, simulated in Rust, with a Gymnasium interface.

The physics lives in the Rust crate ``srl-env-core``; ``srl_gym._core`` is its thin native binding
(private). Use the names re-exported here or from :mod:`srl_gym.core`.

Importing it registers the Gymnasium ids ``srl_gym/Assembly-v0``, ``srl_gym/Reach-v0``,
``srl_gym/Trace-v0`` and ``srl_gym/Secure-v0`` (see :mod:`srl_gym.envs`), each with a
``vector_entry_point`` (:mod:`srl_gym.vector`); :mod:`srl_gym.sb3` adapts the batch to Stable-Baselines3
and :func:`srl_gym.rllib.register` makes the ids known to Ray RLlib's env runners.

Example::

    >>> import numpy as np
    >>> from srl_gym import Gen3
    >>> arm = Gen3()
    >>> arm.forward_kinematics(np.zeros(7)).shape
    (4, 4)
"""

from srl_gym._core import (
    InternalError,
    InvalidCallError,
    InvalidInputError,
    InvalidModelError,
    InvalidOptionError,
    InvalidStateError,
    JointLimitError,
    SimulationDivergedError,
    SrlGymError,
    __version__,
)
from srl_gym.core import Gen3
from srl_gym.envs import register_envs
from srl_gym.envs.base import UnknownArgumentError

register_envs()

from srl_gym.expert import ExpertPolicy  # noqa: E402 (after registration)

__all__ = [
    "ExpertPolicy",
    "Gen3",
    "InternalError",
    "InvalidCallError",
    "InvalidInputError",
    "InvalidModelError",
    "InvalidOptionError",
    "InvalidStateError",
    "JointLimitError",
    "SimulationDivergedError",
    "SrlGymError",
    "UnknownArgumentError",
    "__version__",
    "register_envs",
]
