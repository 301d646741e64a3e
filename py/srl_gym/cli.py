"""The ``srl-gym`` command line. Subcommands are registered in :func:`build_parser`.

Examples: ``srl-gym bench dynamics --json runs/bench/dynamics.json``,
``srl-gym bench env --json runs/bench/env.json``,
``srl-gym collect --policy expert --env srl_gym/Reach-v0 --episodes 100 --seed 0 --out runs/ds/reach``
(:mod:`srl_gym.datasets`), ``srl-gym bc`` / ``srl-gym dagger`` (:mod:`srl_gym.imitation`),
``srl-gym evaluate --policy runs/bc_reach.zip --env srl_gym/Reach-v0 --episodes 100 --seed 10000``;
``--ray ADDRESS`` runs evaluate / collect over a Ray cluster (:mod:`srl_gym.cluster`).
"""

from __future__ import annotations

import argparse
import functools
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

    perturbation = evaluate.perturbation_arg(args.perturbation, args.perturbation_json, args.perturb)
    kwargs = {} if perturbation is None else {"perturbation": perturbation}
    if args.control_mode is not None:
        kwargs["control_mode"] = args.control_mode
    if (compliance := evaluate.compliance_arg(args.compliance)) is not None:
        kwargs["compliance"] = compliance
    if args.ray:
        from srl_gym import cluster

        result = cluster.evaluate(args.ray, args.policy, args.env, args.episodes, args.seed, **kwargs)
    else:
        result = evaluate.evaluate(args.policy, args.env, args.episodes, args.seed, **kwargs)
    evaluate.print_table(result)
    evaluate.main_json(result, args.json)
    return 0


def _robustness(args: argparse.Namespace) -> int:
    from srl_gym import robustness

    return robustness.run(args)


def _collect(args: argparse.Namespace) -> int:
    from srl_gym import datasets

    collect = datasets.collect
    if args.ray:
        from srl_gym import cluster

        collect = functools.partial(cluster.collect, args.ray)
    ds = collect(
        args.env,
        args.control_mode,
        args.episodes,
        args.seed,
        args.out,
        args.policy,
        args.dataset_id,
        progress=not args.no_progress,
    )
    where = args.out or f"Minari root, id {ds.id}"
    print(f"wrote {ds.total_episodes} episodes, {ds.total_steps} steps to {where}")
    return 0


_FEATURES_HELP = "the policy's inputs: the observation plus goal/hand/tube − TCP per arm, or alone"


def _bc(args: argparse.Namespace) -> int:
    from srl_gym import imitation

    return imitation.run_bc(args)


