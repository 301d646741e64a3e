"""Rigid-body dynamics of one Gen3 from Python: srl_gym vs MuJoCo vs Pinocchio, side by side.

Every engine runs the same exported model (``Gen3().to_mjcf()``) on the same seeded fixture of random
states, and every timed call starts from ``q`` (and ``qd``, ``qdd``/``tau``) given as NumPy arrays, so each
row compares the same work as seen from Python (srl_gym ``Gen3`` | MuJoCo | Pinocchio):

- FK: ``forward_kinematics`` | qpos = q, ``mj_kinematics`` | ``forwardKinematics``
- Jacobian: ``jacobian`` | + ``mj_comPos`` + ``mj_jacSite`` | ``computeJointJacobians``
- M(q): ``mass_matrix`` | + ``mj_comPos`` + ``mj_crb`` + ``mj_fullM`` | ``crba``
- RNEA: ``inverse_dynamics`` | + ``mj_comPos`` + ``mj_comVel`` + ``mj_rne`` | ``rnea``
- ABA: ``forward_dynamics`` | ``mj_forward`` (the whole pipeline) | ``aba``

Times are the median over repeats of the mean per-call time of a loop over the fixture. The Rust-only
numbers (no Python) come from ``cargo bench -p srl-env-core --bench dynamics``; when its results are
found under ``target/criterion`` they are shown in a last column.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from srl_gym.core import Gen3

OPERATIONS = ["FK", "Jacobian", "M(q)", "RNEA", "ABA"]
CRITERION_IDS = {
    "FK": "gen3/forward_kinematics",
    "Jacobian": "gen3/fk+jacobian",
    "M(q)": "gen3/crba",
    "RNEA": "gen3/rnea",
    "ABA": "gen3/aba",
}


def fixture(seed: int, n: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``n`` seeded states ``(q, qd, qdd_or_tau)`` within the joint limits (the Rust bench's ranges)."""
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-2.0, 2.0, 7), rng.uniform(-1.0, 1.0, 7), rng.uniform(-5.0, 5.0, 7)) for _ in range(n)
    ]


def time_per_call(fn: Callable, states: list, repeats: int, min_time: float) -> float:
    """Median over ``repeats`` of the mean seconds per call of ``fn(*state)`` over the fixture."""
    loops = 1
    while True:  # calibrate the inner loop so one repeat lasts at least min_time
        t0 = time.perf_counter()
        for _ in range(loops):
            for s in states:
                fn(*s)
        if time.perf_counter() - t0 >= min_time:
            break
        loops *= 2
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(loops):
            for s in states:
                fn(*s)
        samples.append((time.perf_counter() - t0) / (loops * len(states)))
    return statistics.median(samples)


def srl_gym_calls() -> dict[str, Callable]:
    arm = Gen3()
    return {
        "FK": lambda q, v, a: arm.forward_kinematics(q),
        "Jacobian": lambda q, v, a: arm.jacobian(q),
        "M(q)": lambda q, v, a: arm.mass_matrix(q),
        "RNEA": lambda q, v, a: arm.inverse_dynamics(q, v, a),
        "ABA": lambda q, v, a: arm.forward_dynamics(q, v, a),
    }


def mujoco_calls(xml: str) -> dict[str, Callable]:
    import mujoco

    from srl_gym.bench.peers import mujoco_model

    m, d = mujoco_model(xml)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool_center_point")
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mass = np.zeros((m.nv, m.nv))
    tau = np.zeros(m.nv)

    def fk(q, v, a):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)

    def jac(q, v, a):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, jacp, jacr, site)

    def crb(q, v, a):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)
        mujoco.mj_fullM(m, d, mass)

    def rne(q, v, a):
        d.qpos[:] = q
        d.qvel[:] = v
        d.qacc[:] = a
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 1, tau)

    def forward(q, v, t):
        d.qpos[:] = q
        d.qvel[:] = v
        d.qfrc_applied[:] = t
        mujoco.mj_forward(m, d)

    return {"FK": fk, "Jacobian": jac, "M(q)": crb, "RNEA": rne, "ABA": forward}


