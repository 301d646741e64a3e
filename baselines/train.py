"""Train a Stable-Baselines3 agent (PPO or SAC) on an SRL Gym env.

    python baselines/train.py --algo ppo --env srl_gym/Reach-v0 --seed 0 \
        --timesteps 3000000 --wall-minutes 12 --out baselines/runs/ppo_reach_s0

Hyperparameters come from ``--config`` (default ``baselines/configs/<algo>_<env>.json``).
Writes into ``--out``: ``config.json`` (resolved), ``progress.csv`` (timesteps, wall_s, episodes,
mean_return, success_rate over the last 20 episodes), ``checkpoints/``, and ``final_model.zip``.
Training stops at ``--timesteps`` or at ``--wall-minutes``, whichever comes first.

BC→PPO: a config with ``"init_from": "path/to/bc_or_dagger.zip"`` starts PPO from that imitation model
(its policy and normalisation; the config's hyperparameters, typically a low learning rate), with the
log std set to ``"init_log_std"`` and, for ``"value_warmup_steps"``, only the value function trained
first (the policy frozen), so that fine-tuning does not start with a random critic.

Fixed channels: ``"fixed_actions": {"0": 0.0, ..., "7": 1.0}`` (action index -> value) trains on the
other channels only (the env sees the fixed values there), and ``final_model.zip`` is then widened
back to the env's full action space (:func:`widen_fixed`): a plain SB3 model whose fixed channels
output exactly those values, so ``srl-gym evaluate`` runs it on the raw env. Secure-v0 uses it for the
main arm, whose role there is to hold still with its gripper closed (docs/stages.md).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent


def env_short(env_id: str) -> str:
    """``srl_gym/Reach-v0`` -> ``reach``."""
    return env_id.split("/")[-1].split("-")[0].lower()


def default_config(algo: str, env_id: str) -> Path:
    return HERE / "configs" / f"{algo}_{env_short(env_id)}.json"


def load_config(path: str | os.PathLike[str]) -> dict[str, Any]:
    with open(path) as f:
        cfg = json.load(f)
    cfg.setdefault("n_envs", 1)
    cfg.setdefault("hyperparams", {})
    cfg.setdefault("env_kwargs", {})
    cfg.setdefault("checkpoint_every", 100_000)
    cfg.setdefault("log_every", 5_000)
    return cfg


def shape(venv, cfg: dict[str, Any]):
    """Optional reward shaping on top of the (monitored) env, from the config's ``"shaping"`` block:

    ``{"failure_penalty": F, "failure_penalty_per_remaining_step": K}`` subtracts ``F + K * (steps left)``
    when an episode *terminates* without success (a failure such as ``main_grasp_lost``), so that ending
    an episode early is never cheaper than staying in it. ``{"normalize_reward": true}`` adds SB3's
    reward-only ``VecNormalize`` (observations untouched, so the saved model runs on the raw env).
    ``{"via_point": {"arm": "secondary", "point": [x, y, z], "radius": R, "weight": W}}`` adds
    ``W * (d_prev - d)``, ``d`` the arm's tool point's distance to ``point``, until the tool point first
    comes within ``R`` of it in the episode (potential-based, 0 afterwards): a way around an obstacle
    that the env's straight-line ``progress`` term does not show.
    The VecMonitor sits underneath: logged returns are always the env's own reward.
    """
    import numpy as np
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecNormalize

    via = (cfg.get("shaping") or {}).get("via_point")
    if via:
        layout = venv.get_attr("observation_layout")[0]
        lo, hi = layout[f"{via['arm']}/tool_pos"]
        point = np.asarray(via["point"], np.float64)
        radius, weight = float(via["radius"]), float(via["weight"])

        class ViaPoint(VecEnvWrapper):
            def reset(self):
                obs = self.venv.reset()
                self.dist = np.linalg.norm(obs[:, lo:hi] - point, axis=1)
                self.active = np.ones(self.num_envs, bool)
                return obs

            def step_wait(self):
                obs, rew, dones, infos = self.venv.step_wait()
                last = obs.copy()
                for i in np.flatnonzero(dones):
                    last[i] = infos[i]["terminal_observation"]
                dist = np.linalg.norm(last[:, lo:hi] - point, axis=1)
                rew = rew + np.where(self.active, weight * (self.dist - dist), 0.0).astype(rew.dtype)
                self.active &= dist > radius
                self.dist = np.where(dones, np.linalg.norm(obs[:, lo:hi] - point, axis=1), dist)
                self.active |= dones
                return obs, rew, dones, infos

        venv = ViaPoint(venv)

    sh = cfg.get("shaping") or {}
    fixed = float(sh.get("failure_penalty", 0.0))
    per_step = float(sh.get("failure_penalty_per_remaining_step", 0.0))
    if fixed or per_step:
        # the batch's own step limit (the id's duration in steps; the spec has none, DurationLimit sets it)
        horizon = int(venv.get_attr("driver")[0].max_episode_steps)

        class FailurePenalty(VecEnvWrapper):
            def reset(self):
                self.t = np.zeros(self.num_envs, np.int64)
                return self.venv.reset()

            def step_wait(self):
                obs, rew, dones, infos = self.venv.step_wait()
                self.t += 1
                for i in np.flatnonzero(dones):
                    info = infos[i]
                    if not info.get("is_success", False) and not info.get("TimeLimit.truncated", False):
                        rew[i] -= fixed + per_step * max(horizon - int(self.t[i]), 0)
                    self.t[i] = 0
                return obs, rew, dones, infos

        venv = FailurePenalty(venv)
    if sh.get("normalize_reward"):
        gamma = cfg["hyperparams"].get("gamma", 0.99)
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=gamma)
    return venv


def fixed_of(cfg: dict[str, Any]) -> dict[int, float]:
    """The config's ``"fixed_actions"`` as {channel index: value}."""
    return {int(k): float(v) for k, v in (cfg.get("fixed_actions") or {}).items()}


