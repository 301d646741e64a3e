"""SRL Gym: two Kinova Gen3 arms worn on a worker's back, simulated in Rust, with a Gymnasium interface.

The physics lives in the Rust crate ``srl-env-core``; ``srl_gym._core`` is its thin native binding
(private). Use the names re-exported here or from :mod:`srl_gym.core`.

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

__all__ = [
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
    "__version__",
]
