"""Comparison table (markdown) from evaluation JSONs: the expert vs the imitation learners, PPO, SAC and
random actions per env id, with each env's target verdict.

    python baselines/results.py --results baselines/results --out baselines/results/table.md

Reads every ``eval_*.json`` written by :mod:`evaluate` (and the ``train_<run>.json`` beside
``eval_<run>.json``: training wall time and samples). Learned policies are grouped by (env, label):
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

#: Row order inside an env: the expert, the imitation learners, PPO / SAC, then the reference policies.
ORDER = [
    "expert",
    "teacher",
    "bc",
    "dagger",
    "bc-ppo",
    "ppo",
    "ppo-shaped",
    "ppo-ee",
    "sac",
    "sac-shaped",
    "stage-gated",
    "chain",
    "random",
    "zero",
]
ENV_ORDER = ["Reach", "Trace", "Secure", "Assembly"]
REFERENCE = ("expert", "teacher", "random", "zero")

#: The issue's targets for the best learned policy per env: (success rate, worst y–z error in m or None).
TARGETS = {"Reach": (0.95, None), "Trace": (0.95, 0.020), "Secure": (0.95, None), "Assembly": (0.90, 0.020)}
#: Largest share of evaluation episodes with a robot–human contact that a target allows.
CONTACT_SHARE = 0.01


def load(results: Path) -> list[dict]:
    """Every ``eval_*.json`` under ``results``, each with ``train`` (its ``train_<run>.json``, if any)."""
    evals = []
    for p in sorted(results.glob("eval_*.json")):
        e = json.loads(p.read_text())
        train = results / ("train_" + p.name.removeprefix("eval_"))
        e["train"] = json.loads(train.read_text()) if train.exists() else None
        evals.append(e)
    return evals


def pm(values: list[float], fmt: str, scale: float = 1.0) -> str:
    v = np.asarray(values, float) * scale
    if len(v) == 1:
        return format(v[0], fmt)
    return f"{format(v.mean(), fmt)} ± {format(v.std(), fmt)}"


def _env(env_id: str) -> str:
    return env_id.split("/")[-1].split("-")[0]


def _order(label: str) -> int:
    """Position of a label (``dagger-ee`` sorts with ``dagger``)."""
    for i, name in enumerate(ORDER):
        if label == name:
            return i
    for i, name in enumerate(ORDER):
        if label.startswith(name + "-"):
            return i
    return len(ORDER)


def control_mode(summary: dict) -> str:
    """The control mode an evaluation ran in (older JSONs name it only in ``env_kwargs``, if at all)."""
    return summary.get("control_mode") or (summary.get("env_kwargs") or {}).get("control_mode", "joint_delta")


def contact_episodes(e: dict) -> int:
    """Evaluation episodes with at least one robot–human contact step."""
    return sum(1 for r in e["episodes"] if r["robot_human_contacts"] > 0)


def meets_target(e: dict) -> bool | None:
    """Whether one evaluation meets its env's target (``None``: the env has none)."""
    s = e["summary"]
    if _env(s["env"]) not in TARGETS:
        return None
    success, worst = TARGETS[_env(s["env"])]
    tracing_ok = worst is None or (
        s["max_tracking_error_yz_m"] is not None and s["max_tracking_error_yz_m"] <= worst
    )
    contacts_ok = contact_episodes(e) <= CONTACT_SHARE * s["episodes"]
    return s["success_rate"] >= success and tracing_ok and contacts_ok


