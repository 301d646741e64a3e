"""Dual-arm motion planning: the study's three planners on the SRL scene.

Both arms are planned together in 14-D (main arm J1..J7, then secondary arm J1..J7), each a moving
obstacle for the other, around the worker (standing or squatting), the backpack, the floor and the
obstacles you give, all in the world frame of the scene (x forward, y left, z up, metres).
Every edge is collision-checked at 0.01 rad with a 0.02 m safety margin; the returned path is
shortcut, smoothed with Bézier blends and re-checked.

Obstacles are dicts::

    {"type": "box", "center": [x, y, z], "half_extents": [hx, hy, hz]}
    {"type": "sphere", "center": [x, y, z], "radius": r}
    {"type": "capsule", "a": [x, y, z], "b": [x, y, z], "radius": r}
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core

METHODS = ("gd_rrt_connect", "rrt_connect", "hybrid_rrt")
AVATARS = _core.AVATAR_POSES
_OBSTACLE_KEYS = {
    "box": {"center", "half_extents"},
    "sphere": {"center", "radius"},
    "capsule": {"a", "b", "radius"},
}


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :func:`plan`."""

    success: bool
    path: np.ndarray  # (k, 14) smoothed, collision-checked waypoints (empty on failure)
    iterations: int
    nodes_main: int  # path length in nodes of the main arm (raw tree path)
    nodes_secondary: int
    tree_nodes: int
    time_s: float  # search + shortcutting + smoothing
    search_time_s: float
    failure: str | None


def _obstacles_json(obstacles: Sequence[dict[str, Any]] | None) -> str:
    out = []
    for i, o in enumerate(obstacles or []):
        if not isinstance(o, dict) or o.get("type") not in _OBSTACLE_KEYS:
            raise ValueError(
                f"obstacles[{i}] must be a dict with 'type' in {sorted(_OBSTACLE_KEYS)}, got {o!r}"
            )
        keys = set(o) - {"type"}
        want = _OBSTACLE_KEYS[o["type"]]
        if keys != want:
            raise ValueError(f"obstacles[{i}] ({o['type']}) needs keys {sorted(want)}, got {sorted(keys)}")
        item: dict[str, Any] = {"type": o["type"]}
        for k in want:
            item[k] = (
                float(o[k]) if k == "radius" else [float(v) for v in np.asarray(o[k], dtype=float).reshape(3)]
            )
        out.append(item)
    return json.dumps(out)


def _check(name: str, value: str, allowed: Sequence[str]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")


def plan(
    start: Sequence[float],
    goal: Sequence[float],
    obstacles: Sequence[dict[str, Any]] | None = None,
    method: str = "gd_rrt_connect",
    seed: int = 0,
    max_iterations: int = 2000,
    step_size: float = 0.04,
    avatar: str = "standing",
) -> PlanResult:
    """Plans both arms from ``start`` (14,) to ``goal`` (14,); see the module docs."""
    _check("method", method, METHODS)
    _check("avatar", avatar, AVATARS)
    r = _core.plan(
        start,
        goal,
        _obstacles_json(obstacles),
        method,
        int(seed),
        int(max_iterations),
        float(step_size),
        avatar,
    )
    return PlanResult(**r)


def is_valid(
    q: Sequence[float], obstacles: Sequence[dict[str, Any]] | None = None, avatar: str = "standing"
) -> bool:
    """The planner's own validity check of a dual-arm configuration ``q`` (14,), limits included."""
    _check("avatar", avatar, AVATARS)
    return bool(_core.is_valid(q, _obstacles_json(obstacles), avatar))
