"""Environment throughput from Python (``srl-gym bench env``): the Rust core's physics step, the Gymnasium
env per control mode, the vector env (N = 1, 8, 64; 1 and 2 threads), the SB3 adapter, memory per env, and
two reference points: MuJoCo (PyPI) stepping the same two-arm model (two ``Gen3().to_mjcf()`` arms,
capsule contacts on, dt = 2 ms) and Gymnasium's ``Pusher-v5``.

- core physics step: ``_core.Env.step`` timed at ``frame_skip`` 1 and 10 (zero ``joint_delta`` action);
  the difference / 9 is one physics step (scene, grasps, collision distances, PID), the rest the per-call
  overhead (binding, observation, reward, info dict).
- Python ``env.step``: ``gymnasium.make(id, control_mode=m)`` with its default wrappers, ``frame_skip`` 10,
  seeded random actions scaled by 0.1, reset when an episode ends (resets not timed separately).
- single env: ``gymnasium.make(id).unwrapped.step``, zero action, frame_skip 10: the reference of the
  vector rows, each also given as a ratio to it (measured in the same run).
- vector env: ``make_vec(..., vectorization_mode="vector_entry_point")``, zero actions, env-steps/s =
  N × batch steps/s; the wrapper's own overhead is the time in its ``step`` outside the core
  ``BatchEnv.step`` (autoresets included), per env-step.
- Python loop: N single envs seeded like the vector env's N envs, stepped one after another: the
  single env's episodes (one seed) are not the vector env's (N seeds) and one env stays in cache where N do
  not, so this is the like-for-like reference of "batching removes Python overhead".
- parallel reference: two independent processes each stepping a single env at once against one alone
  (summed rates): the most two threads can give on this machine as it is shared now; the vector env's
  2-thread ratios are to be read against it.
- memory: RSS growth of the process per env when a 64-env batch is built and reset.

Numbers depend on the machine and its load; run on an idle machine and compare rows of one run.
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import statistics
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import srl_gym
from srl_gym import _core

ENV_ID = "srl_gym/Assembly-v0"
MODES = ("joint_delta", "joint_position", "torque")


REPEATS = 5
"""Timing windows per measurement; each figure is their median."""


def rate(step: Callable[[], int], min_time: float) -> float:
    """Steps per second of ``step`` (which returns how many steps it did): the median over ``REPEATS``
    windows of at least ``min_time`` s each."""
    step()  # warm-up
    rates = []
    for _ in range(REPEATS):
        n, t0 = 0, time.perf_counter()
        while (elapsed := time.perf_counter() - t0) < min_time:
            n += step()
        rates.append(n / elapsed)
    return statistics.median(rates)


def core_rate(frame_skip: int, min_time: float) -> float:
    env = _core.Env("assembly", json.dumps({"frame_skip": frame_skip, "max_episode_steps": 2**53}))
    env.reset(0)
    action = np.zeros(_core.ACTION_SIZE, np.float32)
    seed = [0]

    def step() -> int:
        for _ in range(100):
            if env.step(action)[2]:
                seed[0] += 1
                env.reset(seed[0])
        return 100

    return rate(step, min_time)


def gym_rate(mode: str, min_time: float) -> float:
    env = gym.make(ENV_ID, control_mode=mode)
    env.reset(seed=0)
    actions = 0.1 * np.random.default_rng(0).uniform(-1, 1, (256, _core.ACTION_SIZE)).astype(np.float32)

    def step() -> int:
        for a in actions:
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()
        return len(actions)

    return rate(step, min_time)


def single_rate(min_time: float) -> float:
    """``gymnasium.make(id).unwrapped.step`` with a zero action, reset when an episode ends."""
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    action = np.zeros(_core.ACTION_SIZE, np.float32)

    def step() -> int:
        for _ in range(100):
            _, _, te, tr, _ = env.step(action)
            if te or tr:
                env.reset()
        return 100

    return rate(step, min_time)


def loop_rate(n: int, min_time: float) -> float:
    """``n`` single envs (``gymnasium.make(id).unwrapped``) seeded ``0 … n − 1`` like the vector env's,
    stepped one after the other in a Python loop (zero actions, each reset when its episode ends): what
    the vector env replaces, on the same episodes and with the same memory footprint."""
    envs = [gym.make(ENV_ID).unwrapped for _ in range(n)]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    action = np.zeros(_core.ACTION_SIZE, np.float32)

    def step() -> int:
        for env in envs:
            _, _, te, tr, _ = env.step(action)
            if te or tr:
                env.reset()
        return n

    return rate(step, min_time)


def _single_rate_worker(args: tuple[float, Any]) -> float:
    """One process of :func:`process_scaling`: waits for the others, then times :func:`single_rate`."""
    min_time, barrier = args
    barrier.wait()
    return single_rate(min_time)


def process_scaling(processes: int, min_time: float) -> float:
    """This machine's own parallel ceiling: the summed single-env rate of ``processes`` independent
    processes stepping at once, over one process's rate, measured now (no threads, no shared state:
    what the cores give, however the host shares them)."""
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    totals = []
    for k in (1, processes):
        with ctx.Manager() as manager:
            barrier = manager.Barrier(k)
            with ctx.Pool(k) as pool:
                totals.append(sum(pool.map(_single_rate_worker, [(min_time, barrier)] * k)))
    return totals[1] / totals[0]


class _TimedCore:
    """A ``BatchEnv`` whose ``step`` adds its duration to ``seconds`` (everything else delegated)."""

    def __init__(self, core: Any) -> None:
        self.core, self.seconds = core, 0.0

    def step(self, *args: Any) -> Any:
        t0 = time.perf_counter()
        out = self.core.step(*args)
        self.seconds += time.perf_counter() - t0
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self.core, name)


def wrapper_overhead(n: int, threads: int, min_time: float) -> float:
    """The vector wrapper's own time per env-step (s): the median over ``REPEATS`` windows of the time
    in its ``step`` outside the core ``BatchEnv.step`` (timed inside each call, so the physics' noise
    does not enter), autoresets included."""
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", threads=threads)
    driver = venv.unwrapped.driver
    driver.core = timed = _TimedCore(driver.core)
    venv.reset(seed=0)
    actions = np.zeros((n, _core.ACTION_SIZE), np.float32)
    venv.step(actions)  # warm-up
    overheads = []
    for _ in range(REPEATS):
        steps, timed.seconds, t0 = 0, 0.0, time.perf_counter()
        while (elapsed := time.perf_counter() - t0) < min_time:
            for _ in range(10):
                venv.step(actions)
            steps += 10
        overheads.append((elapsed - timed.seconds) / (steps * n))
    return statistics.median(overheads)


def vector_rate(n: int, threads: int, min_time: float) -> float:
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", threads=threads)
    venv.reset(seed=0)
    actions = np.zeros((n, _core.ACTION_SIZE), np.float32)

    def step() -> int:
        for _ in range(20):
            venv.step(actions)
        return 20 * n

    return rate(step, min_time)


def sb3_rate(n: int, threads: int, min_time: float) -> float | None:
    try:
        from srl_gym.sb3 import make_vec_env
    except ImportError:
        return None
    venv = make_vec_env(ENV_ID, n_envs=n, threads=threads)
    venv.reset()
    actions = np.zeros((n, _core.ACTION_SIZE), np.float32)

    def step() -> int:
        for _ in range(20):
            venv.step(actions)
        return 20 * n

    return rate(step, min_time)


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def memory_per_env(n: int = 64) -> float | None:
    if platform.system() != "Linux":
        return None
    before = rss_bytes()
    batch = _core.BatchEnv("assembly", "{}", n, 1)
    batch.reset(0)
    batch.step(np.zeros((n, _core.ACTION_SIZE), np.float32))
    growth = rss_bytes() - before
    del batch
    return growth / n


def two_arm_mjcf() -> str:
    """Two ``Gen3().to_mjcf()`` arms on a backpack-like base, every capsule colliding (adjacent links are
    excluded by MuJoCo's parent-child filter), timestep 2 ms, a floor, the core's armature and damping."""
    root = ET.fromstring(srl_gym.Gen3().to_mjcf())
    world = root.find("worldbody")
    arm = world.find("body")
    world.remove(arm)
    for prefix, pos, quat in (
        ("main_", "-0.25 -0.18 1.35", "0.7071 0 0.7071 0"),
        ("secondary_", "-0.25 0.18 1.35", "0.7071 0 0.7071 0"),
    ):
        copy = ET.fromstring(ET.tostring(arm))
        copy.set("pos", pos)
        copy.set("quat", quat)
        for el in copy.iter():
            if "name" in el.attrib:
                el.set("name", prefix + el.get("name"))
            if el.tag == "geom":
                el.set("contype", "1")
                el.set("conaffinity", "1")
        world.append(copy)
    ET.SubElement(world, "geom", name="floor", type="plane", size="5 5 0.1", contype="1", conaffinity="1")
    for act in root.findall("actuator"):
        root.remove(act)
    # The core's joint armature and damping defaults (0.2/0.1 kg·m², 0.5 N·m·s/rad), so both integrate
    # the same stiffness of problem (without armature the light wrist links make Euler unstable).
    for joint in root.iter("joint"):
        if joint.get("name", "").endswith(("joint_1", "joint_2", "joint_3", "joint_4")):
            joint.set("armature", "0.2")
        elif joint.get("name"):
            joint.set("armature", "0.1")
        if joint.get("name"):
            joint.set("damping", "0.5")
    return re.sub(r'timestep="[^"]*"', 'timestep="0.002"', ET.tostring(root, encoding="unicode"))


def mujoco_rate(min_time: float) -> tuple[float | None, str]:
    try:
        import mujoco
    except ImportError:
        return None, "mujoco not installed"
    model = mujoco.MjModel.from_xml_string(two_arm_mjcf())
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    torques = rng.uniform(-1, 1, (100, model.nv))

    def step() -> int:
        for tau in torques:
            data.qfrc_applied[:] = tau
            mujoco.mj_step(model, data)
        return len(torques)

    return rate(step, min_time), f"mujoco {mujoco.__version__}, nq={model.nq}, ngeom={model.ngeom}"


def pusher_rate(min_time: float) -> tuple[float | None, str]:
    try:
        env = gym.make("Pusher-v5")
    except Exception as e:  # gymnasium[mujoco] missing
        return None, f"skipped: {type(e).__name__}: {e}"
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (256, *env.action_space.shape)).astype(np.float32)

    def step() -> int:
        for a in actions:
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()
        return len(actions)

    return rate(step, min_time), "gymnasium Pusher-v5 (MuJoCo, frame_skip 5)"


def measure(min_time: float) -> dict[str, Any]:
    rows: list[dict[str, Any]] = []

    def add(name: str, value: float | None, unit: str, note: str = "") -> None:
        rows.append({"name": name, "value": value, "unit": unit, "note": note})

    r1, r10 = core_rate(1, min_time), core_rate(10, min_time)
    physics = 9.0 / (1.0 / r10 - 1.0 / r1) if r10 < r1 else None
    add("core env.step, frame_skip 1", r1, "steps/s", "_core.Env, joint_delta, zero action")
    add("core env.step, frame_skip 10", r10, "steps/s", "_core.Env, joint_delta, zero action")
    add("core physics step (difference / 9)", physics, "steps/s", "goal ≥ 250,000")
    if physics:
        add("per-call overhead (binding, obs, reward, info)", 1e6 * (1 / r1 - 1 / physics), "µs", "")
    for mode in MODES:
        add(
            f"gymnasium env.step, {mode}",
            gym_rate(mode, min_time),
            "steps/s",
            "frame_skip 10, make() wrappers" + (" (goal ≥ 20,000)" if mode == "joint_delta" else ""),
        )
    single = single_rate(min_time)
    add("single env (unwrapped) env.step", single, "steps/s", "zero action, frame_skip 10: the reference")
    goals = {(1, 1): " (goal ≥ 0.9)", (64, 1): " (goal ≥ 1.0)"}
    vec: dict[tuple[int, int], float] = {}
    for n in (1, 8, 64):
        for threads in (1, 2):
            vec[n, threads] = vector_rate(n, threads, min_time)
            add(f"vector env N={n}, threads={threads}", vec[n, threads], "env-steps/s", "zero actions")
            add(
                f"  N={n}, threads={threads} / single env",
                vec[n, threads] / single,
                "×",
                goals.get((n, threads), ""),
            )
    for n in (8, 64):
        loop = loop_rate(n, min_time)
        add(f"Python loop over {n} single envs", loop, "env-steps/s", "seeds 0…N−1, as the vector env's")
        add(f"  vector N={n}, threads=1 / that loop", vec[n, 1] / loop, "×", "same episodes, same footprint")
    for n in (8, 64):
        add(f"vector env N={n}, 2 threads / 1 thread", vec[n, 2] / vec[n, 1], "×", "goal ≥ 1.9")
    add(
        "  reference: 2 single-env processes / 1",
        process_scaling(2, min_time),
        "×",
        "this machine's ceiling for 2 threads, now",
    )
    overhead = wrapper_overhead(64, 1, min_time)
    add("vector wrapper overhead, N=64, 1 thread", 1e6 * overhead, "µs/env-step", "goal ≤ 2")
    sb3 = sb3_rate(8, 2, min_time)
    add("SB3 adapter N=8, threads=2", sb3, "env-steps/s", "VecMonitor included")
    add("  SB3 N=8, threads=2 / single env", None if sb3 is None else sb3 / single, "×", "goal ≥ 1.8")
    mem = memory_per_env(64)
    add("memory per env (RSS growth, N=64)", None if mem is None else mem / 1024, "KiB", "")
    mj, note = mujoco_rate(min_time)
    add("MuJoCo mj_step, same two-arm model", mj, "steps/s", note)
    if mj and physics:
        add("core physics / MuJoCo", physics / mj, "×", "goal ≥ 1.5")
    pusher, note = pusher_rate(min_time)
    add("Gymnasium Pusher-v5 env.step", pusher, "steps/s", note)
    return {
        "benchmark": "env",
        "env_id": ENV_ID,
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor(),
            "python": platform.python_version(),
        },
        "srl_gym": srl_gym.__version__,
        "min_time_s": min_time,
        "repeats": REPEATS,
        "rows": rows,
    }


def print_table(result: dict[str, Any]) -> None:
    rows = result["rows"]
    width = max(len(r["name"]) for r in rows)
    print(f"{'measure'.ljust(width)}  {'value':>12}  unit         note")
    print("-" * (width + 40))
    for r in rows:
        v = r["value"]
        text = "n/a" if v is None else (f"{v:,.0f}" if abs(v) >= 100 else f"{v:.2f}")
        print(f"{r['name'].ljust(width)}  {text:>12}  {r['unit']:<11}  {r['note']}")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--min-time",
        type=float,
        default=0.3,
        help=f"seconds per timing window; each figure is the median of {REPEATS} (default 0.3)",
    )
    parser.add_argument("--json", type=Path, default=None, metavar="FILE", help="write results as JSON")


def run(args: argparse.Namespace) -> int:
    result = measure(args.min_time)
    print_table(result)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))
