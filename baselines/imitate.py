"""Train an imitation learner (BC or DAgger, :mod:`srl_gym.imitation`) on an SRL Gym env, with a record.

    python baselines/imitate.py --config baselines/configs/dagger_secure_joint.json --seed 0 \
        --wall-minutes 10 --out baselines/runs/dagger-joint_secure_s0

The config (JSON) holds ``env``, ``control_mode``, ``algo`` (``"bc"``: one round of pure expert data,
``beta`` 1; ``"dagger"``: ``rounds`` rounds with the expert acting with probability ``beta ** round``,
or ``beta[round]`` where ``beta`` is a list),
``episodes_per_round`` (BC: the number of expert episodes), ``batches_per_round``, optional
``epochs_per_round`` (at least that many passes over the aggregate per round), ``memoryless_stages``
(stages whose labels come from an expert reset before each label: :func:`srl_gym.imitation.dagger`),
``initial_stage`` (every episode, validation included, starts at that stage,
``reset(options={"stage": k})``), ``training_stages`` (training episode ``k`` starts at stage
``training_stages[k % len]``: a curriculum; validation keeps ``initial_stage``), and the
:func:`srl_gym.imitation.behaviour_cloning` keywords under ``"bc"`` (``net_arch``, ``batch_size``,
``learning_rate``, ``final_learning_rate``, ``loss``, ``features``), and optional ``expert``: keywords of
the labelling ``ExpertPolicy`` (e.g. ``{"approach_from_observation": true, "seed": 0}``), and optional
``env_kwargs``: further ``gymnasium.make`` keywords of the training and validation envs (e.g.
``{"perturbation": "mild"}``), and optional ``teacher``: ``{"name": ..., keywords}`` of a scripted
teacher of :mod:`srl_gym.teachers` that labels instead of the expert (``expert`` must then be absent),
optional ``context``: a stage map like a stage-gated manifest's (``{"1": "hold", "2": "model.zip",
"7-8": "other.zip"}``, :mod:`srl_gym.stage_gated`; zip paths from the working directory, as the
config's other paths) of fixed skills that act, unlabelled, in those
stages, in training and in validation (the learner is trained in the states they leave, and validated on
the whole chain), optional ``validation_context``: a stage map over ``context`` for validation and the
final selection only (``{"8": "hold"}``: the learner is labelled in stage 8, which teaches it to close
and keep the grasp, but is chosen for the chain that holds still there), and optional ``init_from``: a
model zip to continue from (its normalisation kept).
Training
episodes use seeds ``seed, seed + 1, …``.

After every round the learner alone (deterministic) is run on ``val_episodes`` validation seeds
``val_seed …`` (5000 by default: disjoint from the training seeds and from the evaluation seeds ≥ 10000);
the model with the best validation success (then the lowest worst tracing error; ties: the later round) is
``best_model.zip``. With ``selection_episodes`` in the config, that model and the last round's are then
run on as many further validation seeds (after the per-round ones) and the better one becomes
``best_model.zip`` (``train.json``'s ``selection`` records both).
Writes into ``--out``: ``config.json``, ``progress.csv`` (one row per round: ``timesteps`` = labelled
env steps so far, wall_s, ``success_rate`` / ``mean_return`` of the validation episodes, round, beta,
dataset size, the mixture's success, validation worst tracing error and furthest stage, loss),
``final_model.zip``, ``best_model.zip``, ``bc_model.zip`` (after round 0 when its beta is 1: behaviour
cloning on pure expert episodes) and ``train.json`` (wall time, samples, the best round, the BC model's
wall time and samples, the machine's load). Stops after the last round or once ``--wall-minutes`` have passed.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np


def validate(
    model: Any,
    env_id: str,
    mode: str,
    episodes: int,
    seed: int,
    options: Any,
    env_kwargs: Any = None,
    context: Any = None,
) -> dict[str, Any]:
    """The learner alone (deterministic; the ``context`` policies in their stages) on seeds ``seed …``
    (in the env built with ``env_kwargs``): success rate, worst y–z tracing error (``None`` if it never
    traced), median furthest stage, failure counts."""
    env = gym.make(env_id, control_mode=mode, **(env_kwargs or {}))
    successes, returns, errors, stages, failures = [], [], [], [], {}
    try:
        for k in range(episodes):
            obs, info = env.reset(seed=seed + k, options=options)
            furthest, ret, done = int(info["stage"]), 0.0, False
            while not done:
                actor = context.get(int(info["stage"]), model) if context else model
                obs, reward, terminated, truncated, info = env.step(actor.predict(obs, deterministic=True)[0])
                furthest, done = max(furthest, int(info["stage"])), terminated or truncated
                ret += float(reward)
            returns.append(ret)
            m = env.unwrapped.metrics or {}
            if m.get("tracking_samples"):
                errors.append(float(m["max_tracking_error_yz"]))
            successes.append(bool(info["is_success"]))
            stages.append(furthest)
            if info["failure"]:
                failures[info["failure"]] = failures.get(info["failure"], 0) + 1
    finally:
        env.close()
    return {
        "val_success_rate": float(np.mean(successes)),
        "val_mean_return": float(np.mean(returns)),
        "val_max_tracking_error_yz_m": max(errors) if errors else None,
        "val_furthest_stage_median": float(np.median(stages)),
        "val_failures": failures,
    }


def score(v: dict[str, Any]) -> list[float]:
    """How a validation ranks models: success rate first, then the lower worst tracing error (an
    episode that never traced counts as 1 m)."""
    err = v["val_max_tracking_error_yz_m"]
    return [v["val_success_rate"], -(err if err is not None else 1.0)]


def select_model(
    out: Path, cfg: dict[str, Any], env_id: str, mode: str, seed: int, options: Any, context: Any = None
) -> dict:
    """The best round's model against the last round's, on ``selection_episodes`` further validation
    seeds from ``seed`` (ten validation seeds per round rank rounds coarsely: one episode is 10 %):
    the higher success wins, then the lower worst tracing error, then the last round (more data)."""
    from stable_baselines3 import PPO

    episodes = int(cfg["selection_episodes"])
    scores = {}
    for name in ("best", "final"):
        model = PPO.load(out / f"{name}_model.zip", device="cpu")
        v = validate(model, env_id, mode, episodes, seed, options, cfg.get("env_kwargs"), context)
        scores[name] = {**v, "score": score(v)}
    picked = "best" if scores["best"]["score"] > scores["final"]["score"] else "final"
    return {"seeds": [seed, seed + episodes - 1], "picked": picked, **scores}


def stage_map(cfg: dict[str, Any], key: str, config: str, env_id: str, mode: str) -> dict[int, Any] | None:
    """The fixed skills of the config's stage map ``key`` (``context``, ``validation_context``), loaded
    for ``env_id`` in ``mode``; ``None`` where the config has none."""
    if key not in cfg:
        return None
    from srl_gym.stage_gated import load_stage_policies, stage_entries

    env = gym.make(env_id, control_mode=mode, **cfg.get("env_kwargs", {}))
    where = f"{config}: {key}"
    try:
        return load_stage_policies(stage_entries(cfg[key], Path.cwd(), where), env, where)
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", required=True)
    p.add_argument("--seed", type=int, default=0, help="first training episode seed; seeds the training")
    p.add_argument("--wall-minutes", type=float, default=30.0)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)

    import torch

    from srl_gym import imitation

    torch.set_num_threads(1)
    cfg = json.loads(Path(a.config).read_text())
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(
        json.dumps({**cfg, "seed": a.seed, "wall_minutes": a.wall_minutes}, indent=2)
    )
    env_id, mode = cfg["env"], cfg.get("control_mode", "joint_delta")
    options = {"stage": int(cfg["initial_stage"])} if "initial_stage" in cfg else None
    training_options: Any = options
    if "training_stages" in cfg:
        training_options = [{"stage": int(k)} for k in cfg["training_stages"]]
    algo = cfg.get("algo", "dagger")
    rounds = 1 if algo == "bc" else int(cfg["rounds"])
    beta: Any = [1.0] if algo == "bc" else cfg.get("beta", 0.5)  # p (beta_i = p ** i) or one per round
    beta = [float(b) for b in beta] if isinstance(beta, list) else float(beta)
    val_episodes, val_seed = int(cfg.get("val_episodes", 10)), int(cfg.get("val_seed", 5000))
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    best: dict[str, Any] = {}
    samples = 0
    bc_record: dict[str, Any] = {}

    def on_round(record: dict[str, Any], model: Any) -> bool:
        nonlocal samples, best
        samples += record["steps"]
        wall_train = time.perf_counter() - t0
        record.update(
            validate(model, env_id, mode, val_episodes, val_seed, options, cfg.get("env_kwargs"), val_context)
        )
        err = record["val_max_tracking_error_yz_m"]
        rank = score(record)
        if record["round"] == 0 and record["beta"] == 1.0:
            # round 0 with beta 1 is behaviour cloning on pure expert episodes: the BC row of the table
            model.save(out / "bc_model.zip")
            bc_record.update(wall_s=wall_train, samples=samples)
        if not best or rank >= best["score"]:  # ties: the later round, trained on more data
            best = {"score": rank, "round": record["round"], "wall_s": wall_train, "samples": samples}
            model.save(out / "best_model.zip")
        rows.append(
            {
                # timesteps / success_rate / mean_return: the columns baselines/plot.py draws
                "timesteps": samples,
                "wall_s": round(wall_train, 2),
                "success_rate": record["val_success_rate"],
                "mean_return": record["val_mean_return"],
                "round": record["round"],
                "beta": record["beta"],
                "dataset_size": record["dataset_size"],
                "mixture_success_rate": record["success_rate"],
                "val_max_tracking_error_yz_m": err,
                "val_furthest_stage_median": record["val_furthest_stage_median"],
                "loss": record["loss"],
                "batches": record["batches"],
            }
        )
        print(json.dumps(rows[-1] | {"val_failures": record["val_failures"]}), flush=True)
        return time.perf_counter() - t0 < 60 * a.wall_minutes

    context = stage_map(cfg, "context", a.config, env_id, mode)
    val_context = context
    if "validation_context" in cfg:
        val_context = {
            **(context or {}),
            **(stage_map(cfg, "validation_context", a.config, env_id, mode) or {}),
        }
    initial = None
    if "init_from" in cfg:
        from stable_baselines3 import PPO

        initial = PPO.load(cfg["init_from"], device="cpu")
    teacher = None
    if "teacher" in cfg:
        from srl_gym.teachers import make_teacher

        if "expert" in cfg:
            raise ValueError("a config labels with either 'expert' options or a 'teacher', not both")
        spec = dict(cfg["teacher"])
        teacher_env = gym.make(env_id, control_mode=mode, **cfg.get("env_kwargs", {}))
        teacher = make_teacher(spec.pop("name"), teacher_env, **spec)
        teacher_env.close()
    result = imitation.dagger(
        env_id,
        teacher,
        rounds,
        int(cfg["episodes_per_round"]),
        beta,
        mode,
        batches_per_round=int(cfg["batches_per_round"]),
        seed=a.seed,
        threads=1,
        on_round=on_round,
        reset_options=training_options,
        memoryless_stages=cfg.get("memoryless_stages", ()),
        epochs_per_round=float(cfg.get("epochs_per_round", 0.0)),
        expert_options=cfg.get("expert"),
        env_kwargs=cfg.get("env_kwargs"),
        model=initial,
        context=context,
        **cfg.get("bc", {}),
    )
    wall = time.perf_counter() - t0
    result.model.save(out / "final_model.zip")
    selection = None
    if int(cfg.get("selection_episodes", 0)) > 0 and best["round"] != rows[-1]["round"]:
        selection = select_model(out, cfg, env_id, mode, val_seed + val_episodes, options, val_context)
        if selection["picked"] == "final":
            best = {"round": rows[-1]["round"], "wall_s": wall, "samples": samples}
            (out / "best_model.zip").write_bytes((out / "final_model.zip").read_bytes())
    with open(out / "progress.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    train = {
        "algo": algo,
        "env": env_id,
        "control_mode": mode,
        "seed": a.seed,
        "rounds_done": len(rows),
        "wall_s": wall,
        # validation episodes are the learner's own rollouts: counted apart from the labelled samples
        "samples": samples,
        "labelled_samples": len(result.observations),
        "best_round": best["round"],
        "best_round_wall_s": best["wall_s"],
        "best_round_samples": best["samples"],
        "selection": selection,
        # the BC model (round 0): its own wall time and samples, for the table's BC row
        "bc": bc_record or None,
        "load_average_start_end": [load0, os.getloadavg()[0]],
        "torch_threads": 1,
    }
    (out / "train.json").write_text(json.dumps(train, indent=2))
    print(json.dumps(train))
    return 0


if __name__ == "__main__":
    sys.exit(main())