def _dagger(args: argparse.Namespace) -> int:
    from srl_gym import imitation

    return imitation.run_dagger(args)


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
    ev.add_argument(
        "--policy",
        default="expert",
        help="expert | random | zero | teacher:NAME (srl_gym.teachers) | path to a saved SB3 model | "
        "a stage-gated manifest (.json)",
    )
    ev.add_argument("--env", default="srl_gym/Assembly-v0", help="env id (default srl_gym/Assembly-v0)")
    ev.add_argument("--episodes", type=int, default=10)
    ev.add_argument("--seed", type=int, default=0, help="first episode seed")
    ev.add_argument(
        "--control-mode",
        default=None,
        help="env control_mode (default: the one a model zip records, else joint_delta)",
    )
    ev.add_argument("--json", help="write the per-episode results and summary here")
    ev.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="split the seeds over the Ray cluster at ADDRESS (auto, HOST:PORT, ray://HOST:PORT)",
    )
    ev.add_argument("--perturbation", help="perturbation preset: none | mild | harsh (docs/perturbations.md)")
    ev.add_argument("--perturbation-json", help="perturbation fields as a JSON object, over the preset")
    ev.add_argument("--perturb", action="append", metavar="FIELD=VALUE", help="one field (repeat)")
    ev.add_argument(
        "--compliance",
        help="compliance preset (none | admittance) or a JSON object of fields (docs/compliance.md)",
    )
    ev.set_defaults(func=_evaluate)

    rb = commands.add_parser("robustness", help="sweep perturbations one family at a time: JSON + plot")
    rb.add_argument("--env", required=True, help="env id, e.g. srl_gym/Trace-v0")
    rb.add_argument("--policy", default="expert", help="expert | random | zero | path to a saved SB3 model")
    rb.add_argument("--levels", default="0,1,2,4", help="multiples of the mild preset (default 0,1,2,4)")
    rb.add_argument(
        "--families",
        default=None,
        help="comma-separated subset of the families (default all; none with --field unless given)",
    )
    rb.add_argument(
        "--field",
        action="append",
        metavar="NAME=V1,V2,...",
        help="also sweep one perturbation field over these values (repeat): tube_length_spread=0,0.1,0.2",
    )
    rb.add_argument("--over", default="none", help="preset the --field sweeps sit on (default none)")
    rb.add_argument("--episodes", type=int, default=100, help="episodes per point (default 100)")
    rb.add_argument("--seed", type=int, default=10_000, help="first episode seed (default 10000)")
    rb.add_argument("--out", default="results/robustness/sweep", help="path stem of the .json and .png")
    rb.set_defaults(func=_robustness)

    co = commands.add_parser("collect", help="record expert episodes as a Minari dataset (srl_gym.datasets)")
    co.add_argument("--policy", default="expert", choices=("expert",), help="who acts (default expert)")
    co.add_argument("--env", required=True, help="env id, e.g. srl_gym/Reach-v0")
    co.add_argument("--control-mode", default="joint_delta", help="env control_mode (default joint_delta)")
    co.add_argument("--episodes", type=int, default=10)
    co.add_argument("--seed", type=int, default=0, help="first episode seed (then seed + 1, ...)")
    co.add_argument("--out", default=None, help="dataset folder to create (default: Minari's datasets root)")
    co.add_argument("--dataset-id", default=None, help="Minari id (default srl_gym/<task>/expert-<mode>-v0)")
    co.add_argument("--no-progress", action="store_true", help="no progress bar")
    co.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="split the seeds over the Ray cluster at ADDRESS (auto, HOST:PORT, ray://HOST:PORT)",
    )
    co.set_defaults(func=_collect)

    bc = commands.add_parser("bc", help="behaviour cloning on a dataset; saves an SB3 PPO zip")
    bc.add_argument("--dataset", required=True, help="dataset folder from srl-gym collect, or a Minari id")
    bc.add_argument("--env", default=None, help="env id (default: the dataset's)")
    bc.add_argument("--loss", choices=("mse", "nll"), default="mse", help="mse on the mean or Gaussian nll")
    bc.add_argument("--batches", type=int, default=10_000, help="gradient steps (default 10000)")
    bc.add_argument("--batch-size", type=int, default=256)
    bc.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate (default 1e-3)")
    bc.add_argument("--seed", type=int, default=0)
    bc.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    bc.add_argument("--features", choices=("relative", "raw"), default="relative", help=_FEATURES_HELP)
    bc.add_argument("--out", required=True, help="model zip to write (loads with PPO.load)")
    bc.set_defaults(func=_bc)

    da = commands.add_parser("dagger", help="exact DAgger with the expert; saves an SB3 PPO zip")
    da.add_argument("--env", required=True, help="env id")
    da.add_argument("--control-mode", default="joint_delta")
    da.add_argument("--rounds", type=int, default=5)
    da.add_argument("--episodes-per-round", type=int, default=10)
    da.add_argument("--beta", type=float, default=0.5, help="the expert acts with probability BETA ** round")
    da.add_argument("--dataset", default=None, help="initial dataset (srl-gym collect folder or Minari id)")
    da.add_argument("--batches-per-round", type=int, default=2_000, help="gradient steps after each round")
    da.add_argument("--seed", type=int, default=0, help="first episode seed; also seeds the training")
    da.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    da.add_argument("--features", choices=("relative", "raw"), default="relative", help=_FEATURES_HELP)
    da.add_argument("--out", required=True, help="model zip to write (loads with PPO.load)")
    da.set_defaults(func=_dagger)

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
