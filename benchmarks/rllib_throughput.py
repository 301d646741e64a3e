"""RLlib on the Rust batch env: env-steps/s of R env runners × N envs each, and the PPO learner's rate.

    target/venv-gymnasium-low/bin/python benchmarks/rllib_throughput.py --json results/rllib_throughput.json

Three measurements, on a local Ray instance with one CPU per env runner (``threads=1``):

- ``batch env alone``: ``SrlVectorEnv.step`` with random actions, N envs, 1 thread: the env's own cost.
- ``sampling``: every env runner's ``sample(num_timesteps=S)`` at once (RLlib's PPO ``RLModule`` choosing
  the actions, episodes recorded), env-steps of all runners / wall time: what PPO's sampling phase gets.
- ``learner``: PPO's update of one ``train_batch_size_per_learner`` batch (``num_epochs`` passes in
  minibatches, RLlib's defaults unless given) on the local CPU learner (``--learner-threads`` torch
  threads), called as PPO's ``training_step`` calls it and timed here: samples/s = batch / update time.

PPO samples and then updates (the two phases do not overlap), so ``R`` runners at ``r`` env-steps/s each and
a learner at ``L`` samples/s train at ``1 / (1 / (R r) + 1 / L)`` env-steps/s: the learner is the bottleneck
once ``R r`` passes ``L``. The JSON holds the machine's load average before and after, since a shared
machine's numbers are only comparable within one run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from typing import Any

import numpy as np


def batch_env_alone(env_id: str, num_envs: int, min_time: float) -> float:
    """Env-steps/s of the batch env by itself (1 thread, random actions)."""
    import gymnasium as gym

    import srl_gym  # noqa: F401

    envs = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", threads=1)
    envs.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (64, *envs.action_space.shape)).astype(np.float32)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < min_time:
        for a in actions:
            envs.step(a)
        steps += len(actions) * num_envs
    rate = steps / (time.perf_counter() - t0)
    envs.close()
    return rate


def _ppo(env_id: str, runners: int, num_envs: int, training: dict[str, Any]) -> Any:
    from ray.rllib.algorithms.ppo import PPOConfig

    import srl_gym.rllib

    config = srl_gym.rllib.batch_env(PPOConfig(), env_id, num_envs=num_envs, threads=1)
    return config.env_runners(num_env_runners=runners).training(**training).debugging(seed=0).build_algo()


def sampling(algo: Any, steps_per_runner: int, repeats: int) -> tuple[float, list[float]]:
    """Best env-steps/s over ``repeats`` parallel ``sample`` rounds of every runner (one warm-up first)."""

    def sample(runner: Any) -> int:
        return sum(len(e) for e in runner.sample(num_timesteps=steps_per_runner))

    group = algo.env_runner_group
    group.foreach_env_runner(sample, local_env_runner=False)  # warm-up: connectors, first resets
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        steps = sum(group.foreach_env_runner(sample, local_env_runner=False))
        rates.append(steps / (time.perf_counter() - t0))
    return max(rates), rates


def learner(algo: Any, iterations: int) -> dict[str, Any]:
    """PPO's learner update of one train batch, timed here (RLlib's own timers are smoothed averages that
    the first, slower iteration dominates): ``iterations`` times after one warm-up, as ``training_step``
    calls it (batch sampled by the runners first, timed apart)."""
    from ray.rllib.execution.rollout_ops import synchronous_parallel_sample
    from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME

    config = algo.config
    batch = config.train_batch_size_per_learner
    updates, samples, sampled, total = [], [], [], 0
    for k in range(iterations + 1):
        t0 = time.perf_counter()
        episodes = synchronous_parallel_sample(
            worker_set=algo.env_runner_group, max_env_steps=batch, _uses_new_env_runners=True
        )
        t1 = time.perf_counter()
        steps = sum(len(e) for e in episodes)
        total += steps
        algo.learner_group.update(
            episodes=episodes,
            timesteps={NUM_ENV_STEPS_SAMPLED_LIFETIME: total},
            num_epochs=config.num_epochs,
            minibatch_size=config.minibatch_size,
            shuffle_batch_per_epoch=config.shuffle_batch_per_epoch,
        )
        t2 = time.perf_counter()
        if k > 0:
            samples.append(t1 - t0)
            updates.append(t2 - t1)
            sampled.append(steps)
    update_s = float(np.median(updates))
    return {
        "train_batch_size_per_learner": batch,
        "minibatch_size": config.minibatch_size,
        "num_epochs": config.num_epochs,
        "update_s": update_s,
        "all_update_s": updates,
        "sampling_s": float(np.median(samples)),
        "env_steps_per_batch": float(np.median(sampled)),
        "learner_samples_per_s": batch / update_s,
        "sgd_minibatches_per_s": batch * config.num_epochs / config.minibatch_size / update_s,
    }


def main(argv: list[str] | None = None) -> int:
    """Runs the measurements, prints a table and writes ``--json``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", default="srl_gym/Reach-v0")
    parser.add_argument("--runners", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--envs", type=int, nargs="+", default=[1, 8, 32], help="envs per runner")
    parser.add_argument("--steps-per-runner", type=int, default=2048, help="env-steps per sample round")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--min-time", type=float, default=1.0, help="seconds per batch-env-alone point")
    parser.add_argument("--learner-iterations", type=int, default=2, help="timed train() iterations")
    parser.add_argument("--learner-envs", type=int, default=32, help="envs per runner for the learner run")
    parser.add_argument("--train-batch", type=int, default=None, help="default: RLlib's PPO default")
    parser.add_argument("--minibatch", type=int, default=None)
    parser.add_argument("--epochs", type=int, default=None)
    parser.add_argument(
        "--learner-threads",
        type=int,
        default=1,
        help="torch threads of the learner (this process; default 1: more oversubscribe a shared machine)",
    )
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args(argv)

    import ray
    import torch

    import srl_gym.rllib

    torch.set_num_threads(args.learner_threads)
    load_before = os.getloadavg()
    rows: list[dict[str, Any]] = []
    for n in args.envs:
        rate = batch_env_alone(args.env, n, args.min_time)
        row = {"name": "batch env alone", "runners": 1, "envs_per_runner": n, "env_steps_per_s": rate}
        rows.append({**row, "load_1min": os.getloadavg()[0]})
        print(f"batch env alone   N={n:3d}            {rate:10,.0f} env-steps/s")
    training = srl_gym.rllib.ppo_training(args.train_batch, args.minibatch, args.epochs)
    ray.init(num_cpus=max(args.runners), include_dashboard=False, log_to_driver=False)
    try:
        for r in args.runners:
            for n in args.envs:
                algo = _ppo(args.env, r, n, training)
                try:
                    best, rates = sampling(algo, args.steps_per_runner, args.repeats)
                finally:
                    algo.stop()
                rows.append(
                    {
                        "name": "sampling",
                        "runners": r,
                        "envs_per_runner": n,
                        "env_steps_per_s": best,
                        "per_runner_env_steps_per_s": best / r,
                        "all_repeats": rates,
                        "load_1min": os.getloadavg()[0],
                    }
                )
                per_runner = f"({best / r:,.0f}/runner)"
                print(f"sampling          N={n:3d} runners={r}  {best:10,.0f} env-steps/s {per_runner}")
        algo = _ppo(args.env, 1, args.learner_envs, training)
        try:
            learn = {**learner(algo, args.learner_iterations), "load_1min": os.getloadavg()[0]}
        finally:
            algo.stop()
    finally:
        ray.shutdown()
    print(
        f"learner           batch {learn['train_batch_size_per_learner']}, {learn['num_epochs']} epochs of "
        f"{learn['minibatch_size']}: {learn['update_s']:.2f} s = "
        f"{learn['learner_samples_per_s']:,.0f} samples/s"
    )
    result = {
        "benchmark": "rllib_throughput",
        "env_id": args.env,
        "machine": {
            "platform": platform.platform(),
            "cpu_count": os.cpu_count(),
            "python": platform.python_version(),
            "load_average_before": load_before,
            "load_average_after": os.getloadavg(),
        },
        "ray": ray.__version__,
        "threads_per_runner": 1,
        "learner_torch_threads": args.learner_threads,
        "steps_per_runner": args.steps_per_runner,
        "rows": rows,
        "learner": learn,
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
