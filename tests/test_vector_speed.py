"""The vector env is not slower per env-step than single envs (a batch of 64 on one thread against 64
single-env steps), and a second thread speeds up a batch of 8: timed alternately in short windows,
compared only by ratio (no absolute timings). The thread tests measure, in the same windows, the CPU
time two busy threads get from the host right now and skip where it does not give them two cores: on
a shared host whose other tenants hold the cores no thread pool can scale (there the batch's gate keeps
it near one thread's speed instead, tested with twice as many threads as cores)."""

from __future__ import annotations

import hashlib
import os
import statistics
import threading
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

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


#: At N = 8, two threads must step the batch at least this many times as fast as one. They do 1.7-1.8
#: times on the 2-core machine (two independent processes: 1.9-2.0); with a pool whose workers sleep
#: between calls it was 0.9-1.2 there (two thread wake-ups of ~35 µs per ~350 µs call).
MIN_TWO_THREAD_SPEEDUP = 1.2
#: Twice as many threads as cores must not step slower than this times one thread. Waiting threads yield
#: between bursts of spinning; pure spinning made 4 threads on 2 cores 2x slower than one thread (8: 4x).
#: With the yields they are 1.4-1.7x faster.
MIN_OVERSUBSCRIBED_SPEEDUP = 0.9
#: Below this many cores' worth of CPU time for two busy threads the thread tests skip: the host's
#: other work holds a core (the idle 2-core machine gives two hashing threads 1.9-2.0).
MIN_CEILING = 1.6


def cores_for_two_threads() -> float:
    """Cores' worth of CPU time that two busy threads get now: their summed thread CPU time over the
    wall time of ``WINDOW_S / 2`` of hashing (SHA-256 of 256 KiB buffers, which CPython hashes with the
    GIL released). Unlike a ratio of throughputs, this sees the host's other tenants: the scheduler
    shares a core between them and these threads."""
    buf = bytes(256 * 1024)
    cpu = [0.0, 0.0]
    stop = time.perf_counter() + WINDOW_S / 2

    def work(i: int) -> None:
        t0 = time.thread_time()
        while time.perf_counter() < stop:
            hashlib.sha256(buf).digest()
        cpu[i] = time.thread_time() - t0

    start = time.perf_counter()
    workers = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    return sum(cpu) / (time.perf_counter() - start)


def speedup_over_one_thread(threads: int) -> tuple[float, float]:
    """Medians over ``WINDOWS`` alternating windows of (time per N = 8 batch step on one thread) / (on
    ``threads``), and of the cores' worth two busy threads get in the same windows."""
    actions = np.zeros((8, _core.ACTION_SIZE), np.float32)
    venvs = {}
    for t in (1, threads):
        venv = gym.make_vec(
            "srl_gym/Assembly-v0", num_envs=8, vectorization_mode="vector_entry_point", threads=t
        )
        venv.reset(seed=0)
        venv.step(actions)  # warm-up
        venvs[t] = venv
    speedups, ceilings = [], []
    for _ in range(WINDOWS):
        ceilings.append(cores_for_two_threads())
        one = seconds_per_call(lambda: venvs[1].step(actions))
        speedups.append(one / seconds_per_call(lambda: venvs[threads].step(actions)))
    print(f"{threads} threads / 1 thread, windows: {speedups}; cores for two threads: {ceilings}")
    return statistics.median(speedups), statistics.median(ceilings)


def skip_without_two_free_cores(ceiling: float) -> None:
    if ceiling < MIN_CEILING:
        pytest.skip(f"this host gives two busy threads {ceiling:.2f} cores' worth now")


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_two_threads_step_a_batch_of_8_faster_than_one() -> None:
    speedup, ceiling = speedup_over_one_thread(2)
    skip_without_two_free_cores(ceiling)
    assert speedup >= MIN_TWO_THREAD_SPEEDUP, f"2 threads / 1 thread {speedup:.2f} (cores {ceiling:.2f})"


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_more_threads_than_cores_is_not_slower_than_one_thread() -> None:
    threads = 2 * (os.cpu_count() or 1)
    speedup, ceiling = speedup_over_one_thread(threads)
    skip_without_two_free_cores(ceiling)
    assert speedup >= MIN_OVERSUBSCRIBED_SPEEDUP, (
        f"{threads} threads / 1 thread {speedup:.2f} (cores {ceiling:.2f})"
    )


#: With every core also busy with another process, twice as many threads as cores must step at least
#: this many times as fast as one thread. The batch's gate falls back to the calling thread while its
#: pool's calls are slower than that thread alone: 0.75-1.0 times one thread here, where the pool without
#: the gate made it 0.15 (a fork-join step waits for a worker the scheduler has parked).
MIN_CONTENDED_SPEEDUP = 0.5


def test_a_batch_on_a_busy_host_is_not_much_slower_than_one_thread() -> None:
    import subprocess
    import sys

    cores = os.cpu_count() or 1
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(cores)]
    try:
        time.sleep(0.2)
        speedup, ceiling = speedup_over_one_thread(2 * cores)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    assert speedup >= MIN_CONTENDED_SPEEDUP, (
        f"{2 * cores} threads / 1 thread on a busy host {speedup:.2f} (cores {ceiling:.2f})"
    )
