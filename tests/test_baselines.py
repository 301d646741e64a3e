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
