"""``srl-gym bench planners``: the study's Table 2 on this project's benchmark scene.

The scene (env-core ``expert::benchmark``): the study's grasp query for both arms at once, the
worker squatting, the study's keep-out box, the tube on the floor and a ball blocking the straight
line of each arm; both arms planned together (14-D) from the folded pose to pre-grasp poses.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from .. import _core

STUDY = {
    "hybrid_rrt": {"mean_time_s": 20.22, "nodes": "220/200", "success": 39.1},
    "rrt_connect": {"mean_time_s": 9.57, "nodes": "133/143", "success": 100.0},
    "gd_rrt_connect": {"mean_time_s": 5.95, "nodes": "95/93", "success": 100.0},
}
NAMES = {
    "hybrid_rrt": "Hybrid RRT",
    "rrt_connect": "RRT-Connect",
    "gd_rrt_connect": "goal-directional RRT-Connect",
}


def run(runs: int, max_iterations: int = 2000) -> dict[str, Any]:
    """Runs every method ``runs`` times (seeds 0..runs-1)."""
    out: dict[str, Any] = {"runs": runs, "max_iterations": max_iterations, "methods": {}}
    for method in STUDY:
        rows, start, goal, obstacles = _core.planner_benchmark(runs, method, max_iterations)
        ok = [r for r in rows if r["success"]]
        times = np.array([r["time_s"] for r in rows])
        search = np.array([r["search_time_s"] for r in rows])
        out["methods"][method] = {
            "success_pct": 100.0 * len(ok) / runs,
            "mean_time_s": float(times.mean()),
            "median_time_s": float(np.median(times)),
            "median_search_time_s": float(np.median(search)),
            "mean_nodes_main": float(np.mean([r["nodes_main"] for r in ok])) if ok else None,
            "mean_nodes_secondary": float(np.mean([r["nodes_secondary"] for r in ok])) if ok else None,
            "mean_iterations": float(np.mean([r["iterations"] for r in rows])),
        }
        out["start"], out["goal"], out["obstacles"] = start.tolist(), goal.tolist(), json.loads(obstacles)
    return out


def print_table(result: dict[str, Any]) -> None:
    """Prints the table next to the study's numbers."""
    head = (
        f"{'method':<30} {'success':>8} {'mean time':>10} {'median time':>12} {'search (median)':>16} "
        f"{'nodes main/sec':>15} | {'study: time':>11} {'nodes':>8} {'success':>8}"
    )
    print(head)
    print("-" * len(head))
    for m, r in result["methods"].items():
        s = STUDY[m]
        nodes = (
            f"{r['mean_nodes_main']:.0f}/{r['mean_nodes_secondary']:.0f}"
            if r["mean_nodes_main"] is not None
            else "-"
        )
        print(
            f"{NAMES[m]:<30} {r['success_pct']:>7.0f}% {1000 * r['mean_time_s']:>8.2f}ms "
            f"{1000 * r['median_time_s']:>10.2f}ms {1000 * r['median_search_time_s']:>14.2f}ms {nodes:>15} | "
            f"{s['mean_time_s']:>10.2f}s {s['nodes']:>8} {s['success']:>7.1f}%"
        )
    print(f"({result['runs']} seeded runs per method, success within {result['max_iterations']} iterations)")
