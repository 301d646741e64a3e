"""A batch env with worker threads keeps working in a forked child process (where its workers do not
exist): the child steps on its calling thread alone and gets the parent's results."""

from __future__ import annotations

import multiprocessing
import sys

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401  (registers the ids)

STEPS = 5


def _step(venv: gym.vector.VectorEnv, actions: np.ndarray) -> np.ndarray:
    return np.stack([venv.step(actions)[0] for _ in range(STEPS)])


def _child(venv: gym.vector.VectorEnv, actions: np.ndarray, queue: multiprocessing.Queue) -> None:
    queue.put(_step(venv, actions))


@pytest.mark.skipif(sys.platform != "linux", reason="fork start method")
def test_forked_child_steps_a_threaded_batch_like_its_parent() -> None:
    venv = gym.make_vec("srl_gym/Reach-v0", num_envs=4, vectorization_mode="vector_entry_point", threads=2)
    venv.reset(seed=3)
    actions = (
        np.random.default_rng(0).uniform(-1, 1, (4, venv.single_action_space.shape[0])).astype(np.float32)
    )
    venv.step(actions)  # the workers have run (and may be spinning) when the process forks
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_child, args=(venv, actions, queue))
    child.start()
    from_child = queue.get(timeout=60)
    child.join(timeout=60)
    assert child.exitcode == 0
    np.testing.assert_array_equal(from_child, _step(venv, actions))
