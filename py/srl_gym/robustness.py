"""``srl-gym robustness``: one perturbation at a time over a grid of levels (docs/perturbations.md).

Each *family* of perturbation fields (encoders, the tracked worker, delays, disturbances, model
mismatch) is switched on alone at ``level`` × its ``"mild"`` value (counts such as latencies are
rounded), every other field zero; level 0 is the unperturbed env, level 1 the family's share of
``"mild"``. Single fields can be swept over explicit values as well (``--field NAME=V1,V2,...``, over
a preset, ``--over``), which is how a field that is off in every preset, such as
``tube_length_spread``, is measured. The presets ``"none"``, ``"mild"`` and ``"harsh"`` are measured
as well. For each point:
success rate, worst (largest over the episodes) and median y–z tracing error, and the failure counts
by ``info["failure"]``. Writes JSON and a PNG (success rate and worst tracing error vs level).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from . import _core, evaluate


def preset(name: str) -> dict[str, Any]:
    """The fields of a perturbation preset, as the Rust core defines them."""
    config = _core.Env("reach", json.dumps({"perturbation": name})).config_json
    return dict(json.loads(config)["perturbation"])


#: Fields that are counts (rounded when scaled).
COUNTS = ("mocap_latency_steps", "action_latency_steps", "control_delay_substeps")

#: Fields that are shapes, not strengths: kept at their mild value whenever the family is on.
SHAPES = ("tube_impulse_duration", "hand_jerk_duration")

#: The families swept one at a time, each a set of fields.
FAMILIES: dict[str, tuple[str, ...]] = {
    "encoders": ("encoder_angle_noise", "encoder_velocity_noise"),
    "mocap": ("hand_position_noise", "hand_velocity_noise", "mocap_latency_steps", "mocap_dropout"),
    "delays": ("action_latency_steps", "control_delay_substeps"),
    "disturbances": (
        "tube_impulse_rate",
        "tube_impulse_force",
        "tube_impulse_duration",
        "hand_jerk_rate",
        "hand_jerk_amplitude",
        "hand_jerk_duration",
    ),
    "mismatch": (
        "tube_mass_spread",
        "gripper_payload",
        "joint_friction",
        "armature_spread",
        "pid_gain_spread",
    ),
}

#: Default levels (multiples of the mild values).
LEVELS = (0.0, 1.0, 2.0, 4.0)


def family_fields(family: str, level: float) -> dict[str, Any]:
    """The perturbation fields of ``family`` at ``level`` × mild (over preset ``"none"``)."""
    if family not in FAMILIES:
        raise ValueError(f"unknown perturbation family {family!r}; allowed: {', '.join(FAMILIES)}")
    if not level >= 0.0:
        raise ValueError(f"a level must be >= 0, got {level!r}")
    out: dict[str, Any] = {"preset": "none"}
    if level == 0.0:
        return out
    mild = preset("mild")
    for name in FAMILIES[family]:
        if name in SHAPES:
            out[name] = mild[name]
        elif name in COUNTS:
            out[name] = max(1, round(mild[name] * level))
        else:
            out[name] = mild[name] * level
    return out


def field_values(spec: str) -> tuple[str, tuple[float, ...]]:
    """``"NAME=V1,V2,..."`` as ``(NAME, values)``; the name must be a perturbation field, the values
    numbers (whole numbers for the counts)."""
    name, sep, values = spec.partition("=")
    known = preset("none")
    if not sep or not values:
        raise ValueError(f"a field sweep is NAME=V1,V2,..., got {spec!r}")
    if name not in known:
        raise ValueError(f"unknown perturbation field {name!r}; allowed: {', '.join(known)}")
    try:
        parsed = tuple(float(v) for v in values.split(","))
    except ValueError:
        raise ValueError(f"the values of {name} must be numbers, got {values!r}") from None
    if name in COUNTS and any(v != int(v) for v in parsed):
        raise ValueError(f"{name} is a count: whole numbers only, got {values!r}")
    return name, parsed


def field_point(name: str, value: float, over: str) -> dict[str, Any]:
    """The perturbation of one field sweep point: preset ``over`` with ``name`` set to ``value``."""
    return {"preset": over, name: int(value) if name in COUNTS else value}


def _point(policy: str, env_id: str, episodes: int, seed: int, perturbation: Any) -> dict[str, Any]:
    s = evaluate.evaluate(policy, env_id, episodes, seed, perturbation=perturbation)["summary"]
    keep = ("success_rate", "max_tracking_error_yz_m", "median_max_tracking_error_yz_m", "failures")
    # Episodes that neither succeeded nor failed ran into the time limit.
    timed_out = episodes - round(s["success_rate"] * episodes) - sum(s["failures"].values())
    return {k: s[k] for k in keep} | {
        "episodes": episodes,
        "timed_out": timed_out,
        "perturbation": perturbation,
    }


def robustness(
    env_id: str,
    policy: str,
    levels: tuple[float, ...] = LEVELS,
    families: tuple[str, ...] = tuple(FAMILIES),
    episodes: int = 100,
    seed: int = 10_000,
    presets: tuple[str, ...] = ("none", "mild", "harsh"),
    progress: bool = True,
    fields: tuple[str, ...] = (),
    over: str = "none",
) -> dict[str, Any]:
    """The sweep: ``{"presets": {name: point}, "families": {family: [point per level]}, "fields":
    {field: {"over": preset, "rows": [point per value]}}}``; every point on the same seeds
    ``seed .. seed + episodes − 1``. ``fields`` are ``"NAME=V1,V2,..."`` sweeps over preset ``over``."""
    for f in families:
        family_fields(f, 1.0)  # checks the names before any episode runs
    sweeps = [field_values(spec) for spec in fields]
    preset(over)  # an unknown preset raises here, before any episode runs
    out: dict[str, Any] = {"env": env_id, "policy": policy, "seed": seed, "levels": list(levels)}
    out["presets"] = {}
    for name in presets:
        out["presets"][name] = _point(policy, env_id, episodes, seed, name)
        if progress:
            print(f"{name:>14}: {_line(out['presets'][name])}", flush=True)
    out["families"] = {}
    baseline = out["presets"].get("none")
    for family in families:
        rows = []
        for level in levels:
            if level == 0.0 and baseline is not None:
                point = dict(baseline)
            else:
                point = _point(policy, env_id, episodes, seed, family_fields(family, level))
            rows.append(point | {"level": level})
            if progress:
                print(f"{family:>14} × {level:g}: {_line(point)}", flush=True)
        out["families"][family] = rows
    out["fields"] = {}
    for name, values in sweeps:
        rows = []
        for value in values:
            point = _point(policy, env_id, episodes, seed, field_point(name, value, over))
            rows.append(point | {"value": value})
            if progress:
                print(f"{name:>14} = {value:g} over {over}: {_line(point)}", flush=True)
        out["fields"][name] = {"over": over, "rows": rows}
    return out


def _line(point: dict[str, Any]) -> str:
    worst = point["max_tracking_error_yz_m"]
    worst_mm = "—" if worst is None else f"{1000 * worst:.1f} mm"
    return (
        f"success {100 * point['success_rate']:.0f} %, worst tracing {worst_mm}, failures {point['failures']}"
    )


def plot(result: dict[str, Any], path: str | Path) -> None:
    """Success rate, and the worst and median episode's largest tracing error, vs level, one colour per
    family (Matplotlib, Agg); a second row of the same against the value of each swept field."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fields = result.get("fields", {})
    # One row of axes per group: (series by label, x-axis label, the rows' x key).
    levels = (result["families"], "level (× the mild preset's value)", "level")
    groups = [levels] if result["families"] or not fields else []
    for name, sweep in fields.items():
        groups.append(({name: sweep["rows"]}, f"{name} (over {sweep['over']!r})", "value"))
    fig, axes = plt.subplots(len(groups), 2, figsize=(10, 4 * len(groups)), squeeze=False)
    traced = False
    for (series, xlabel, xkey), (ax_s, ax_e) in zip(groups, axes, strict=True):
        for label, rows in series.items():
            x = [r[xkey] for r in rows]
            ax_s.plot(x, [100 * r["success_rate"] for r in rows], "o-", label=label)
            color = ax_s.lines[-1].get_color()
            for key, style in (("max_tracking_error_yz_m", "o-"), ("median_max_tracking_error_yz_m", "s--")):
                mm = [1000 * r[key] if r[key] is not None else float("nan") for r in rows]
                traced |= any(r[key] is not None for r in rows)
                ax_e.plot(x, mm, style, color=color, label=label if style == "o-" else None)
        ax_s.set(xlabel=xlabel, ylabel="success rate (%)", ylim=(-5, 105))
        ax_e.set(
            xlabel=xlabel,
            ylabel="largest y–z tracing error (mm)",
            title="worst (circles) and median (squares) episode",
        )
        if series:
            ax_s.legend(fontsize=8)
    for _, ax_e in axes:
        if traced:
            ax_e.axhline(20, color="grey", ls=":", lw=1)
        else:
            ax_e.text(0.5, 0.5, "no tracing stages in this task", ha="center", transform=ax_e.transAxes)
    points = [*result["presets"].values()] + [r for rows in result["families"].values() for r in rows]
    points += [r for sweep in fields.values() for r in sweep["rows"]]
    title = f"{result['policy']} on {result['env']}"
    fig.suptitle(title + (f", {points[0]['episodes']} seeds per point" if points else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args: Any) -> int:
    """``srl-gym robustness``: the sweep, its table, JSON and plot."""
    levels = tuple(float(v) for v in args.levels.split(","))
    if args.families is None:
        families = () if args.field else tuple(FAMILIES)
    else:
        families = tuple(f for f in args.families.split(",") if f)
    result = robustness(
        args.env,
        args.policy,
        levels,
        families,
        args.episodes,
        args.seed,
        fields=tuple(args.field or ()),
        over=args.over,
    )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.with_suffix(".json"), "w") as f:
        json.dump(result, f, indent=2, allow_nan=False)
    plot(result, out.with_suffix(".png"))
    print(f"wrote {out.with_suffix('.json')} and {out.with_suffix('.png')}")
    return 0
