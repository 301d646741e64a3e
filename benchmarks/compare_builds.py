"""Two builds side by side on a loaded machine: runs the same benchmark of each build alternately,
``--repeats`` times, and reports each build's median and their ratio (new / base), with the load average.

- ``--step BASE NEW``: two builds of the Rust ``step`` bench binary (``cargo bench --bench step --no-run``
  prints its path); times criterion's ``scene/physics_step+drive_worker`` (one physics step of the full
  scene and the worker's script), in µs.
- ``--site BASE NEW``: two ``site-packages``-like directories holding ``srl_gym`` (``pip install --target
  DIR --no-deps WHEEL``; ``-`` for the installed package); runs ``srl-gym bench env`` in each and compares
  every row.

Usage: ``python benchmarks/compare_builds.py --step OLD NEW --site OLD_DIR - --json FILE``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

#: criterion filter (a regex) of the bench `scene/physics_step+drive_worker`.
PHYSICS = "scene/physics_step"
#: criterion's line ``time:   [low mid high]`` (mid is its estimate).
TIME_LINE = re.compile(r"time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]")
UNITS = {"ns": 1e-3, "µs": 1.0, "us": 1.0, "ms": 1e3}


def physics_us(binary: str) -> float:
    """One criterion run of the physics-step bench: its estimate, in µs."""
    out = subprocess.run(
        [binary, "--bench", "--measurement-time", "2", "--warm-up-time", "1", "--noplot", PHYSICS],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    match = TIME_LINE.search(out)
    if match is None:
        raise RuntimeError(f"no criterion time line in the output of {binary}:\n{out}")
    return float(match.group(1)) * UNITS[match.group(2)]


def bench_env_rows(site: str, min_time: float) -> dict[str, float]:
    """``srl-gym bench env`` with ``site`` first on the path: ``{row name: value}``."""
    env = dict(os.environ)
    if site != "-":
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(Path(site).resolve()), env.get("PYTHONPATH")]))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "env.json"
        command = ["bench", "env", "--min-time", str(min_time), "--json", str(out)]
        subprocess.run(
            [sys.executable, "-m", "srl_gym.cli", *command],
            env=env,
            check=True,
            capture_output=True,
        )
        rows = json.loads(out.read_text())["rows"]
    return {r["name"]: r["value"] for r in rows if r["value"] is not None}


def compare(samples: dict[str, list[dict[str, float]]]) -> list[dict[str, Any]]:
    """Per row: both medians and new / base."""
    names = [n for n in samples["base"][0] if all(n in s for side in samples.values() for s in side)]
    rows = []
    for name in names:
        base = statistics.median(s[name] for s in samples["base"])
        new = statistics.median(s[name] for s in samples["new"])
        rows.append({"name": name, "base": base, "new": new, "new/base": new / base if base else None})
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step", nargs=2, metavar=("BASE", "NEW"), help="two step-bench binaries")
    parser.add_argument(
        "--site", nargs=2, metavar=("BASE", "NEW"), help="two srl_gym package dirs ('-': installed)"
    )
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--min-time", type=float, default=0.3, help="bench env's window (s)")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    result: dict[str, Any] = {"repeats": args.repeats, "load_before": os.getloadavg()}
    for kind, pair in (("physics", args.step), ("bench_env", args.site)):
        if pair is None:
            continue
        samples: dict[str, list[dict[str, float]]] = {"base": [], "new": []}
        for k in range(args.repeats):
            # Alternate which build goes first, so a trend in the load hits both alike.
            order = [("base", pair[0]), ("new", pair[1])][:: 1 if k % 2 == 0 else -1]
            for side, what in order:
                sample = (
                    {"physics step (µs)": physics_us(what)}
                    if kind == "physics"
                    else bench_env_rows(what, args.min_time)
                )
                samples[side].append(sample)
            print(f"{kind}: repeat {k + 1}/{args.repeats} done, load {os.getloadavg()[0]:.1f}", flush=True)
        result[kind] = compare(samples)
        result[f"{kind}_samples"] = samples
        for row in result[kind]:
            ratio = row["new/base"]
            values = f"base {row['base']:>12.4g}  new {row['new']:>12.4g}  new/base {ratio:.3f}"
            print(f"  {row['name']:<48} {values}")
    result["load_after"] = os.getloadavg()
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
