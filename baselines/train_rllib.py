"""Train RLlib's PPO on an SRL Gym env, every env runner on the Rust batch env (``srl_gym.rllib``).

    python baselines/train_rllib.py --env srl_gym/Reach-v0 --runners 2 --envs-per-runner 32 \
        --iterations 100 --seed 0 --out runs/rllib_reach_s0                       # a local Ray instance
    python baselines/train_rllib.py --address auto --runners 98 --envs-per-runner 32 ...   # a cluster

``--address`` is what ``ray.init`` takes (``auto``, ``HOST:PORT``, ``ray://HOST:10001``); without it Ray
starts on this machine. Each env runner reserves ``--threads`` CPUs and steps its ``--envs-per-runner``
envs with that many threads; env ``i`` of runner ``k`` starts from seed ``(seed + k) * N + i``
(``srl_gym.rllib``). ``--learners`` and ``--gpus-per-learner`` move the update to learner actors (on GPUs).
Prints one line per iteration (env-steps, return, wall time); ``--out`` saves the final checkpoint
(``Algorithm.from_checkpoint``). Needs ``pip install "srl-gym[ray]"``.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any


def build_config(args: argparse.Namespace) -> Any:
    """The PPO config of the command line."""
    from ray.rllib.algorithms.ppo import PPOConfig

    import srl_gym.rllib

    env_config = {"time_limit": args.time_limit} if args.time_limit is not None else {}
    config = srl_gym.rllib.batch_env(
        PPOConfig(), args.env, num_envs=args.envs_per_runner, threads=args.threads, env_config=env_config
    )
    training = srl_gym.rllib.ppo_training(args.train_batch, args.minibatch, args.epochs)
    return (
        config.env_runners(num_env_runners=args.runners)
        .learners(num_learners=args.learners, num_gpus_per_learner=args.gpus_per_learner)
        .training(**training)
        .debugging(seed=args.seed)
    )


def main(argv: list[str] | None = None) -> int:
    """Builds the algorithm, trains ``--iterations`` iterations, saves ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", default="srl_gym/Reach-v0")
    parser.add_argument("--address", default=None, help="Ray cluster address (default: start Ray here)")
    parser.add_argument("--runners", type=int, default=1, help="env runners (Ray actors)")
    parser.add_argument("--envs-per-runner", type=int, default=8, help="envs in each runner's batch env")
    parser.add_argument("--threads", type=int, default=1, help="threads (and CPUs) per env runner")
    parser.add_argument("--learners", type=int, default=0, help="learner actors (0: update in this process)")
    parser.add_argument("--gpus-per-learner", type=float, default=0)
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--train-batch", type=int, default=None, help="default: RLlib's PPO default")
    parser.add_argument("--minibatch", type=int, default=None)
    parser.add_argument("--epochs", type=int, default=None)
    parser.add_argument("--time-limit", type=float, default=None, help="episode seconds (default: the id's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="checkpoint folder to write at the end")
    args = parser.parse_args(argv)

    import ray

    ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    try:
        algo = build_config(args).build_algo()
        try:
            t0 = time.perf_counter()
            for k in range(1, args.iterations + 1):
                runners = algo.train()["env_runners"]
                print(
                    f"iteration {k:4d}  env-steps {runners['num_env_steps_sampled_lifetime']:10,.0f}  "
                    f"return {runners.get('episode_return_mean', float('nan')):8.2f}  "
                    f"{time.perf_counter() - t0:7.1f} s",
                    flush=True,
                )
            if args.out:
                print(f"checkpoint {algo.save_to_path(os.path.abspath(args.out))}")
        finally:
            algo.stop()
    finally:
        ray.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
