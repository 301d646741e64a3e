"""Comparison table (markdown) from evaluation JSONs: expert vs PPO vs SAC vs random per env id.

    python baselines/results.py --results baselines/results --out baselines/results/table.md

Reads every ``eval_*.json`` written by :mod:`evaluate`. Learned policies are grouped by (env, label):
each training seed is one sample; the table shows mean ± std over seeds of the per-seed values
(success rate, mean return, mean episode length; contacts as the total). Expert / random are one
evaluation each (std over episodes is given for the return instead).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ORDER = {"expert": 0, "ppo": 1, "ppo-shaped": 2, "sac": 3, "random": 4, "zero": 5}
ENV_ORDER = ["Reach", "Trace", "Secure", "Assembly"]


def load(results: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(results.glob("eval_*.json"))]


def pm(values: list[float], fmt: str, scale: float = 1.0) -> str:
    v = np.asarray(values, float) * scale
    if len(v) == 1:
        return format(v[0], fmt)
    return f"{format(v.mean(), fmt)} ± {format(v.std(), fmt)}"


def table(evals: list[dict]) -> str:
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for e in evals:
        s = e["summary"]
        groups[(s["env"], s.get("label") or s["policy"])].append(e)

    def key(k: tuple[str, str]) -> tuple[int, int]:
        env = k[0].split("/")[-1].split("-")[0]
        return (ENV_ORDER.index(env) if env in ENV_ORDER else 99, ORDER.get(k[1], 9))

    lines = [
        "| env | policy | seeds | episodes | success rate (%) | return | episode length (steps) | "
        "y–z error, largest / median (mm) | robot–human contacts | failures |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k in sorted(groups, key=key):
        env, label = k
        es = groups[k]
        ss = [e["summary"] for e in es]
        n_seeds = len(ss)
        episodes = sum(s["episodes"] for s in ss)
        succ = pm([s["success_rate"] for s in ss], ".0f", 100)
        if n_seeds == 1:
            ret = f"{ss[0]['return_mean']:.1f} ± {ss[0]['return_std']:.1f}"
        else:
            ret = pm([s["return_mean"] for s in ss], ".1f")
        length = pm([s["length_mean"] for s in ss], ".0f")
        tr = [s["max_tracking_error_yz_m"] for s in ss]
        med = [s["median_max_tracking_error_yz_m"] for s in ss]
        tracing_env = not env.endswith(("Reach-v0", "Secure-v0"))
        if tracing_env and all(t is not None and t > 0 for t in tr):
            track = f"{pm(tr, '.1f', 1000)} / {pm(med, '.1f', 1000)}"
        else:
            track = "–"
        fails: dict[str, int] = defaultdict(int)
        for s in ss:
            for f, n in (s.get("failures") or {}).items():
                fails[f] += n
        failures = ", ".join(f"{f} {n}" for f, n in sorted(fails.items(), key=lambda x: -x[1])) or "–"
        contacts = sum(s["robot_human_contacts"] for s in ss)
        learned = label not in ("expert", "random", "zero")
        seeds = ", ".join(str(s["train_seed"]) for s in ss) if learned else "–"
        cells = [env, label, seeds, episodes, succ, ret, length, track, contacts, failures]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


NOTES = """
Success rate, return and episode length: mean over each evaluation's episodes; for learned policies
mean ± std over training seeds of those per-seed means (one seed: the single value; return of a single
evaluation: mean ± std over its episodes). Largest y–z error: the largest gripper–hand y–z tracing error
over all evaluated episodes of one evaluation / the median over its episodes of each episode's largest
error (each: mean ± std over seeds), only for envs with a tracing stage (Reach-v0 and Secure-v0 have none,
and a policy that never reaches one shows "–"); an episode that fails early has a short, not comparable,
tracing history. Failures: termination reasons summed over all evaluated episodes (the rest succeeded
or ran to the time limit). Contacts: total robot–human contact steps over all evaluated episodes.
Evaluation seeds 10000–10019, deterministic policies, `control_mode="joint_delta"`.
"""


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--results", default="baselines/results")
    p.add_argument("--out", default="baselines/results/table.md")
    p.add_argument(
        "--readme",
        default=None,
        help="also put the table between <!-- table:start --> and <!-- table:end --> here",
    )
    a = p.parse_args(argv)
    md = table(load(Path(a.results))) + NOTES
    Path(a.out).write_text(md)
    if a.readme:
        readme = Path(a.readme)
        text = readme.read_text()
        start, end = "<!-- table:start -->", "<!-- table:end -->"
        i, j = text.index(start) + len(start), text.index(end)
        readme.write_text(text[:i] + "\n" + md + text[j:])
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