def fix_actions(venv, fixed: dict[int, float]):
    """``venv`` with the ``fixed`` channels taken out of the action space and set to their values."""
    import numpy as np
    from gymnasium import spaces
    from stable_baselines3.common.vec_env import VecEnvWrapper

    n = venv.action_space.shape[0]
    bad = [i for i in fixed if not 0 <= i < n]
    if bad:
        raise ValueError(f"fixed_actions indices {bad} are outside the action's 0..{n - 1}")
    free = [i for i in range(n) if i not in fixed]
    full = np.zeros(n, np.float32)
    full[list(fixed)] = list(fixed.values())

    class FixedActions(VecEnvWrapper):
        def __init__(self) -> None:
            super().__init__(venv, action_space=spaces.Box(-1.0, 1.0, (len(free),), np.float32))

        def reset(self):
            return self.venv.reset()

        def step_async(self, actions) -> None:
            a = np.tile(full, (len(actions), 1))
            a[:, free] = actions
            self.venv.step_async(a)

        def step_wait(self):
            return self.venv.step_wait()

    return FixedActions()


def widen_fixed(model, full_venv, fixed: dict[int, float], hp: dict[str, Any]):
    """A PPO model on ``full_venv``'s action space acting as ``model`` (trained without the ``fixed``
    channels) does on the free ones and outputting the fixed values exactly on the others (zero
    weights, the value as bias, a negligible std)."""
    import torch
    from stable_baselines3 import PPO

    wide = PPO("MlpPolicy", full_venv, device="cpu", verbose=0, **hp)
    src, dst = model.policy, wide.policy
    state = {k: v for k, v in src.state_dict().items() if not k.startswith(("action_net", "log_std"))}
    dst.load_state_dict(state, strict=False)
    n = full_venv.action_space.shape[0]
    free = [i for i in range(n) if i not in fixed]
    with torch.no_grad():
        dst.action_net.weight.zero_()
        dst.action_net.bias.zero_()
        dst.log_std.fill_(-20.0)
        dst.action_net.weight[free] = src.action_net.weight
        dst.action_net.bias[free] = src.action_net.bias
        dst.log_std[free] = src.log_std
        for i, v in fixed.items():
            dst.action_net.bias[i] = v
    wide.num_timesteps = model.num_timesteps
    return wide


class RetryingResets:
    """The native batch with a ``reset_one`` that draws another seed when the core finds no valid
    start state (``InvalidStateError``: about 1 in 2000 Secure-v0 seeds, "no collision-free IK
    solution"), so that a long run is not ended by one seed. Everything else is the batch's own."""

    def __init__(self, core, draw) -> None:
        self.core, self.draw = core, draw

    def reset_one(self, i: int, seed: int):
        from srl_gym import InvalidStateError

        for _ in range(10):
            try:
                return self.core.reset_one(i, seed)
            except InvalidStateError as e:
                print(f"env {i}: seed {seed} has no start state ({e}); drawing another", flush=True)
                seed = self.draw(i)
        return self.core.reset_one(i, seed)

    def __getattr__(self, name: str):
        return getattr(self.core, name)


def retry_resets(venv):
    """Installs :class:`RetryingResets` in the SRL batch under ``venv``'s wrappers."""
    inner = venv
    while hasattr(inner, "venv"):
        inner = inner.venv
    inner.core = RetryingResets(inner.core, inner.driver.next_seed)
    return venv


