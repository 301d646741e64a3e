"""Learning curves from ``progress.csv`` logs: success rate and return vs timesteps, one curve per run
(PPO/SAC: over the last 20 training episodes; DAgger, ``imitate.py``: one point per round, the learner
alone on its validation episodes, vs the expert-labelled samples so far).

    python baselines/plot.py --runs baselines/runs --out baselines/results

Writes ``learning_<env>.png`` per env (two panels) and copies each run's log to
``<out>/progress_<run>.csv`` so the curves can be regenerated from committed files
(``--runs`` may also point at those copies: any ``progress*.csv`` with a ``config.json`` beside it or
a ``<algo>_<env>_s<seed>`` name).
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import shutil
import sys
from collections import defaultdict
from pathlib import Path


def read_csv(path: Path) -> dict[str, list[float]]:
    cols: dict[str, list[float]] = defaultdict(list)
    with open(path) as f:
        for row in csv.DictReader(f):
            for k, v in row.items():
                cols[k].append(float(v) if v not in ("", "nan") else float("nan"))
    return cols


def find_runs(root: Path) -> list[tuple[str, str, Path]]:
    """``(run name, env short name, csv path)`` for every run log under ``root``."""
    runs = []
    for cfg in sorted(root.glob("*/config.json")):
        c = json.loads(cfg.read_text())
        csvp = cfg.parent / "progress.csv"
        if csvp.exists():
            env = c["env"].split("/")[-1].split("-")[0].lower()
            runs.append((cfg.parent.name, env, csvp))
    for csvp in sorted(root.glob("progress_*.csv")):
        name = csvp.stem.removeprefix("progress_")
        m = re.match(r"([a-z+-]+)_([a-z]+)_s\d+$", name)
        if m:
            runs.append((name, m.group(2), csvp))
    return runs


def plot(runs: list[tuple[str, str, Path]], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_env: dict[str, list[tuple[str, Path]]] = defaultdict(list)
    for name, env, p in runs:
        by_env[env].append((name, p))
    written = []
    for env, items in sorted(by_env.items()):
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
        for name, p in items:
            d = read_csv(p)
            if not d.get("timesteps"):
                continue
            style = "--" if name.startswith("sac") else ":" if "shaped" in name else "-"
            if name.startswith(("dagger", "bc")):
                style = "o-"  # one point per DAgger round: the learner alone on validation seeds
            ax1.plot(d["timesteps"], d["success_rate"], style, label=name)
            ax2.plot(d["timesteps"], d["mean_return"], style, label=name)
        ax1.set(
            xlabel="timesteps (DAgger: expert-labelled steps), log scale",
            ylabel="success rate",
            ylim=(-0.05, 1.05),
            title=f"{env}: success rate",
        )
        ax2.set(xlabel="timesteps, log scale", ylabel="mean return", title=f"{env}: return")
        for ax in (ax1, ax2):
            ax.set_xscale("log")  # DAgger needs 10–100 k labelled steps where PPO runs for millions
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.tight_layout()
        path = out / f"learning_{env}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument(
        "--runs", default="baselines/runs", help="folder of run directories (or of progress_*.csv)"
    )
    p.add_argument("--out", default="baselines/results")
    a = p.parse_args(argv)
    root, out = Path(a.runs), Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = find_runs(root)
    if root.resolve() != out.resolve():  # keep committed copies of the logs
        copied = []
        for name, env, csvp in runs:
            if csvp.name == "progress.csv":
                dst = out / f"progress_{name}.csv"
                shutil.copyfile(csvp, dst)
                copied.append((name, env, dst))
            else:
                copied.append((name, env, csvp))
        runs = copied
    for path in plot(runs, out):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
