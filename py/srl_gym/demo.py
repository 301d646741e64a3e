"""``srl-gym demo``: the expert solving ``srl_gym/Assembly-v0`` once, with metrics, plots and a video.

Writes into ``--out``: ``metrics.json`` (success, stage times, largest y–z tracing error, joint
tracking RMS, minimum human–robot distance, planning times), ``tracing.png`` (the study's Figure 11:
gripper vs carrying hand, y and z over time), ``joints.png`` (its Figure 12: desired vs actual joint
angles of the main arm), ``episode.mp4`` (software renderer) and ``still.png`` (a frame of it).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from . import _core
from .expert import ExpertPolicy

#: The demo's camera: closer than the default view, from the front right.
CAMERA = {"target": [-0.4, 0.0, 0.85], "distance": 3.1, "azimuth": -50.0, "elevation": 16.0, "fovy": 48.0}

STAGES = list(_core.STAGE_NAMES)


def run_demo(
    seed: int, out: Path, video: bool = True, fps: int = 25, width: int = 480, height: int = 480
) -> dict[str, Any]:
    """Runs one expert episode of Assembly-v0 and writes the artefacts; returns the metrics."""
    out.mkdir(parents=True, exist_ok=True)
    env = gym.make(
        "srl_gym/Assembly-v0",
        render_mode="rgb_array" if video else None,
        width=width,
        height=height,
        camera=CAMERA,
    )
    base = env.unwrapped
    layout = base.observation_layout
    policy = ExpertPolicy(env, seed=seed)
    obs, info = env.reset(seed=seed)
    policy.reset()
    every = max(1, round(1.0 / (fps * base.dt)))
    frames = []
    log: dict[str, list] = {k: [] for k in ("t", "stage", "tool", "hand", "q", "target", "track", "hd")}
    t0 = time.perf_counter()
    step = 0
    done = False
    while not done:
        action, _ = policy.predict(obs)
        target = policy.experts[0].targets[0].copy()
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        step += 1
        hands = obs[slice(*layout["avatar/hand_pos"])].reshape(2, 3)
        flags = obs[slice(*layout["grasp/flags"])]
        carrying = 1 if (flags[1] > 0.5 and flags[0] < 0.5) else 0
        q_lim = obs[slice(*layout["main/q_limited"])]
        sc = obs[slice(*layout["main/q_sincos"])].reshape(4, 2)
        q = np.zeros(7)
        q[[0, 2, 4, 6]] = np.arctan2(sc[:, 0], sc[:, 1])
        q[[1, 3, 5]] = q_lim
        log["t"].append(step * base.dt)
        log["stage"].append(int(info["stage"]))
        log["tool"].append(obs[slice(*layout["main/tool_pos"])].tolist())
        log["hand"].append(hands[carrying].tolist())
        log["q"].append(q.tolist())
        log["target"].append(target.tolist())
        track = float(info["tracking_error_yz"])
        log["track"].append(track if track >= 0.0 else np.nan)  # -1.0: not tracing
        log["hd"].append(float(info["min_human_distance"]))
        if video and step % every == 0:
            frames.append(env.render())
    wall = time.perf_counter() - t0
    metrics = _metrics(base, info, log, policy, wall)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    _plots(out, log)
    if video and frames:
        _video(out, frames, fps)
    env.close()
    return metrics


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _metrics(base: Any, info: dict, log: dict, policy: ExpertPolicy, wall: float) -> dict[str, Any]:
    m = base.metrics or {}
    t = np.asarray(log["t"])
    stage = np.asarray(log["stage"])
    stage_times = {}
    for k, name in enumerate(STAGES, start=1):
        sel = t[stage == k]
        if sel.size:
            stage_times[name] = {
                "start_s": round(float(sel[0] - base.dt), 3),
                "end_s": round(float(sel[-1]), 3),
            }
    tracing = stage >= 3
    tracing &= stage <= 6
    err = np.asarray(log["track"])[tracing]
    err = err[np.isfinite(err)]
    q = np.asarray(log["q"])
    target = np.asarray(log["target"])
    dq = _wrap(target - q)
    plans = policy.experts[0].plans
    return {
        "success": bool(info.get("is_success", False)),
        "failure": info["failure"] or None,
        "simulated_time_s": round(float(t[-1]), 3),
        "wall_time_s": round(wall, 3),
        "steps": len(t),
        "stage_times": stage_times,
        "tracing_max_yz_error_m": float(err.max()) if err.size else None,
        "tracing_mean_yz_error_m": float(err.mean()) if err.size else None,
        "joint_tracking_rms_rad": [float(v) for v in np.sqrt((dq**2).mean(axis=0))],
        "min_human_distance_m": float(np.min(log["hd"])),
        "robot_human_contacts": int(m.get("contact_steps", 0)) if isinstance(m, dict) else None,
        "plans": plans,
        "planning_time_s_total": float(sum(p["time_s"] for p in plans)),
    }


def _plots(out: Path, log: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(log["t"])
    stage = np.asarray(log["stage"])
    sel = (stage >= 3) & (stage <= 6)
    tool = np.asarray(log["tool"])
    hand = np.asarray(log["hand"])
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for ax, k, name in zip(axes[:2], (1, 2), ("y", "z"), strict=True):
        ax.plot(t[sel], hand[sel, k], label=f"carrying hand {name}", lw=2)
        ax.plot(t[sel], tool[sel, k], "--", label=f"main gripper {name}", lw=1.5)
        ax.set_ylabel(f"{name} (m)")
        ax.legend(loc="best")
        ax.grid(alpha=0.3)
    err = np.asarray(log["track"])
    axes[2].plot(t[sel], 1000 * err[sel], color="tab:red")
    axes[2].set_ylabel("y–z error (mm)")
    axes[2].set_xlabel("time (s)")
    axes[2].grid(alpha=0.3)
    fig.suptitle("Hand tracing, stages 3–6 (cf. the study's Figure 11)")
    fig.tight_layout()
    fig.savefig(out / "tracing.png", dpi=110)
    plt.close(fig)

    q = np.asarray(log["q"])
    target = np.asarray(log["target"])
    target = q + _wrap(target - q)
    fig, axes = plt.subplots(7, 1, figsize=(8, 12), sharex=True)
    for j, ax in enumerate(axes):
        ax.plot(t, target[:, j], label="desired", lw=2)
        ax.plot(t, q[:, j], "--", label="actual", lw=1.2)
        ax.set_ylabel(f"J{j + 1} (rad)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Main arm: desired vs actual joint angles (cf. the study's Figure 12)")
    fig.tight_layout()
    fig.savefig(out / "joints.png", dpi=100)
    plt.close(fig)


def _video(out: Path, frames: list[np.ndarray], fps: int) -> None:
    import imageio.v3 as iio

    iio.imwrite(out / "still.png", frames[len(frames) * 2 // 3])
    try:
        iio.imwrite(out / "episode.mp4", np.stack(frames), fps=fps, codec="libx264", plugin="pyav")
    except Exception:  # pyav absent: imageio-ffmpeg
        import imageio

        with imageio.get_writer(
            out / "episode.mp4", fps=fps, codec="libx264", quality=7, macro_block_size=16
        ) as w:
            for f in frames:
                w.append_data(f)


def print_summary(metrics: dict[str, Any]) -> None:
    """Prints the demo's summary table."""
    rows = [
        ("success", metrics["success"]),
        ("simulated time", f"{metrics['simulated_time_s']:.1f} s"),
        ("wall time", f"{metrics['wall_time_s']:.2f} s"),
        (
            "largest y–z tracing error",
            f"{1000 * (metrics['tracing_max_yz_error_m'] or float('nan')):.1f} mm (study: 92 mm)",
        ),
        ("mean y–z tracing error", f"{1000 * (metrics['tracing_mean_yz_error_m'] or float('nan')):.1f} mm"),
        ("min human–robot distance", f"{1000 * metrics['min_human_distance_m']:.0f} mm"),
        ("robot–human contacts", metrics["robot_human_contacts"]),
        (
            "plans (time ms / nodes)",
            ", ".join(f"{1000 * p['time_s']:.1f}/{p['nodes']}" for p in metrics["plans"]),
        ),
    ]
    for name, s in metrics["stage_times"].items():
        rows.append((f"stage {name}", f"{s['start_s']:.2f} – {s['end_s']:.2f} s"))
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")
