"""Shared fixtures: one Gen3 and a seeded set of random states within the joint limits."""

from __future__ import annotations

import numpy as np
import pytest

from srl_gym import Gen3

N_STATES = 128


@pytest.fixture(scope="session")
def arm() -> Gen3:
    return Gen3()


@pytest.fixture(scope="session")
def states(arm: Gen3) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(q, qd, u)`` with q strictly inside the limits (so MuJoCo's limit constraints stay inactive),
    qd up to the velocity limits and u in ±torque limits (or used as an acceleration)."""
    rng = np.random.default_rng(20240611)
    lo = np.where(np.isfinite(arm.lower_limits), 0.95 * arm.lower_limits, -np.pi)
    hi = np.where(np.isfinite(arm.upper_limits), 0.95 * arm.upper_limits, np.pi)
    out = []
    for _ in range(N_STATES):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-1.0, 1.0, 7) * arm.velocity_limits
        u = rng.uniform(-1.0, 1.0, 7) * arm.torque_limits
        out.append((q, qd, u))
    return out
