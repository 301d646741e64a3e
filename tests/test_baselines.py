"""Smoke test of the baselines: ``baselines/train.py`` runs 2,048 PPO steps on Reach-v0 with a tiny config,
``baselines/evaluate.py`` evaluates the saved model and the expert (2 episodes each), and
``baselines/results.py`` / ``baselines/plot.py`` turn the outputs into a table and a curve."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

ROOT = Path(__file__).resolve().parents[1]
BASELINES = ROOT / "baselines"


def _run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout, check=True
    )


def test_train_and_evaluate_smoke(tmp_path: Path) -> None:
    out = tmp_path / "run"
    t0 = time.perf_counter()
    _run(
        str(BASELINES / "train.py"),
        "--algo",
        "ppo",
        "--env",
        "srl_gym/Reach-v0",
        "--seed",
        "0",
        "--timesteps",
        "2048",
        "--wall-minutes",
        "1",
        "--out",
        str(out),
        "--config",
        str(BASELINES / "configs" / "ppo_tiny.json"),
        "--no-progress",
    )
    assert time.perf_counter() - t0 < 60
    model = out / "final_model.zip"
    assert model.exists()
    assert any((out / "checkpoints").glob("model_*_steps.zip"))
    summary = json.loads((out / "train.json").read_text())
    assert summary["timesteps"] == 2048
    with open(out / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert rows and set(rows[0]) >= {"timesteps", "wall_s", "episodes", "mean_return", "success_rate"}
    assert int(rows[-1]["timesteps"]) == 2048

    results = tmp_path / "results"
    for policy, name in ((str(model), "eval_ppo_reach_s0.json"), ("expert", "eval_expert_reach.json")):
        _run(
            str(BASELINES / "evaluate.py"),
            "--policy",
            policy,
            "--env",
            "srl_gym/Reach-v0",
            "--episodes",
            "2",
            "--json",
            str(results / name),
        )
        res = json.loads((results / name).read_text())
        s = res["summary"]
        assert s["episodes"] == 2 and len(res["episodes"]) == 2
        for key in (
            "success_rate",
            "return_mean",
            "length_mean",
            "max_tracking_error_yz_m",
            "robot_human_contacts",
        ):
            assert key in s
    expert = json.loads((results / "eval_expert_reach.json").read_text())["summary"]
    assert expert["label"] == "expert" and expert["success_rate"] == 1.0
    learner = json.loads((results / "eval_ppo_reach_s0.json").read_text())["summary"]
    assert learner["label"] == "ppo" and learner["train_seed"] == 0

    _run(str(BASELINES / "results.py"), "--results", str(results), "--out", str(results / "table.md"))
    table = (results / "table.md").read_text()
    assert "| srl_gym/Reach-v0 | expert |" in table and "| srl_gym/Reach-v0 | ppo |" in table
    _run(str(BASELINES / "plot.py"), "--runs", str(tmp_path), "--out", str(results))
    assert (results / "learning_reach.png").exists()


def test_dagger_then_bc_ppo_warm_start_smoke(tmp_path: Path) -> None:
    """``imitate.py`` (2 tiny DAgger rounds) writes its record; ``train.py`` starts PPO from its model with a
    small log std and a value warm-up; the table shows both with training wall time and samples."""
    dagger = tmp_path / "dagger_reach_s0"
    _run(
        str(BASELINES / "imitate.py"),
        "--config",
        str(BASELINES / "configs" / "dagger_tiny.json"),
        "--seed",
        "0",
        "--out",
        str(dagger),
    )
    train = json.loads((dagger / "train.json").read_text())
    assert train["rounds_done"] == 2 and train["samples"] > 0 and train["wall_s"] > 0
    with open(dagger / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["round"]) for r in rows] == [0, 1]
    assert int(rows[1]["timesteps"]) == train["samples"] and (dagger / "best_model.zip").exists()
    # round 0 (beta 1, pure expert data) is kept as the BC model, with its own samples
    assert (dagger / "bc_model.zip").exists() and train["bc"]["samples"] == int(rows[0]["timesteps"])
    # the final selection between the best round's model and the last round's, on further seeds
    sys.path.insert(0, str(BASELINES))
    try:
        import imitate
    finally:
        sys.path.remove(str(BASELINES))
    picked = imitate.select_model(
        dagger, {"selection_episodes": 1}, "srl_gym/Reach-v0", "joint_delta", 5001, None
    )
    assert picked["picked"] in ("best", "final") and picked["seeds"] == [5001, 5001]
    assert set(picked["best"]) >= {"val_success_rate", "score"} and len(picked["final"]["score"]) == 2

    cfg = json.loads((BASELINES / "configs" / "ppo_tiny.json").read_text())
    cfg |= {"init_from": str(dagger / "final_model.zip"), "init_log_std": -3.0, "value_warmup_steps": 512}
    cfg_path = tmp_path / "bc-ppo_tiny.json"
    cfg_path.write_text(json.dumps(cfg))
    ppo = tmp_path / "bc-ppo_reach_s0"
    _run(
        str(BASELINES / "train.py"),
        "--algo",
        "ppo",
        "--env",
        "srl_gym/Reach-v0",
        "--timesteps",
        "1024",
        "--out",
        str(ppo),
        "--config",
        str(cfg_path),
        "--no-progress",
    )
    from stable_baselines3 import PPO

    from srl_gym.evaluate import control_mode_of

    with open(ppo / "progress.csv") as f:  # one log across the warm-up and the fine-tuning
        steps = [int(r["timesteps"]) for r in csv.DictReader(f)]
    assert steps[0] <= 512 and steps[-1] == 1024 and steps == sorted(steps)
    tuned = PPO.load(ppo / "final_model.zip", device="cpu")
    start = PPO.load(dagger / "final_model.zip", device="cpu")
    assert type(tuned.policy.features_extractor).__name__ == "NormalizingExtractor"
    assert float(tuned.policy.log_std.detach().max()) < -2.5  # started at −3, a few small updates since
    assert control_mode_of(str(ppo / "final_model.zip")) == "joint_delta"
    # the value warm-up left the policy's weights alone; the later updates moved them
    w0, w1 = start.policy.action_net.weight, tuned.policy.action_net.weight
    assert w0.shape == w1.shape and not bool((w0 == w1).all())

    results = tmp_path / "results"
    for run in ("dagger_reach_s0", "bc-ppo_reach_s0"):
        model = tmp_path / run / "final_model.zip"
        argv = ["--policy", str(model), "--env", "srl_gym/Reach-v0", "--episodes", "1"]
        _run(str(BASELINES / "evaluate.py"), *argv, "--json", str(results / f"eval_{run}.json"))
        (results / f"train_{run}.json").write_text((tmp_path / run / "train.json").read_text())
    _run(str(BASELINES / "results.py"), "--results", str(results), "--out", str(results / "table.md"))
    table = (results / "table.md").read_text()
    dagger_row = next(line for line in table.splitlines() if "| dagger |" in line)
    assert " k |" in dagger_row and ("| met |" in dagger_row or "| missed |" in dagger_row)
    assert "Reach-v0 target" in table


def test_imitate_beta_list_and_validation_context(tmp_path: Path) -> None:
    """``beta`` as one value per round is the mixture's schedule; ``validation_context`` acts in
    validation only: with Reach-v0's one stage given to the scripted teacher there, validation succeeds
    where the tiny learner (2 rounds, 5 batches) could not, and the training mixture still labels."""
    cfg = json.loads((BASELINES / "configs" / "dagger_tiny.json").read_text())
    cfg |= {
        "control_mode": "ee_delta",
        "beta": [1.0, 0.7],
        "validation_context": {"2": "teacher:reach_grasp"},
    }
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps(cfg))
    out = tmp_path / "run"
    _run(str(BASELINES / "imitate.py"), "--config", str(path), "--seed", "0", "--out", str(out))
    with open(out / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["beta"]) for r in rows] == [1.0, 0.7]
    assert all(float(r["success_rate"]) == 1.0 for r in rows)  # validation: the teacher acted
    assert float(rows[0]["mixture_success_rate"]) == 1.0  # training round 0: the expert acted
    assert int(rows[-1]["dataset_size"]) > int(rows[0]["dataset_size"]) > 0


def test_ppo_ee_delta_smoke(tmp_path: Path) -> None:
    """PPO in task space (``control_mode="ee_delta"``) for 2,048 steps; the zip names its control mode."""
    out = tmp_path / "ppo_ee"
    _run(
        str(BASELINES / "train.py"),
        "--algo",
        "ppo",
        "--env",
        "srl_gym/Reach-v0",
        "--timesteps",
        "2048",
        "--out",
        str(out),
        "--config",
        str(BASELINES / "configs" / "ppo_tiny_ee.json"),
        "--no-progress",
    )
    from srl_gym.evaluate import control_mode_of, evaluate

    model = str(out / "final_model.zip")
    assert json.loads((out / "train.json").read_text())["timesteps"] == 2048
    assert control_mode_of(model) == "ee_delta"
    assert evaluate(model, "srl_gym/Reach-v0", 1, seed=10_000)["summary"]["control_mode"] == "ee_delta"


def test_ppo_fixed_actions_smoke(tmp_path: Path) -> None:
    """``"fixed_actions"``: PPO learns the other channels only; the saved model acts on the whole action
    space and outputs exactly the fixed values on the fixed channels."""
    import numpy as np

    cfg = json.loads((BASELINES / "configs" / "ppo_tiny.json").read_text())
    cfg["fixed_actions"] = {str(i): (1.0 if i == 7 else 0.0) for i in range(8)}
    (tmp_path / "fixed.json").write_text(json.dumps(cfg))
    out = tmp_path / "ppo_fixed"
    _run(
        str(BASELINES / "train.py"),
        "--algo",
        "ppo",
        "--env",
        "srl_gym/Secure-v0",
        "--timesteps",
        "1024",
        "--out",
        str(out),
        "--config",
        str(tmp_path / "fixed.json"),
        "--no-progress",
        timeout=180,
    )
    import gymnasium as gym

    import srl_gym  # noqa: F401
    from srl_gym.evaluate import load_model

    model = load_model(str(out / "final_model.zip"))
    env = gym.make("srl_gym/Secure-v0")
    obs, _ = env.reset(seed=5000)
    assert model.action_space.shape == env.action_space.shape == (16,)
    for deterministic in (True, False):
        action = model.predict(obs, deterministic=deterministic)[0]
        np.testing.assert_allclose(action[:8], [0, 0, 0, 0, 0, 0, 0, 1], atol=1e-6)
        assert np.any(action[8:] != 0.0)


def test_retrying_resets_draws_another_seed() -> None:
    """A seed without a start state (``InvalidStateError``) is replaced by a freshly drawn one."""
    sys.path.insert(0, str(BASELINES))
    from train import RetryingResets

    from srl_gym import InvalidStateError

    class Core:
        obs_size = 3

        def reset_one(self, i: int, seed: int) -> int:
            if seed == 1:
                raise InvalidStateError("no collision-free IK solution")
            return seed

    core = RetryingResets(Core(), draw=lambda i: 2)
    assert core.reset_one(0, 1) == 2 and core.reset_one(0, 5) == 5 and core.obs_size == 3
