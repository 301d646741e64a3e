"""The vector env is not slower per env-step than single envs: a batch of 64 on one thread against 64
single-env steps, timed alternately in short windows, compared only by ratio (no absolute timings)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

from srl_gym import _core

N = 64
WINDOWS = 7
WINDOW_S = 0.15
#: Per env-step, the batch may take at most this many times a single env's step. It takes 1.05-1.15 times
#: as long on a 2-core machine; the limit is generous so that load on the machine does not fail it.
MAX_TIME_RATIO = 1.4


def seconds_per_call(call: Callable[[], None]) -> float:
    """Mean seconds of ``call`` over one window of ``WINDOW_S``."""
    calls, t0 = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - t0) < WINDOW_S:
        call()
        calls += 1
    return elapsed / calls


def test_batch_of_64_on_one_thread_is_not_slower_than_64_single_steps() -> None:
    single = gym.make("srl_gym/Assembly-v0").unwrapped
    single.reset(seed=0)
    action = np.zeros(_core.ACTION_SIZE, np.float32)

    def single_steps() -> None:
        for _ in range(N):
            _, _, terminated, truncated, _ = single.step(action)
            if terminated or truncated:
                single.reset()

    venv = gym.make_vec("srl_gym/Assembly-v0", num_envs=N, vectorization_mode="vector_entry_point", threads=1)
    venv.reset(seed=0)
    actions = np.zeros((N, _core.ACTION_SIZE), np.float32)

    def vector_step() -> None:
        venv.step(actions)

    single_steps(), vector_step()  # warm-up
    # Alternate windows so that a load spike on the machine hits both sides alike.
    ratios = [seconds_per_call(vector_step) / seconds_per_call(single_steps) for _ in range(WINDOWS)]
    ratio = statistics.median(ratios)
    assert ratio <= MAX_TIME_RATIO, f"batch/single time per env-step {ratio:.2f} (windows {ratios})"
