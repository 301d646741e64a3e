"""Evaluate a policy on N seeded episodes of an SRL Gym env and write JSON.

    python baselines/evaluate.py --policy expert --env srl_gym/Reach-v0 --episodes 20 \
        --json baselines/results/eval_expert_reach.json
    python baselines/evaluate.py --policy baselines/runs/ppo_reach_s0/final_model.zip --env srl_gym/Reach-v0 \
        --episodes 20 --label ppo --train-seed 0 --json baselines/results/eval_ppo_reach_s0.json

``--policy`` is ``expert``, ``random``, ``zero``, ``teacher:NAME`` (:mod:`srl_gym.teachers`) or a saved
PPO/SAC ``.zip``. This wraps
:func:`srl_gym.evaluate.evaluate` (success rate, return, largest y–z tracing error, robot–human contacts,
episode length) and adds ``label`` / ``train_seed`` to the summary for :mod:`results`.
Evaluation seeds default to 10000.. (disjoint from the training seeds 0..).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

EVAL_SEED = 10_000


def label_of(policy: str) -> str:
    if policy in ("expert", "random", "zero"):
        return policy
    if policy.startswith("teacher:"):
        return "teacher"
    cfg = Path(policy).resolve().parent / "config.json"
    if cfg.exists():
        c = json.loads(cfg.read_text())
        return c.get("label") or c["algo"]
    name = Path(policy).name.lower()
    return "sac" if "sac" in name else "ppo" if "ppo" in name else "model"


def run(
    policy: str,
    env_id: str,
    episodes: int = 20,
    seed: int = EVAL_SEED,
    label: str | None = None,
    train_seed: int | None = None,
    json_path: str | os.PathLike[str] | None = None,
    **env_kwargs: Any,
) -> dict[str, Any]:
    """Evaluates and returns ``{"summary", "episodes"}``; writes it to ``json_path`` if given."""
    import torch

    from srl_gym.evaluate import evaluate

    torch.set_num_threads(1)
    result = evaluate(policy, env_id, episodes, seed, **env_kwargs)
    s = result["summary"]
    s["label"] = label or label_of(policy)
    if train_seed is None and s["label"] not in ("expert", "random", "zero"):
        cfg = Path(policy).resolve().parent / "config.json"
        if cfg.exists():
            train_seed = json.loads(cfg.read_text()).get("seed")
    s["train_seed"] = train_seed
    s["eval_seed"] = seed
    s["env_kwargs"] = env_kwargs
    if json_path:
        Path(json_path).parent.mkdir(parents=True, exist_ok=True)
        Path(json_path).write_text(json.dumps(result, indent=2))
    return result


def main(argv: list[str] | None = None) -> int:
    from srl_gym.evaluate import print_table

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", required=True, help="expert | random | zero | path to a saved PPO/SAC .zip")
    p.add_argument("--env", default="srl_gym/Reach-v0")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=EVAL_SEED, help="first evaluation seed")
    p.add_argument("--label", default=None, help="name in the table (default: expert/random/ppo/sac)")
    p.add_argument(
        "--train-seed", type=int, default=None, help="training seed (default: from the run's config.json)"
    )
    p.add_argument("--control-mode", default=None, help="env control_mode (default: the env's, joint_delta)")
    p.add_argument("--json", default=None, help="write the result here")
    a = p.parse_args(argv)
    kw = {"control_mode": a.control_mode} if a.control_mode else {}
    result = run(a.policy, a.env, a.episodes, a.seed, a.label, a.train_seed, a.json, **kw)
    print_table(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
