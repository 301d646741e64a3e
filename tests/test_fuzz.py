"""Fuzz over every public entry point: malformed values of every kind (wrong types, shapes, dtypes,
NaN/inf, huge and negative numbers, nested junk, strings) give a clear Python exception or are handled,
never an interpreter crash or a Rust panic, and an env that raised equals its twin afterwards.

Each group runs in a subprocess (``python tests/test_fuzz.py GROUP``), so that a crash fails the test
instead of killing the test run.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

ENV_ID = "srl_gym/Reach-v0"
GROUPS = ("reset", "step", "set_state", "make", "make_vec", "sb3", "gen3", "planning")


def junk() -> Iterator[Any]:
    """Malformed values of every kind (deterministic)."""
    yield from [
        None,
        True,
        False,
        0,
        -1,
        1,
        2**31,
        2**64,
        2**200,
        -(2**70),
        0.5,
        -0.0,
        math.nan,
        math.inf,
        -math.inf,
        1e308,
        1j,
        "",
        "x",
        "reach",
        "\x00",
        "é" * 3,
        "1" * 10_000,
        b"bytes",
        bytearray(b"ab"),
        [],
        [1],
        [[1]],
        [None],
        [[[None]]],
        [math.nan] * 16,
        (1, 2),
        {},
        {"a": 1},
        {"stage": [1]},
        {1: 2},
        set(),
        frozenset({1}),
        object(),
        type,
        print,
        slice(1, 2),
        Ellipsis,
        range(3),
        np.float64(math.nan),
        np.int64(-5),
        np.uint64(2**64 - 1),
        np.bool_(True),
        np.array(3.0),
        np.array([]),
        np.zeros(0, np.float32),
        np.zeros((4, 4)),
        np.zeros(16, object),
        np.array(["a"] * 16),
        np.zeros(16, complex),
        np.zeros(16, np.float16),
        np.zeros(16, bool),
        np.zeros(16, np.int64),
        np.full(16, np.nan, np.float32),
        np.full(16, np.inf),
        np.full(16, 1e300),
        np.full(16, -1e300),
        np.zeros((16, 1)),
        np.zeros((2, 16)),
        np.zeros(17, np.float32),
        np.zeros(15, np.float32),
        np.zeros(16)[::2],
        np.lib.stride_tricks.as_strided(np.zeros(1), (16,), (0,)),
        np.ma.masked_all(16),
        {"nested": {"deep": [{"x": [None, math.nan]}]}},
    ]


#: What a clear error may be: the package's own (ValueError/RuntimeError based) and Python's conventions
#: (TypeError for a wrong type, OverflowError for an int out of range, IndexError for an env index).
CLEAR: tuple[type[BaseException], ...] = (ValueError, TypeError, OverflowError, IndexError, RuntimeError)
failures: list[str] = []


def attempt(
    what: str,
    call: Callable[[], Any],
    env: Any = None,
    twin: Any = None,
    also: tuple[type[BaseException], ...] = (),
) -> bool:
    """Runs ``call``; records a failure for an unclear exception or an env that changed while raising.
    Returns whether it succeeded (the caller then resynchronises its envs). ``also``: further clear
    exceptions of this entry point."""
    try:
        call()
    except (*CLEAR, *also) as e:
        if not str(e):
            failures.append(f"{what}: {type(e).__name__} without a message")
        if env is not None and not same(env, twin):
            failures.append(f"{what}: raised {type(e).__name__} but changed the env")
        return False
    except BaseException as e:  # a Rust panic's PanicException derives from BaseException
        failures.append(f"{what}: {type(e).__module__}.{type(e).__name__}: {str(e)[:200]}")
        return False
    return True


def same(env: Any, twin: Any) -> bool:
    """Both single envs (unwrapped) are in the same simulation state with the same generator."""
    return (
        env.get_state() == twin.get_state()
        and np.array_equal(env.observation, twin.observation)
        and env.np_random.bit_generator.state == twin.np_random.bit_generator.state
    )


def _pair() -> tuple[Any, Any]:
    import gymnasium as gym

    env, twin = gym.make(ENV_ID).unwrapped, gym.make(ENV_ID).unwrapped
    env.reset(seed=9)
    twin.reset(seed=9)
    return env, twin


def fuzz_reset() -> None:
    env, twin = _pair()
    for v in junk():
        for name, kwargs in (
            ("seed", {"seed": v}),
            ("options", {"options": v}),
            ("stage", {"options": {"stage": v}}),
            ("key", {"options": {str(v)[:20]: 1}}),
        ):
            if attempt(f"reset({name}={v!r:.60})", lambda e=env, kw=kwargs: e.reset(**kw), env, twin):
                env, twin = _pair()


def fuzz_step() -> None:
    env, twin = _pair()
    for v in junk():
        if attempt(f"step({v!r:.60})", lambda e=env, v=v: e.step(v), env, twin):
            twin.step(v)  # accepted (e.g. a float64 or int array of 16): the twin takes it too
            if not same(env, twin):
                failures.append(f"step({v!r:.60}) accepted but not deterministic")
            env, twin = _pair()


def fuzz_set_state() -> None:
    env, twin = _pair()
    good = json.loads(env.get_state())
    texts: list[Any] = list(junk())
    for v in junk():
        unencodable = np.ndarray | complex | bytes | bytearray | set | frozenset | slice | type | range
        if isinstance(v, unencodable) or callable(v) or v is Ellipsis or type(v) is object:
            continue
        for key in ("format", "version", "task", "checksum", "state"):
            texts.append(json.dumps({**good, key: v}, default=str))
        texts.append(json.dumps({**good, "state": {**good["state"], "time": v}}, default=str))
        texts.append(json.dumps({**good, "state": {**good["state"], "arms": v}}, default=str))
    for text in texts:
        attempt(f"set_state({str(text)[:80]})", lambda t=text: env.set_state(t), env, twin)


def fuzz_make() -> None:
    import gymnasium as gym

    from srl_gym.envs import ReachEnv
    from srl_gym.envs.base import ALLOWED_KWARGS

    for key in (*ALLOWED_KWARGS, "time_limit", "max_episode_steps", "unknown_keyword"):
        for v in junk():

            def make(k: str = key, v: Any = v) -> None:
                if k == "render_mode" and v is not None and not isinstance(v, str):
                    # gymnasium.make itself calls render_mode.endswith() first: build the env directly.
                    env = ReachEnv(render_mode=v)
                else:
                    env = gym.make(ENV_ID, **{k: v})
                env.reset(seed=0)
                env.step(np.zeros(16, np.float32))
                env.close()

            # Gymnasium 1.2's TimeLimit asserts its max_episode_steps (gymnasium.make's own argument).
            also = (AssertionError,) if key == "max_episode_steps" else ()
            attempt(f"make({key}={v!r:.60})", make, also=also)


def fuzz_make_vec() -> None:
    import gymnasium as gym

    for key in (
        "num_envs",
        "threads",
        "max_episode_steps",
        "time_limit",
        "autoreset_mode",
        "frame_skip",
        "render_mode",
        "copy",
        "bogus",
    ):
        for v in junk():

            def make(k: str = key, v: Any = v) -> None:
                kw = {"num_envs": 2, "threads": 1, k: v} if k != "num_envs" else {"num_envs": v, "threads": 1}
                envs = gym.make_vec(ENV_ID, vectorization_mode="vector_entry_point", **kw)
                envs.reset(seed=0)
                envs.step(np.zeros(envs.action_space.shape, np.float32))

            attempt(f"make_vec({key}={v!r:.60})", make)
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", threads=1)
    envs.reset(seed=0)
    for v in junk():
        attempt(f"vector reset(seed={v!r:.60})", lambda v=v: envs.reset(seed=v))
        attempt(f"vector step({v!r:.60})", lambda v=v: envs.step(v))
        attempt(f"vector set_state(0, {v!r:.60})", lambda v=v: envs.set_state(0, v))
        attempt(f"vector get_state({v!r:.60})", lambda v=v: envs.get_state(v))


def fuzz_sb3() -> None:
    from srl_gym.sb3 import SrlVecEnv

    for key in ("env_id", "n_envs", "threads", "max_episode_steps", "render_mode", "width", "control_mode"):
        for v in junk():

            def make(k: str = key, v: Any = v) -> None:
                kw: dict[str, Any] = {"env_id": ENV_ID, "n_envs": 2, "threads": 1, k: v}
                venv = SrlVecEnv(**kw)
                venv.reset()

            attempt(f"SrlVecEnv({key}={v!r:.60})", make)
    venv = SrlVecEnv(ENV_ID, n_envs=2, threads=1)
    venv.reset()
    for v in junk():
        attempt(f"sb3 seed({v!r:.60})", lambda v=v: venv.seed(v))
        attempt(f"sb3 step({v!r:.60})", lambda v=v: (venv.step_async(v), venv.step_wait()))
        attempt(
            f"sb3 env_method(set_state, {v!r:.60})", lambda v=v: venv.env_method("set_state", v, indices=[0])
        )
        # An unknown method name is an AttributeError, as in SB3's own VecEnvs.
        attempt(f"sb3 env_method({v!r:.60})", lambda v=v: venv.env_method(v), also=(AttributeError,))
        attempt(f"sb3 get_attr({v!r:.60})", lambda v=v: venv.get_attr("config", indices=v))
    venv.reset()  # still usable after all that
    venv.step_async(np.zeros((2, 16), np.float32))
    venv.step_wait()


def fuzz_gen3() -> None:
    from srl_gym import Gen3

    arm = Gen3()
    q = np.zeros(7)
    calls: dict[str, Callable[[Any], Any]] = {
        "forward_kinematics": arm.forward_kinematics,
        "link_poses": arm.link_poses,
        "jacobian": arm.jacobian,
        "mass_matrix": arm.mass_matrix,
        "bias_forces(q)": lambda v: arm.bias_forces(v, q),
        "bias_forces(gravity)": lambda v: arm.bias_forces(q, q, v),
        "inverse_dynamics": lambda v: arm.inverse_dynamics(q, q, v),
        "forward_dynamics": lambda v: arm.forward_dynamics(q, v, q),
        "inverse_kinematics(target)": lambda v: arm.inverse_kinematics(v),
        "inverse_kinematics(q_seed)": lambda v: arm.inverse_kinematics(np.eye(4), v),
        "inverse_kinematics(seed)": lambda v: arm.inverse_kinematics(np.eye(4), None, v),
        "from_json": Gen3.from_json,
    }
    for name, call in calls.items():
        for v in junk():
            attempt(f"Gen3.{name}({v!r:.60})", lambda c=call, v=v: c(v))
    assert arm.forward_kinematics(q).shape == (4, 4)


def fuzz_planning() -> None:
    from srl_gym import _core, planning

    _, start, goal, obstacles = _core.planner_benchmark(0, "rrt_connect")
    obstacles = json.loads(obstacles)
    base = {
        "start": start,
        "goal": goal,
        "obstacles": obstacles,
        "seed": 1,
        "max_iterations": 300,
        "avatar": "squatting",
    }
    for key in ("start", "goal", "obstacles", "method", "seed", "max_iterations", "step_size", "avatar"):
        for v in junk():
            if key == "max_iterations" and isinstance(v, int | np.integer) and 300 < v < 2**63:
                continue  # a long search, not a malformed value
            if key == "step_size" and isinstance(v, float | np.floating) and 0 < v < 1e-3:
                continue
            attempt(f"plan({key}={v!r:.60})", lambda k=key, v=v: planning.plan(**{**base, k: v}))
            attempt(f"is_valid({key}={v!r:.60})", lambda v=v: planning.is_valid(v, obstacles))


@pytest.mark.parametrize("group", GROUPS)
def test_fuzz(group: str) -> None:
    run = subprocess.run([sys.executable, __file__, group], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"exit {run.returncode}\n{run.stdout[-4000:]}\n{run.stderr[-4000:]}"
    assert "FUZZ OK" in run.stdout


if __name__ == "__main__":
    import warnings

    import gymnasium

    import srl_gym  # noqa: F401  (registers the ids)

    warnings.simplefilter("ignore")
    CLEAR = (*CLEAR, gymnasium.error.Error)  # Gymnasium's own checks in make / make_vec
    globals()[f"fuzz_{sys.argv[1]}"]()
    for line in failures:
        print("FUZZ FAIL", line)
    if failures:
        sys.exit(1)
    print("FUZZ OK")