def make_callbacks(
    out: Path, n_envs: int, wall_minutes: float | None, cfg: dict[str, Any], total: int, progress: bool
):
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback

    class CsvLogCallback(BaseCallback):
        """Every ``log_every`` timesteps: a CSV row with the last-20-episode return and success rate."""

        FIELDS = ("timesteps", "wall_s", "episodes", "mean_return", "success_rate", "mean_length")

        def __init__(self, path: Path, log_every: int) -> None:
            super().__init__()
            self.path, self.log_every = path, int(log_every)
            self.returns: deque[float] = deque(maxlen=20)
            self.lengths: deque[float] = deque(maxlen=20)
            self.successes: deque[float] = deque(maxlen=20)
            self.episodes = 0
            self.next_log = 0
            self.t0 = time.perf_counter()

        def _on_training_start(self) -> None:
            # a second learn() (after a BC→PPO value warm-up) continues the same log and clock
            first = not getattr(self, "started", False)
            self.started = True
            if first:
                self.t0 = time.perf_counter()
            self.file = open(self.path, "w" if first else "a", newline="")
            self.writer = csv.writer(self.file)
            if first:
                self.writer.writerow(self.FIELDS)
            self.next_log = self.num_timesteps + self.log_every

        def _on_step(self) -> bool:
            for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
                if done and "episode" in info:
                    self.episodes += 1
                    self.returns.append(float(info["episode"]["r"]))
                    self.lengths.append(float(info["episode"]["l"]))
                    self.successes.append(float(bool(info.get("is_success", False))))
            if self.num_timesteps >= self.next_log:
                self.write()
                while self.next_log <= self.num_timesteps:
                    self.next_log += self.log_every
            return True

        def write(self) -> None:
            if self.num_timesteps == getattr(self, "last_written", -1):
                return
            self.last_written = self.num_timesteps
            mean = lambda d: (sum(d) / len(d)) if d else float("nan")  # noqa: E731
            self.writer.writerow(
                [
                    self.num_timesteps,
                    f"{time.perf_counter() - self.t0:.1f}",
                    self.episodes,
                    f"{mean(self.returns):.4f}",
                    f"{mean(self.successes):.3f}",
                    f"{mean(self.lengths):.1f}",
                ]
            )
            self.file.flush()

        def _on_training_end(self) -> None:
            self.write()
            self.file.close()

    class WallClockStop(BaseCallback):
        """Returns ``False`` (stops training) once ``minutes`` of wall time have passed."""

        def __init__(self, minutes: float) -> None:
            super().__init__()
            self.limit_s = 60.0 * minutes
            self.t0 = time.perf_counter()

        def _on_training_start(self) -> None:
            if not getattr(self, "started", False):  # the budget spans a warm-up and the main run
                self.started, self.t0 = True, time.perf_counter()

        def _on_step(self) -> bool:
            if time.perf_counter() - self.t0 >= self.limit_s:
                print(f"\nwall-clock limit reached at {self.num_timesteps} timesteps", flush=True)
                return False
            return True

    class TqdmProgress(BaseCallback):
        """A tqdm bar over timesteps (SB3's own ``progress_bar=True`` needs ``rich`` as well)."""

        def _on_training_start(self) -> None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="step", dynamic_ncols=True, mininterval=5.0, file=sys.stderr)

        def _on_step(self) -> bool:
            self.bar.update(self.num_timesteps - self.bar.n)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    cbs: list[BaseCallback] = [CsvLogCallback(out / "progress.csv", cfg["log_every"])]
    every = int(cfg["checkpoint_every"])
    if every > 0:
        cbs.append(CheckpointCallback(max(every // n_envs, 1), str(out / "checkpoints"), name_prefix="model"))
    if wall_minutes:
        cbs.append(WallClockStop(wall_minutes))
    if progress:
        cbs.append(TqdmProgress())
    return CallbackList(cbs)


def warm_start(path: str, venv, seed: int, hp: dict[str, Any], cfg: dict[str, Any]):
    """PPO initialised from a BC/DAgger zip (:mod:`srl_gym.imitation`): its policy (and observation
    normalisation) with the config's PPO hyperparameters, the Gaussian's log std set to ``init_log_std``
    (a small exploration noise, so the first rollouts are the imitation policy's own)."""
    import torch
    from stable_baselines3 import PPO

    hp = {k: v for k, v in hp.items() if k != "policy_kwargs"}  # the policy's shape is the zip's
    model = PPO.load(path, env=venv, device="cpu", seed=seed, **hp)
    if "init_log_std" in cfg:
        with torch.no_grad():
            model.policy.log_std.fill_(float(cfg["init_log_std"]))
    return model


class frozen_policy:
    """Context manager: the policy's own parameters (action net, its MLP branch, log std) get no
    gradient, so PPO's updates inside train only the value function."""

    def __init__(self, model) -> None:
        p = model.policy
        self.params = [*p.mlp_extractor.policy_net.parameters(), *p.action_net.parameters(), p.log_std]

    def __enter__(self) -> None:
        for q in self.params:
            q.requires_grad_(False)

    def __exit__(self, *exc: object) -> None:
        for q in self.params:
            q.requires_grad_(True)


def train(
    algo: str,
    env_id: str,
    seed: int,
    timesteps: int,
    out: str | os.PathLike[str],
    config: str | os.PathLike[str] | None = None,
    wall_minutes: float | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Trains and saves ``out/final_model.zip``; returns a small summary dict (also ``out/train.json``)."""
    import torch
    from stable_baselines3 import PPO, SAC

    from srl_gym.sb3 import make_vec_env

    torch.set_num_threads(1)
    algo = algo.lower()
    cls = {"ppo": PPO, "sac": SAC}[algo]
    cfg_path = Path(config) if config else default_config(algo, env_id)
    cfg = load_config(cfg_path)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    n_envs = int(cfg["n_envs"])
    env_venv = retry_resets(make_vec_env(env_id, n_envs=n_envs, seed=seed, threads=1, **cfg["env_kwargs"]))
    fixed = fixed_of(cfg)
    if fixed and (algo != "ppo" or cfg.get("init_from")):
        raise ValueError("fixed_actions needs algo ppo without init_from")
    venv = shape(fix_actions(env_venv, fixed) if fixed else env_venv, cfg)
    hp = dict(cfg["hyperparams"])
    if "net_arch" in hp:  # shorthand
        hp.setdefault("policy_kwargs", {})["net_arch"] = hp.pop("net_arch")
    init = cfg.get("init_from")
    if init:
        model = warm_start(init, venv, seed, hp, cfg)
    else:
        model = cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **hp)
    # saved in the zip: `srl-gym evaluate --policy model.zip` then runs it in this control mode
    model.srl_gym_control_mode = cfg["env_kwargs"].get("control_mode", "joint_delta")
    resolved = {
        "algo": algo,
        "env": env_id,
        "seed": seed,
        "timesteps": timesteps,
        "wall_minutes": wall_minutes,
        "config_file": str(cfg_path),
        **cfg,
    }
    (out / "config.json").write_text(json.dumps(resolved, indent=2))
    callbacks = make_callbacks(out, n_envs, wall_minutes, cfg, timesteps, progress)
    t0 = time.perf_counter()
    warmup = int(cfg.get("value_warmup_steps", 0)) if init else 0
    if warmup:
        with frozen_policy(model):  # the value net learns the imitation policy's returns first
            model.learn(total_timesteps=warmup, callback=callbacks)
    model.learn(
        total_timesteps=max(timesteps - warmup, 1), callback=callbacks, reset_num_timesteps=not warmup
    )
    wall = time.perf_counter() - t0
    if fixed:  # the saved model acts on the env's whole action space
        model = widen_fixed(model, env_venv, fixed, hp)
        model.srl_gym_control_mode = cfg["env_kwargs"].get("control_mode", "joint_delta")
    model.save(out / "final_model.zip")
    summary = {
        "algo": algo,
        "env": env_id,
        "seed": seed,
        "timesteps": int(model.num_timesteps),
        "wall_s": round(wall, 1),
        "steps_per_s": round(model.num_timesteps / wall, 1),
        "model": str(out / "final_model.zip"),
    }
    (out / "train.json").write_text(json.dumps(summary, indent=2))
    venv.close()
    return summary


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", choices=("ppo", "sac"), required=True)
    p.add_argument("--env", default="srl_gym/Reach-v0")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timesteps", type=int, default=1_000_000)
    p.add_argument("--wall-minutes", type=float, default=None, help="stop after this much wall time")
    p.add_argument("--out", required=True, help="run directory (models, checkpoints, progress.csv)")
    p.add_argument("--config", default=None, help="JSON config (default: configs/<algo>_<env>.json)")
    p.add_argument("--no-progress", action="store_true", help="no tqdm progress bar")
    a = p.parse_args(argv)
    s = train(a.algo, a.env, a.seed, a.timesteps, a.out, a.config, a.wall_minutes, not a.no_progress)
    print(json.dumps(s))
    return 0


if __name__ == "__main__":
    sys.exit(main())
