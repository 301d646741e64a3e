"""The ``srl-gym`` command line. Subcommands are registered in :func:`build_parser`.

Examples: ``srl-gym bench dynamics --json runs/bench/dynamics.json``,
``srl-gym bench env --json runs/bench/env.json``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence


def _bench_dynamics(args: argparse.Namespace) -> int:
    from srl_gym.bench import dynamics

    return dynamics.run(args)


def _bench_env(args: argparse.Namespace) -> int:
    from srl_gym.bench import env

    return env.run(args)


def _demo(args: argparse.Namespace) -> int:
    from pathlib import Path

    from srl_gym import demo

    metrics = demo.run_demo(args.seed, Path(args.out), video=not args.no_video)
    demo.print_summary(metrics)
    print(
        f"wrote {args.out}/metrics.json, tracing.png, joints.png"
        + ("" if args.no_video else ", episode.mp4, still.png")
    )
    return 0 if metrics["success"] else 1


def _evaluate(args: argparse.Namespace) -> int:
    from srl_gym import evaluate

    result = evaluate.evaluate(args.policy, args.env, args.episodes, args.seed)
    evaluate.print_table(result)
    evaluate.main_json(result, args.json)
    return 0


def _bench_planners(args: argparse.Namespace) -> int:
    import json

    from srl_gym.bench import planners

    result = planners.run(args.runs, args.max_iterations)
    planners.print_table(result)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser; each leaf subcommand sets ``func(args) -> int``."""
    from srl_gym import __version__
    from srl_gym.bench import dynamics

    parser = argparse.ArgumentParser(
        prog="srl-gym", description="SRL Gym: supernumerary robotic limbs simulation and benchmarks."
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = commands.add_parser("demo", help="the expert solving Assembly-v0: metrics.json, plots and a video")
    demo.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    demo.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    demo.add_argument("--no-video", action="store_true", help="skip rendering the video")
    demo.set_defaults(func=_demo)

    ev = commands.add_parser("evaluate", help="evaluate a policy over seeded episodes")
    ev.add_argument("--policy", default="expert", help="expert | random | zero | path to a saved SB3 model")
    ev.add_argument("--env", default="srl_gym/Assembly-v0", help="env id (default srl_gym/Assembly-v0)")
    ev.add_argument("--episodes", type=int, default=10)
    ev.add_argument("--seed", type=int, default=0, help="first episode seed")
    ev.add_argument("--json", help="write the per-episode results and summary here")
    ev.set_defaults(func=_evaluate)

    bench = commands.add_parser("bench", help="run a benchmark (prints a table, --json writes results)")
    benches = bench.add_subparsers(dest="bench", required=True, metavar="BENCHMARK")
    dyn = benches.add_parser(
        "dynamics", help="Gen3 FK/Jacobian/M/RNEA/ABA vs MuJoCo and Pinocchio, from Python"
    )
    dynamics.add_arguments(dyn)
    dyn.set_defaults(func=_bench_dynamics)
    from srl_gym.bench import env

    envb = benches.add_parser(
        "env", help="env throughput: core physics, Gymnasium, vector env, SB3, memory, MuJoCo, Pusher-v5"
    )
    env.add_arguments(envb)
    envb.set_defaults(func=_bench_env)
    pl = benches.add_parser(
        "planners", help="the study's Table 2: three planners on the dual-arm benchmark scene"
    )
    pl.add_argument("--runs", type=int, default=100, help="seeded runs per method (default 100)")
    pl.add_argument("--max-iterations", type=int, default=2000)
    pl.add_argument("--json", help="write the table as JSON")
    pl.set_defaults(func=_bench_planners)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``srl-gym`` console script."""
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
