"""The ``srl-gym`` command line. Subcommands are registered in :func:`build_parser`.

Example: ``srl-gym bench dynamics --json runs/bench/dynamics.json``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence


def _bench_dynamics(args: argparse.Namespace) -> int:
    from srl_gym.bench import dynamics

    return dynamics.run(args)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser; each leaf subcommand sets ``func(args) -> int``."""
    from srl_gym import __version__
    from srl_gym.bench import dynamics

    parser = argparse.ArgumentParser(
        prog="srl-gym", description="SRL Gym: supernumerary robotic limbs simulation and benchmarks."
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    bench = commands.add_parser("bench", help="run a benchmark (prints a table, --json writes results)")
    benches = bench.add_subparsers(dest="bench", required=True, metavar="BENCHMARK")
    dyn = benches.add_parser(
        "dynamics", help="Gen3 FK/Jacobian/M/RNEA/ABA vs MuJoCo and Pinocchio, from Python"
    )
    dynamics.add_arguments(dyn)
    dyn.set_defaults(func=_bench_dynamics)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``srl-gym`` console script."""
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