def pinocchio_calls(xml: str) -> dict[str, Callable]:
    import pinocchio as pin

    from srl_gym.bench.peers import pinocchio_model

    m, d = pinocchio_model(xml)
    return {
        "FK": lambda q, v, a: pin.forwardKinematics(m, d, q),
        "Jacobian": lambda q, v, a: pin.computeJointJacobians(m, d, q),
        "M(q)": lambda q, v, a: pin.crba(m, d, q),
        "RNEA": lambda q, v, a: pin.rnea(m, d, q, v, a),
        "ABA": lambda q, v, a: pin.aba(m, d, q, v, a),
    }


def criterion_medians(target_dir: Path) -> dict[str, float]:
    """Median seconds of the ``gen3/*`` criterion benches found under ``target_dir/criterion``."""
    out: dict[str, float] = {}
    for bench in (target_dir / "criterion").glob("*/new/benchmark.json"):
        try:
            full_id = json.loads(bench.read_text())["full_id"]
            est = json.loads((bench.parent / "estimates.json").read_text())
        except (OSError, KeyError, ValueError):
            continue
        for op, cid in CRITERION_IDS.items():
            if full_id == cid:
                out[op] = est["median"]["point_estimate"] * 1e-9
    return out


def _fmt(seconds: float | None) -> str:
    return "—" if seconds is None else f"{seconds * 1e6:8.3f}"


def table(results: dict[str, dict[str, float | None]], engines: list[str]) -> str:
    head = "| operation | " + " | ".join(f"{e} (µs)" for e in engines) + " |"
    rule = "|---|" + "---:|" * len(engines)
    rows = [f"| {op} | " + " | ".join(_fmt(results[e].get(op)) for e in engines) + " |" for op in OPERATIONS]
    return "\n".join([head, rule, *rows])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=42, help="fixture seed (default 42)")
    parser.add_argument("--states", type=int, default=64, help="states in the fixture (default 64)")
    parser.add_argument("--repeats", type=int, default=15, help="timed repeats (default 15)")
    parser.add_argument(
        "--min-time", type=float, default=0.02, help="seconds per repeat, at least (default 0.02)"
    )
    parser.add_argument("--json", type=Path, default=None, metavar="FILE", help="write results as JSON")
    parser.add_argument(
        "--target-dir",
        type=Path,
        default=Path(os.environ.get("CARGO_TARGET_DIR", "target")),
        help="cargo target dir holding criterion results (default $CARGO_TARGET_DIR or ./target)",
    )


def run(args: argparse.Namespace) -> int:
    states = fixture(args.seed, args.states)
    xml = Gen3().to_mjcf()
    engines: dict[str, Callable[[], dict[str, Callable]]] = {
        "srl_gym": srl_gym_calls,
        "MuJoCo": lambda: mujoco_calls(xml),
        "Pinocchio": lambda: pinocchio_calls(xml),
    }
    results: dict[str, dict[str, float | None]] = {}
    versions: dict[str, str] = {}
    for name, make in engines.items():
        try:
            calls = make()
        except ImportError as e:
            print(f"{name}: skipped ({e}); install the bench extra: pip install 'srl-gym[bench]'")
            results[name] = {}
            continue
        results[name] = {
            op: time_per_call(fn, states, args.repeats, args.min_time) for op, fn in calls.items()
        }
    for mod in ("srl_gym", "mujoco", "pinocchio", "numpy"):
        try:
            versions[mod] = __import__(mod).__version__
        except ImportError:
            pass
    names = list(engines)
    crit = criterion_medians(args.target_dir)
    if crit:
        results["Rust (criterion)"] = dict(crit)
        names.append("Rust (criterion)")
    print(
        f"Gen3 rigid-body dynamics, median time per call from Python, "
        f"{args.states} seeded states (seed {args.seed})"
    )
    print(table(results, names))
    if not crit:
        print(
            "Rust-only numbers: cargo bench -p srl-env-core --bench dynamics (then rerun to show them here)"
        )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {
            "benchmark": "dynamics",
            "unit": "seconds per call (median of repeats)",
            "seed": args.seed,
            "states": args.states,
            "repeats": args.repeats,
            "machine": {
                "platform": platform.platform(),
                "processor": platform.processor(),
                "cpus": os.cpu_count(),
            },
            "versions": versions,
            "results": results,
        }
        args.json.write_text(json.dumps(payload, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_dynamics", description=__doc__.split("\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