def table(evals: list[dict]) -> str:
    """The markdown comparison table, one row per (env, label), and the per-env target verdicts."""
    groups: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    for e in evals:
        s = e["summary"]
        groups[(s["env"], s.get("label") or s["policy"], control_mode(s))].append(e)

    def key(k: tuple[str, str, str]) -> tuple[int, int, str, str]:
        env = _env(k[0])
        return (ENV_ORDER.index(env) if env in ENV_ORDER else 99, _order(k[1]), k[1], k[2])

    lines = [
        "| env | policy | control | seeds | episodes | success (%) | return | length (steps) | "
        "y–z error, worst / median (mm) | episodes with contact | furthest stage, max / median | "
        "inference (ms/step) | training wall (min) | training samples | target | failures |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k in sorted(groups, key=key):
        env, label, mode = k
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
        contacts = sum(contact_episodes(e) for e in es)
        if all("furthest_stage_max" in s for s in ss):
            median_stage = pm([s["furthest_stage_median"] for s in ss], "g")
            stage = f"{max(s['furthest_stage_max'] for s in ss)} / {median_stage}"
            think = pm([s["inference_ms_per_step_median"] for s in ss], ".3f")
        else:
            stage = think = "n/a"  # evaluated before these were recorded
        learned = label not in REFERENCE
        seeds = ", ".join(str(s["train_seed"]) for s in ss) if learned else "–"
        trains = [e["train"] for e in es if e.get("train")]
        if learned and len(trains) == n_seeds:
            wall = pm([t["wall_s"] / 60 for t in trains], ".1f")
            samples = pm([t.get("samples", t.get("timesteps", 0)) / 1e3 for t in trains], ".0f") + " k"
        else:
            wall = samples = "–"
        verdicts = [meets_target(e) for e in es]
        if not learned or verdicts[0] is None:
            target = "–"
        else:
            target = "met" if all(verdicts) else "missed"
        cells = [env, label, mode, seeds, episodes, succ, ret, length, track, contacts, stage, think, wall]
        fails: dict[str, int] = defaultdict(int)
        for s in ss:
            for f, n in (s.get("failures") or {}).items():
                fails[f] += n
        failures = ", ".join(f"{f} {n}" for f, n in sorted(fails.items(), key=lambda x: -x[1])) or "–"
        lines.append("| " + " | ".join(str(c) for c in [*cells, samples, target, failures]) + " |")
    lines.append("")
    for env in ENV_ORDER:
        learned = [
            e
            for e in evals
            if _env(e["summary"]["env"]) == env and e["summary"].get("label") not in REFERENCE
        ]
        learned = [e for e in learned if e["summary"].get("label")]
        success, worst = TARGETS[env]
        goal = f"≥ {100 * success:.0f} %" + (f", worst y–z ≤ {1000 * worst:.0f} mm" if worst else "")
        if not learned:
            lines.append(f"- {env}-v0 target ({goal}): **missed**; no learned policy evaluated.")
            continue
        best = max(
            learned,
            # success first, then how far it got, then the tracing error
            key=lambda e: (
                e["summary"]["success_rate"],
                e["summary"].get("furthest_stage_median", 0),
                -(e["summary"]["max_tracking_error_yz_m"] or 0),
            ),
        )
        s = best["summary"]
        verdict = "**met**" if meets_target(best) else "**missed**"
        lines.append(
            f"- {env}-v0 target ({goal}, contacts in ≤ {100 * CONTACT_SHARE:.0f} % of episodes): {verdict}; "
            f"best learned: {s['label']} ({control_mode(s)}, train seed {s['train_seed']}), "
            f"{100 * s['success_rate']:.0f} %."
        )
    return "\n".join(lines) + "\n"


NOTES = """
Success rate, return and episode length: mean over each evaluation's episodes; for learned policies
mean ± std over training seeds of those per-seed means (one seed: the single value; return of a single
evaluation: mean ± std over its episodes). y–z error: the largest gripper–hand y–z tracing error over all
evaluated episodes of one evaluation / the median over its episodes of each episode's largest error, only
for envs with a tracing stage (Reach-v0 and Secure-v0 have none; a policy that never traces shows "–"); an
episode that fails early has a short, not comparable, tracing history. Episodes with contact: evaluation
episodes with at least one robot–human contact step. Furthest stage: the largest stage (1…8) any episode
reached / the median over episodes of each one's furthest stage. Inference: median over episodes of the
policy's own time per step (the env's step excluded). Training wall time and samples (env steps; for
BC / DAgger the expert-labelled steps) from the run's `train_<run>.json`, one training process at a time on
the shared 2-core machine. Target: the issue's bar for the env (success, worst y–z error, contacts in ≤ 1 %
of episodes), per row. Failures: termination reasons summed over all evaluated episodes. Evaluation seeds
from 10000 (disjoint from training seeds 0… and from the imitation runs' validation seeds 5000…);
deterministic policies; "n/a": evaluated before the column was recorded. Rows of 20 episodes are the first
PPO/SAC runs (seeds 10000–10019); the imitation rows are 100 episodes (10000–10099).
"""


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--results", default="baselines/results")
    p.add_argument("--out", default="baselines/results/table.md")
    p.add_argument(
        "--readme",
        action="append",
        default=[],
        help="also put the table between <!-- table:start --> and <!-- table:end --> here (repeatable)",
    )
    a = p.parse_args(argv)
    md = table(load(Path(a.results))) + NOTES
    Path(a.out).write_text(md)
    for name in a.readme:
        readme = Path(name)
        text = readme.read_text()
        start, end = "<!-- table:start -->", "<!-- table:end -->"
        i, j = text.index(start) + len(start), text.index(end)
        readme.write_text(text[:i] + "\n" + md + text[j:])
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
