"""Admittance against the position-controlled tracer (docs/compliance.md).

The expert runs the same seeds on each env id under ``compliance`` "none" and "admittance" (or the
fields of ``--compliance-json``), each without perturbation and under each of :data:`DISTURBANCES`.
Per episode: success, the failure, the main gripper's grasp force in the tracing stages (peak and RMS
of its magnitude, sampled once per env step) and the largest y-z tracing error. Writes
``OUT/<name>.json`` (every episode and the summaries) and ``OUT/<name>.png``.

    python benchmarks/compliance.py --episodes 50 --seed 1000
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import srl_gym  # noqa: F401  (registers the env ids)
from srl_gym.expert import ExpertPolicy

#: The disturbance settings (perturbation fields over "none"), each frequent enough that every episode
#: meets several: preset "harsh"'s tube pushes (20 N for 0.2 s) and hand jerks (0.15 rad, 0.2 s) at
#: 1/s, and short strong knocks on the tube (60 N for 0.03 s) at 2/s.
DISTURBANCES: dict[str, Any] = {
    "none": "none",
    "pushes": {"tube_impulse_rate": 1.0, "tube_impulse_force": 20.0, "tube_impulse_duration": 0.2},
    "jerks": {"hand_jerk_rate": 1.0, "hand_jerk_amplitude": 0.15, "hand_jerk_duration": 0.2},
    "knocks": {"tube_impulse_rate": 2.0, "tube_impulse_force": 60.0, "tube_impulse_duration": 0.03},
}
MAIN_GRIPPER = 2


def episode(env: gym.Env, policy: ExpertPolicy, seed: int) -> dict[str, Any]:
    """One expert episode: its outcome and the main grasp force and tracing error in stages 3-6."""
    obs, _ = env.reset(seed=seed)
    policy.reset()
    forces, errors, info = [], [], {}
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        done = terminated or truncated
        if info["tracking_error_yz"] >= 0.0:  # a tracing stage with the main gripper holding
            errors.append(info["tracking_error_yz"])
            forces.append(float(np.linalg.norm(info["grasp_forces"][MAIN_GRIPPER])))
    f = np.asarray(forces) if forces else np.zeros(1)
    return {
        "seed": seed,
        "success": bool(info["is_success"]),
        "failure": info["failure"],
        "peak_force": float(f.max()),
        "rms_force": float(np.sqrt(np.mean(f**2))),
        "max_tracking_error": float(max(errors, default=0.0)),
        "tracing_steps": len(errors),
    }


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Success rate, failures and the force and tracing-error statistics over episodes."""

    def stat(key: str) -> dict[str, float]:
        v = np.array([r[key] for r in rows])
        return {"mean": float(v.mean()), "median": float(np.median(v)), "max": float(v.max())}

    failures: dict[str, int] = {}
    for r in rows:
        if r["failure"]:
            failures[r["failure"]] = failures.get(r["failure"], 0) + 1
    return {
        "episodes": len(rows),
        "success_rate": float(np.mean([r["success"] for r in rows])),
        "failures": failures,
        "peak_force": stat("peak_force"),
        "rms_force": stat("rms_force"),
        "max_tracking_error": stat("max_tracking_error"),
    }


def run(env_ids: list[str], seeds: list[int], compliance: Any) -> list[dict[str, Any]]:
    """Every (env id, compliance, perturbation) cell on ``seeds``."""
    cells = []
    for env_id in env_ids:
        for comp_name, comp in (("none", "none"), ("admittance", compliance)):
            for pert_name, pert in DISTURBANCES.items():
                env = gym.make(env_id, compliance=comp, perturbation=pert)
                policy = ExpertPolicy(env.unwrapped, seed=0)
                t0 = time.perf_counter()
                rows = [episode(env, policy, s) for s in seeds]
                cell = {
                    "env": env_id,
                    "compliance": comp_name,
                    "perturbation": pert_name,
                    "summary": summary(rows),
                    "wall_s": time.perf_counter() - t0,
                    "episodes": rows,
                }
                env.close()
                s = cell["summary"]
                print(
                    f"{env_id:22s} {comp_name:10s} {pert_name:7s} success {s['success_rate']:.2f}  "
                    f"peak {s['peak_force']['median']:6.2f}/{s['peak_force']['max']:6.2f} N  "
                    f"rms {s['rms_force']['median']:5.2f} N  "
                    f"err {1000 * s['max_tracking_error']['median']:5.1f}/"
                    f"{1000 * s['max_tracking_error']['max']:5.1f} mm  {s['failures']}",
                    flush=True,
                )
                cells.append(cell)
    return cells


def plot(cells: list[dict[str, Any]], path: Path) -> None:
    """Peak grasp force per episode (box plots) and success per cell."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = sorted({c["env"] for c in cells}, key=[c["env"] for c in cells].index)
    fig, axes = plt.subplots(1, len(envs), figsize=(7.5 * len(envs), 4.6), squeeze=False)
    for ax, env_id in zip(axes[0], envs, strict=True):
        mine = [c for c in cells if c["env"] == env_id]
        data = [[r["peak_force"] for r in c["episodes"]] for c in mine]
        labels = [
            f"{c['perturbation']}\n{c['compliance'][:5]}\n{c['summary']['success_rate']:.2f}" for c in mine
        ]
        box = ax.boxplot(data, tick_labels=labels, patch_artist=True)
        for patch, c in zip(box["boxes"], mine, strict=True):
            patch.set_facecolor("#9ecae1" if c["compliance"] == "none" else "#fdae6b")
        ax.set_title(env_id)
        ax.set_ylabel("peak main grasp force, stages 3-6 (N)")
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1000, help="first seed (seeds seed .. seed + episodes - 1)")
    ap.add_argument("--envs", default="srl_gym/Trace-v0,srl_gym/Assembly-v0")
    ap.add_argument("--compliance-json", help="admittance fields as a JSON object (default: the preset)")
    ap.add_argument("--out", default="results/compliance")
    ap.add_argument("--name", default="compliance")
    args = ap.parse_args()
    compliance = json.loads(args.compliance_json) if args.compliance_json else "admittance"
    seeds = list(range(args.seed, args.seed + args.episodes))
    cells = run(args.envs.split(","), seeds, compliance)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = gym.make(args.envs.split(",")[0], compliance=compliance)
    report = {
        "seeds": [seeds[0], seeds[-1]],
        "compliance": env.unwrapped.config["compliance"],
        "disturbances": DISTURBANCES,
        "force_sampling": "once per env step (20 ms), magnitude of info['grasp_forces'][2]",
        "cells": cells,
    }
    env.close()
    (out / f"{args.name}.json").write_text(json.dumps(report, indent=1))
    plot(cells, out / f"{args.name}.png")


if __name__ == "__main__":
    main()
