"""``srl-gym evaluate``: N seeded episodes of a policy (``expert``, ``random``, ``zero``,
``teacher:NAME`` (a scripted teacher of :mod:`srl_gym.teachers`), a saved SB3 model or a stage-gated
composite manifest, :mod:`srl_gym.stage_gated`) on an env id; success
rate, return, largest y–z tracing error, robot–human contacts, episode length, wall time per episode,
the furthest stage reached and the policy's inference time per step. ``perturbation`` (a preset name
or a dict of fields over one, docs/perturbations.md) perturbs the env; :func:`perturbation_arg`
builds it from the command line."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from ._core import ACTION_SIZE
from .expert import ExpertPolicy


def _policy(
    name: str, env: gym.Env, seed: int
) -> tuple[Callable[[np.ndarray], np.ndarray], Callable[[], None]]:
    if name == "expert":
        p = ExpertPolicy(env, seed=seed)
        return (lambda o: p.predict(o)[0]), p.reset
    if name == "random":
        rng = np.random.default_rng(seed)
        return (lambda o: rng.uniform(-1, 1, ACTION_SIZE).astype(np.float32)), (lambda: None)
    if name == "zero":
        return (lambda o: np.zeros(ACTION_SIZE, np.float32)), (lambda: None)
    if name.startswith("teacher:"):
        from .teachers import make_teacher

        t = make_teacher(name.removeprefix("teacher:"), env)
        return (lambda o: t.predict(o)[0]), t.reset
    if name.endswith(".json"):  # a stage-gated composite of model zips (srl_gym.stage_gated)
        from .stage_gated import StageGatedPolicy

        model: Any = StageGatedPolicy.load(name, env)
    else:
        model = load_model(name)
    return (lambda o: model.predict(o, deterministic=True)[0]), (lambda: None)


def _algorithm_named_in(path: str) -> Any:
    """The SB3 algorithm class a model zip was saved from, found from its policy class's module
    (``stable_baselines3.td3.policies`` → ``stable_baselines3.TD3``, likewise ``sb3_contrib``)."""
    import importlib
    import zipfile

    with zipfile.ZipFile(path) as z:
        module = json.loads(z.read("data"))["policy_class"]["__module__"]
    package = module.removesuffix(".policies")
    algo = package.rsplit(".", 1)[-1]
    mod = importlib.import_module(package)
    return next(getattr(mod, n) for n in dir(mod) if n.lower() == algo and hasattr(getattr(mod, n), "load"))


def load_model(path: str) -> Any:
    """A saved SB3 model (CPU): tries ``PPO.load`` (PPO, and the BC/DAgger learners of
    :mod:`srl_gym.imitation`), then ``SAC.load``, then the algorithm class named in the zip."""
    from stable_baselines3 import PPO, SAC

    errors = []
    for cls in (PPO, SAC, None):
        try:
            return (cls or _algorithm_named_in(path)).load(path, device="cpu")
        except Exception as e:  # each loader fails differently on a foreign zip; report them all
            errors.append(f"{getattr(cls, '__name__', 'class named in the zip')}: {type(e).__name__}: {e}")
    raise ValueError(
        "policy must be 'expert', 'random', 'zero', 'teacher:NAME', a saved SB3 model zip or a stage-gated "
        "manifest (.json); "
        f"could not load {path!r} ({'; '.join(errors)})"
    )


#: Attribute of a saved model (kept in its zip's ``data``) naming the env ``control_mode`` it acts in.
CONTROL_MODE_ATTRIBUTE = "srl_gym_control_mode"


def control_mode_of(path: str) -> str | None:
    """The ``control_mode`` a model zip was trained in (its :data:`CONTROL_MODE_ATTRIBUTE`), or ``None``
    for a zip without one (or a policy name that is not a zip); a stage-gated manifest's
    (:mod:`srl_gym.stage_gated`) ``control_mode``."""
    import zipfile

    if path.endswith(".json"):
        from .stage_gated import read_manifest

        return str(read_manifest(path)["control_mode"])

    try:
        with zipfile.ZipFile(path) as z:
            mode = json.loads(z.read("data")).get(CONTROL_MODE_ATTRIBUTE)
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    return mode if isinstance(mode, str) else None


def _finite_or_none(x: Any) -> float | None:
    """``x`` as a float, or ``None`` (JSON null) if it is missing or not finite."""
    return float(x) if x is not None and np.isfinite(x) else None


#: Per-episode row and summary fields that hold wall-clock time (they differ between two identical runs).
WALL_CLOCK_FIELDS = (
    "wall_s",
    "wall_s_per_episode_median",
    "inference_s_per_step",
    "inference_ms_per_step_median",
)


def perturbation_arg(preset: str | None, fields_json: str | None, fields: list[str] | None) -> Any:
    """The env's ``perturbation`` from ``--perturbation PRESET``, ``--perturbation-json '{...}'`` and
    ``--perturb key=value`` (repeatable): the preset name alone, or a dict of the fields over it;
    ``None`` when nothing is given. A malformed field raises ``ValueError``."""
    over: dict[str, Any] = _json_fields(fields_json, "--perturbation-json must be") if fields_json else {}
    for item in fields or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--perturb takes key=value (e.g. mocap_latency_steps=2), got {item!r}")
        try:
            over[key] = json.loads(value)
        except json.JSONDecodeError:
            raise ValueError(f"--perturb {key}: the value must be a number, got {value!r}") from None
    if not over:
        return preset
    return {"preset": preset or "none", **over}


def compliance_arg(value: str | None) -> Any:
    """The env's ``compliance`` from ``--compliance``: a preset name (``none`` | ``admittance``) or a JSON
    object of fields over ``admittance`` (docs/compliance.md); ``None`` when not given."""
    if value is None or not value.lstrip().startswith("{"):
        return value
    return _json_fields(value, "--compliance must be a preset name or")


def _json_fields(text: str, must_be: str) -> dict[str, Any]:
    """``text`` parsed as a JSON object of fields, else ``ValueError("<must_be> a JSON object ...")``."""
    try:
        parsed = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{must_be} a JSON object of fields: {e}") from None
    if not isinstance(parsed, dict):
        raise ValueError(f"{must_be} a JSON object of fields, got {parsed!r}")
    return parsed


def evaluate(policy: str, env_id: str, episodes: int, seed: int = 0, **env_kwargs: Any) -> dict[str, Any]:
    """Runs ``episodes`` episodes, seeds ``seed .. seed + episodes − 1``; per-episode rows and a summary.
    A model zip that names its ``control_mode`` (:func:`control_mode_of`) runs in it unless
    ``env_kwargs`` sets one."""
    if "control_mode" not in env_kwargs and (mode := control_mode_of(policy)) is not None:
        env_kwargs = {**env_kwargs, "control_mode": mode}
    rows = evaluate_seeds(policy, env_id, [seed + k for k in range(episodes)], seed, **env_kwargs)
    return {"summary": summary_for(policy, env_id, rows, env_kwargs), "episodes": rows}


def evaluate_seeds(
    policy: str, env_id: str, seeds: list[int], policy_seed: int, **env_kwargs: Any
) -> list[dict[str, Any]]:
    """One row per episode seed, in order, with the policy built once with ``policy_seed`` (the expert
    resets to that seed every episode, so for every policy but ``random`` a row depends on its seed only
    and any split of :func:`evaluate`'s seeds gives the same rows, wall time aside)."""
    env = gym.make(env_id, **env_kwargs)
    act, reset = _policy(policy, env, policy_seed)
    rows = []
    for episode_seed in seeds:
        obs, info = env.reset(seed=episode_seed)
        reset()
        ret, steps, cost, done = 0.0, 0, 0.0, False
        furthest, think_s = int(info["stage"]), 0.0
        t0 = time.perf_counter()
        while not done:
            t_act = time.perf_counter()
            action = act(obs)
            think_s += time.perf_counter() - t_act
            obs, reward, terminated, truncated, info = env.step(action)
            furthest = max(furthest, int(info["stage"]))
            ret += float(reward)
            cost += float(info["cost"])
            steps += 1
            done = terminated or truncated
        m = env.unwrapped.metrics or {}
        rows.append(
            {
                "seed": episode_seed,
                "success": bool(info["is_success"]),
                "failure": info["failure"] or None,
                "return": ret,
                "length": steps,
                # None (JSON null) where the episode never traced: strict JSON has no NaN.
                "max_tracking_error_yz_m": float(m["max_tracking_error_yz"])
                if m.get("tracking_samples")
                else None,
                "robot_human_contacts": int(cost),
                "min_human_distance_m": _finite_or_none(m.get("min_human_distance")),
                "wall_s": time.perf_counter() - t0,
                # the furthest stage the episode reached (1…8) and the policy's own time per step
                "furthest_stage": furthest,
                "inference_s_per_step": think_s / max(steps, 1),
            }
        )
    env.close()
    return rows


def summary_for(
    policy: str, env_id: str, rows: list[dict[str, Any]], env_kwargs: dict[str, Any]
) -> dict[str, Any]:
    """:func:`summarize` with the perturbation, control mode and compliance of the env's keywords."""
    return summarize(
        policy,
        env_id,
        rows,
        env_kwargs.get("perturbation"),
        env_kwargs.get("control_mode"),
        env_kwargs.get("compliance"),
    )


def summarize(
    policy: str,
    env_id: str,
    rows: list[dict[str, Any]],
    perturbation: Any = None,
    control_mode: str | None = None,
    compliance: Any = None,
) -> dict[str, Any]:
    """The summary of :func:`evaluate` over per-episode rows (``compliance`` is recorded only where the
    env was given one, so summaries without it keep their keys)."""
    arr = lambda k: np.array([r[k] for r in rows], dtype=float)  # noqa: E731
    track = arr("max_tracking_error_yz_m")
    summary = {
        "policy": policy,
        "env": env_id,
        "episodes": len(rows),
        "perturbation": perturbation or "none",
        "control_mode": control_mode or "joint_delta",
        **({} if compliance is None else {"compliance": compliance}),
        "success_rate": float(arr("success").mean()),
        "return_mean": float(arr("return").mean()),
        "return_std": float(arr("return").std()),
        "length_mean": float(arr("length").mean()),
        "max_tracking_error_yz_m": float(np.nanmax(track)) if np.isfinite(track).any() else None,
        "median_max_tracking_error_yz_m": float(np.nanmedian(track)) if np.isfinite(track).any() else None,
        "robot_human_contacts": int(arr("robot_human_contacts").sum()),
        "wall_s_per_episode_median": float(np.median(arr("wall_s"))),
        "furthest_stage_max": int(arr("furthest_stage").max()),
        "furthest_stage_median": float(np.median(arr("furthest_stage"))),
        "inference_ms_per_step_median": 1000 * float(np.median(arr("inference_s_per_step"))),
        "failures": {
            # Sorted: the same rows give the same JSON text in any process (set order is per process).
            f: sum(1 for r in rows if r["failure"] == f)
            for f in sorted({r["failure"] for r in rows if r["failure"]})
        },
    }
    return summary


def print_table(result: dict[str, Any]) -> None:
    """Prints the summary."""
    s = result["summary"]
    track = s["max_tracking_error_yz_m"]
    print(f"{s['policy']} on {s['env']}, {s['episodes']} episodes, perturbation {s['perturbation']}")
    print(f"  success rate            {100 * s['success_rate']:.1f} %")
    print(f"  return                  {s['return_mean']:.1f} ± {s['return_std']:.1f}")
    print(f"  episode length          {s['length_mean']:.0f} steps")
    if track is not None:
        print(
            f"  largest y–z error       {1000 * track:.1f} mm (median over episodes "
            f"{1000 * s['median_max_tracking_error_yz_m']:.1f} mm; study 92 mm)"
        )
    print(f"  robot–human contacts    {s['robot_human_contacts']}")
    print(f"  wall time per episode   {s['wall_s_per_episode_median']:.3f} s (median)")
    print(
        f"  furthest stage          {s['furthest_stage_max']} (median over episodes "
        f"{s['furthest_stage_median']:g})"
    )
    print(f"  inference per step      {s['inference_ms_per_step_median']:.3f} ms (median)")
    if s["failures"]:
        print(f"  failures                {s['failures']}")


def main_json(result: dict[str, Any], path: str | None) -> None:
    """Writes the result as JSON if a path is given."""
    if path:
        with open(path, "w") as f:
            json.dump(result, f, indent=2, allow_nan=False)
