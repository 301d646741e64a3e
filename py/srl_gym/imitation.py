"""Behaviour cloning and DAgger on Stable-Baselines3's PPO policy (``pip install stable-baselines3``).

A trained learner is an ordinary ``stable_baselines3.PPO`` model: ``model.save("bc.zip")``, then
``PPO.load("bc.zip").predict(obs, deterministic=True)``, ``srl-gym evaluate --policy bc.zip``, or PPO
fine-tuning from it, exactly like the PPO/SAC baselines. Observation normalisation lives *inside* the
model: the policy's features extractor is :class:`NormalizingExtractor`, whose per-component mean and
standard deviation (from the training data) are buffers of the saved state dict, so the zip runs on the
raw env with no ``VecNormalize`` beside it (loading needs ``srl_gym`` importable, like the envs). By
default (``features="relative"``) the extractor first appends, per arm, the differences sub-goal − TCP,
right hand − TCP, left hand − TCP and tube centre − TCP (:data:`RELATIVE_FIELDS`): the quantities the
expert's tracking acts on, which the raw world-frame observation would make the network subtract at
millimetre precision. ``inputs`` narrows what the network sees to some observation fields (and the
relative features of the arms among them): a learner that sees the whole scene can key its actions on
quantities its teacher ignores (the worker's posture, the other arm) and drift off in new scenes
(Secure-v0, ``baselines/README.md``). The model also records its env ``control_mode``
(``srl_gym_control_mode``), which ``srl-gym evaluate`` uses.

Commands::

    srl-gym collect --policy expert --env srl_gym/Reach-v0 --episodes 100 --seed 0 --out runs/ds/reach
    srl-gym bc --dataset runs/ds/reach --batches 20000 --seed 0 --out runs/bc_reach.zip
    srl-gym dagger --env srl_gym/Reach-v0 --rounds 5 --episodes-per-round 20 --seed 0 \
        --out runs/dagger_reach.zip
    srl-gym evaluate --policy runs/bc_reach.zip --env srl_gym/Reach-v0 --episodes 100 --seed 10000

Python::

    from srl_gym import datasets, imitation
    model, losses = imitation.behaviour_cloning(datasets.load("runs/ds/reach"), "srl_gym/Reach-v0")
    result = imitation.dagger("srl_gym/Reach-v0", rounds=5, episodes_per_round=20, beta=0.5)
    result.model.save("runs/dagger_reach.zip")

**BC** minimises, over random minibatches of (observation, expert action) pairs, either the mean squared
error of the policy's Gaussian mean (``loss="mse"``, the default) or the negative log-likelihood of the
expert action under the policy's Gaussian (``loss="nll"``, which also fits the state-independent log std).

**DAgger** is exact: the expert (``srl_gym.ExpertPolicy``, which reads the observation only) is stepped on
*every* observation the mixture visits, in order, so each visited observation gets the expert's action as
its label. In round ``i`` the mixture lets the expert act with probability ``beta_i`` per step and the
learner otherwise; the labelled steps join the aggregate dataset and the learner is trained further on
all of it. Round 0 uses ``beta_0`` (1 with the default schedule ``beta_i = 0.5 ** i``: pure expert
data; while there is no learner yet, i.e. without an initial dataset or model, the expert acts). Episode
``k`` overall is ``env.reset(seed=seed + k)`` with a fresh ``ExpertPolicy(env, seed=seed + k)``, as in
:func:`srl_gym.datasets.collect`.

*Memoryless labels* (``memoryless_stages``): the expert carries state from step to step (its own chain of
IK solutions, its orientation schedule, its plans), so on a state the learner reached its label can
depend on a history the observation does not hold. Measured on the learner's own Trace-v0 trajectories:
the translation channels agree between a persistent expert and one reset before every label, but the
rotation and swivel channels differ by 0.6–0.9 RMS (saturated: the persistent expert pulls back to its own
posture), which no function of the observation can fit. In the listed stages the labelling expert is
reset before each label, which makes the label a function of the observation alone (the expert traces
as well so: 5/5 episodes, 3–5 mm); stages that follow a plan (approach, secure) keep its memory.

*Posture labels* (``expert_options={"options": {"orientation_catch_up": 0.01}}``): a memoryless label
says "keep the present orientation" where the tracer's schedule is not reachable within one smooth
step, so a learner whose tool drifted off the schedule is never led back; on its own Trace-v0 rollouts
the tool drifted ~0.6 (rot6) in the first stage, the arm then wound J2 through the shoulder
singularity and lost the hand. The labelling expert's ``orientation_catch_up`` (rad per step) turns
the label toward the schedule instead (docs/expert.md, *Labelling options*).

*Approach labels* (``expert_options={"approach_from_observation": True, "seed": 0}``): the approach
follows a trajectory planned once, timed from rest, so its label at a state depends on the plan's hidden
time and on the route the seeded planner drew (measured on Secure-v0: from the same start and nearly the
same goal, 20 episode seeds gave routes whose midpoints differ by 0.25–0.32 m, over the worker's
shoulder, in front of it or below), and an expert reset before each label commands the first step of a
trajectory at rest (|label| 0.005 against 0.3 on the demonstrations). With that option the expert
re-plans from the observed joint targets with its RNG at its seed in every step and commands one
velocity-limited step along the new path, and descends and closes by the observed distance to the grasp
point: the label is a function of the observation (with ``memoryless_stages`` covering the stage).

*Gradient steps*: ``batches_per_round`` is a floor; with ``epochs_per_round`` each round trains at least
that many passes over the whole aggregate, so the fit keeps up with the growing data.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.preprocessing import preprocess_obs
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from srl_gym.evaluate import CONTROL_MODE_ATTRIBUTE

#: Losses of :func:`behaviour_cloning`.
LOSSES = ("mse", "nll")

#: Smallest standard deviation used to normalise an observation component (constant components of the
#: training data would otherwise be divided by ~0 and blow up at test time).
MIN_STD = 1e-2


#: The relative 3-D features of :class:`NormalizingExtractor` (``features="relative"``): per arm, (point, TCP)
#: pairs of observation fields whose difference ``point − TCP`` is appended to the observation. They make
#: the expert's map simple (its sub-goal tracking is a function of ``goal − TCP``), where the raw
#: observation would need the network to subtract two world positions at millimetre precision.
RELATIVE_FIELDS = tuple(
    (point, f"{arm}/tool_pos")
    for arm in ("main", "secondary")
    for point in (f"goal/{arm}", "avatar/hand_pos/right", "avatar/hand_pos/left", "tube/pos")
)

#: Feature sets of :func:`make_model`: the observation alone, with the relative features appended, or with
#: those and the kinematic ones (:func:`kinematic_chain`).
FEATURES = ("raw", "relative", "kinematic")


#: Rz(θ) = fixed + cos θ · cos-part + sin θ · sin-part, as (4, 4) homogeneous matrices.
_RZ_PARTS = torch.tensor(
    [
        [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
        [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
        [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
    ],
    dtype=torch.float64,
)


def kinematic_chain(layout: dict[str, tuple[int, int]]) -> dict[str, Any]:
    """The constants of the ``"kinematic"`` features: the Gen3's fixed joint origins (each joint turns
    about its child frame's z) and tool transform, read off ``srl_gym.Gen3`` and checked against its
    forward kinematics, and per arm the observation offsets of ``q_sincos``, ``q_limited``,
    ``tool_rot6``, ``joint_target`` and its sub-goal.

    The features (:func:`with_kinematic`), per arm: the TCP of the observed joint targets minus the
    measured TCP (the PID's lag, which the ``ee_delta`` action is relative to: docs/action.md), and the
    sub-goal minus that TCP. Measured on a DAgger learner's Trace-v0 states, the lag (median 2 mm, p90
    5 mm, as large as the expert's 1–2 mm steps) takes the residual of a linear fit of the expert's
    translation label from 1.7–2.4 mm to 0.6–1.9 mm; the raw observation would leave the network to
    learn 7-joint forward kinematics at millimetre precision.
    """
    from srl_gym import _core

    gen3 = _core.Gen3()
    links = gen3.link_poses(np.zeros(7))
    joints = [np.linalg.inv(links[i]) @ links[i + 1] for i in range(7)]
    tool = np.linalg.inv(links[7]) @ gen3.forward_kinematics(np.zeros(7))
    chain = {"joints": np.stack(joints).tolist(), "tool": tool.tolist()}
    q = np.random.default_rng(0).uniform(-2.0, 2.0, (4, 7))
    got = _forward_kinematics(torch.as_tensor(q), {k: torch.as_tensor(v) for k, v in chain.items()}).numpy()
    want = np.stack([gen3.forward_kinematics(x) for x in q])
    if not np.allclose(got, want, atol=1e-9):
        raise RuntimeError("the Gen3 chain read off link_poses does not reproduce forward_kinematics")
    fields = ("q_sincos", "q_limited", "tool_pos", "tool_rot6", "joint_target")
    chain["arms"] = [
        [layout[f"{arm}/{f}"][0] for f in fields] + [layout[f"goal/{arm}"][0]]
        for arm in ("main", "secondary")
    ]
    return chain


def _forward_kinematics(q: torch.Tensor, chain: dict[str, Any]) -> torch.Tensor:
    """(batch, 4, 4) base-frame TCP poses of float64 joint angles ``q`` (batch, 7): the product
    ``O_1 Rz(q_1) … O_7 Rz(q_7) · tool``, taken pairwise (few tensor operations: it runs every step)."""
    joints = torch.as_tensor(chain["joints"], dtype=torch.float64)
    tool = torch.as_tensor(chain["tool"], dtype=torch.float64)
    fixed, cos, sin = _RZ_PARTS
    rz = fixed + torch.cos(q)[..., None, None] * cos + torch.sin(q)[..., None, None] * sin
    # factors O_j Rz(q_j), the last one with the tool: 8 → pairwise products down to one
    factors = joints @ rz
    factors = torch.cat([factors, tool.expand(len(q), 1, 4, 4)], 1)
    while factors.shape[1] > 1:
        factors = factors[:, 0::2] @ factors[:, 1::2]
    return factors[:, 0]


def _kinematic_index(arms: Sequence[Sequence[int]]) -> dict[str, torch.Tensor]:
    """Gather indices (arms stacked) of the observation entries :func:`with_kinematic` reads."""
    rows: dict[str, list[list[int]]] = {
        k: [] for k in ("sin", "cos", "limited", "target", "tool", "rot6", "goal")
    }
    for sincos, limited, tool_pos, rot6, target, goal in arms:
        rows["sin"].append(list(range(sincos, sincos + 8, 2)))
        rows["cos"].append(list(range(sincos + 1, sincos + 8, 2)))
        rows["limited"].append(list(range(limited, limited + 3)))
        rows["target"].append(list(range(target, target + 7)))
        rows["tool"].append(list(range(tool_pos, tool_pos + 3)))
        rows["rot6"].append(list(range(rot6, rot6 + 6)))
        rows["goal"].append(list(range(goal, goal + 3)))
    return {k: torch.tensor(v) for k, v in rows.items()}


def with_kinematic(observations: torch.Tensor, chain: dict[str, Any]) -> torch.Tensor:
    """The 12 kinematic features of :func:`kinematic_chain` (per arm: TCP(joint targets) − TCP, sub-goal
    − TCP(joint targets)), computed in float64, returned in the observations' dtype."""
    index = chain.get("index") or _kinematic_index(chain["arms"])
    obs = observations.double()
    n, arms = len(obs), len(index["sin"])
    q = torch.empty(arms, n, 7, dtype=torch.float64)
    q[..., 0::2] = torch.atan2(obs[:, index["sin"]], obs[:, index["cos"]]).transpose(0, 1)  # J1 J3 J5 J7
    q[..., 1::2] = obs[:, index["limited"]].transpose(0, 1)
    both = torch.cat([q, obs[:, index["target"]].transpose(0, 1)])  # measured, then commanded, per arm
    poses = _forward_kinematics(both.reshape(-1, 7), chain).view(2, arms, n, 4, 4)
    measured, commanded = poses[0], poses[1]
    rot6 = obs[:, index["rot6"]].transpose(0, 1)
    x, y = rot6[..., :3], rot6[..., 3:]
    world_tool = torch.stack([x, y, torch.linalg.cross(x, y)], -1)
    world_from_base = world_tool @ measured[..., :3, :3].transpose(-1, -2)
    lag = (world_from_base @ (commanded[..., :3, 3] - measured[..., :3, 3]).unsqueeze(-1)).squeeze(-1)
    goal = (obs[:, index["goal"]] - obs[:, index["tool"]]).transpose(0, 1) - lag
    return torch.cat([lag, goal], -1).transpose(0, 1).reshape(n, 6 * arms).to(observations.dtype)


def relative_indices(layout: dict[str, tuple[int, int]]) -> list[list[int]]:
    """``[[point_start, tcp_start], ...]`` of :data:`RELATIVE_FIELDS` in an observation layout
    (``env.unwrapped.observation_layout``; the two hands are the halves of ``avatar/hand_pos``)."""

    def start(name: str) -> int:
        if name.startswith("avatar/hand_pos/"):
            return layout["avatar/hand_pos"][0] + (0 if name.endswith("right") else 3)
        return layout[name][0]

    return [[start(point), start(tcp)] for point, tcp in RELATIVE_FIELDS]


def with_relative(observations: torch.Tensor, pairs: torch.Tensor) -> torch.Tensor:
    """``observations`` (batch, dim) with ``obs[p:p+3] − obs[t:t+3]`` appended for each ``(p, t)`` row of
    ``pairs`` (the features :class:`NormalizingExtractor` normalises)."""
    if len(pairs) == 0:
        return observations
    offsets = torch.arange(3, device=observations.device)
    points = observations[:, (pairs[:, :1] + offsets).flatten()]
    tcps = observations[:, (pairs[:, 1:] + offsets).flatten()]
    return torch.cat([observations, points - tcps], dim=1)


class NormalizingExtractor(BaseFeaturesExtractor):
    """Flattens the observation, appends the relative features ``obs[p:p+3] − obs[t:t+3]`` of
    ``relative`` (none by default; :func:`relative_indices`) and normalises the result,
    ``clip((x − mean) / std, ±clip)``, with fixed statistics.

    Args:
        observation_space: the flat ``Box`` observation space.
        mean: per-feature mean (default 0); observation dim + 3 per relative pair.
        std: per-feature standard deviation (default 1; floored at :data:`MIN_STD`).
        clip: bound of the normalised values.
        relative: ``[point_start, tcp_start]`` pairs of 3-vectors to subtract (models saved before the
            relative features have none and load unchanged).
        kinematics: :func:`kinematic_chain`'s constants to append the 12 kinematic features after the
            relative ones (``None``: none; older models load unchanged).
        keep: indices of the features (observation, then relative, then kinematic ones) the network
            sees, in order; empty: all (:func:`input_indices`; older models load unchanged). ``mean`` and
            ``std`` then have one entry per kept feature.
    """

    def __init__(
        self,
        observation_space: gym.spaces.Box,
        mean: Sequence[float] | None = None,
        std: Sequence[float] | None = None,
        clip: float = 10.0,
        relative: Sequence[Sequence[int]] = (),
        kinematics: dict[str, Any] | None = None,
        keep: Sequence[int] = (),
    ) -> None:
        obs_dim = int(np.prod(observation_space.shape))
        pairs = torch.as_tensor(np.asarray(relative, np.int64).reshape(-1, 2))
        if len(pairs) and (int(pairs.min()) < 0 or int(pairs.max()) + 3 > obs_dim):
            raise ValueError(f"relative pairs must index 3-vectors inside {obs_dim} entries, got {relative}")
        full = obs_dim + 3 * len(pairs) + (12 if kinematics else 0)
        kept = torch.as_tensor(np.asarray(keep, np.int64).reshape(-1))
        distinct = len(set(kept.tolist())) == len(kept)
        if len(kept) and (int(kept.min()) < 0 or int(kept.max()) >= full or not distinct):
            raise ValueError(f"keep must list distinct feature indices in 0..{full - 1}, got {list(keep)}")
        dim = len(kept) if len(kept) else full
        super().__init__(observation_space, dim)
        m = torch.zeros(dim) if mean is None else torch.as_tensor(np.asarray(mean, np.float32))
        s = torch.ones(dim) if std is None else torch.as_tensor(np.asarray(std, np.float32))
        if m.shape != (dim,) or s.shape != (dim,):
            raise ValueError(
                f"mean and std must have {dim} components, got {tuple(m.shape)} and {tuple(s.shape)}"
            )
        self.register_buffer("pairs", pairs, persistent=False)
        self.register_buffer("kept", kept, persistent=False)
        self.register_buffer("mean", m)
        self.register_buffer("std", s.clamp_min(MIN_STD))
        self.clip = float(clip)
        # the chain as tensors once (not in the state dict: it comes from the saved kwargs)
        self.kinematics = (
            None
            if not kinematics
            else {
                "joints": torch.as_tensor(np.asarray(kinematics["joints"], np.float64)),
                "tool": torch.as_tensor(np.asarray(kinematics["tool"], np.float64)),
                "arms": [list(map(int, arm)) for arm in kinematics["arms"]],
                "index": _kinematic_index(kinematics["arms"]),
            }
        )

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Normalised features."""
        x = with_relative(observations.flatten(1), self.pairs)
        if self.kinematics:
            x = torch.cat([x, with_kinematic(observations.flatten(1), self.kinematics)], 1)
        if len(self.kept):
            x = x[:, self.kept]
        return ((x - self.mean) / self.std).clamp(-self.clip, self.clip)


def _set_threads(threads: int | None) -> None:
    if threads is not None:
        torch.set_num_threads(int(threads))


def input_indices(
    layout: dict[str, tuple[int, int]],
    inputs: Sequence[str],
    relative: Sequence[Sequence[int]],
    kinematic: bool,
) -> list[int]:
    """The feature indices (:class:`NormalizingExtractor`'s ``keep``) of the observation fields
    ``inputs`` (names of ``layout``), followed by the relative features of the arms whose TCP field is
    among them (``relative``: :func:`relative_indices`'s pairs: sub-goal, both hands and the tube minus
    that TCP, whether or not those points are inputs themselves: where the worker's hands are relative
    to the tool matters near them) and the kinematic ones (``kinematic``). Raises ``ValueError`` naming
    an unknown field and the known ones."""
    unknown = [name for name in inputs if name not in layout]
    if unknown or not inputs:
        raise ValueError(
            f"inputs must name observation fields, got {list(inputs)!r}; the fields are {sorted(layout)}"
        )
    starts = {layout[name][0] for name in inputs}
    keep = sorted({i for name in inputs for i in range(*layout[name])})
    obs_dim = max(b for _, b in layout.values())
    keep += [obs_dim + 3 * k + j for k, (_, tcp) in enumerate(relative) if tcp in starts for j in range(3)]
    if kinematic:
        keep += list(range(obs_dim + 3 * len(relative), obs_dim + 3 * len(relative) + 12))
    return keep


def make_model(
    env_id: str,
    observations: np.ndarray,
    control_mode: str = "joint_delta",
    net_arch: Sequence[int] = (256, 256),
    log_std_init: float = -1.0,
    seed: int = 0,
    features: str = "relative",
    inputs: Sequence[str] | None = None,
    **ppo_kwargs: Any,
) -> PPO:
    """A fresh PPO model for ``gymnasium.make(env_id, control_mode=...)`` whose features extractor appends
    the relative features (``features="relative"``, :data:`RELATIVE_FIELDS`; ``"raw"``: none;
    ``"kinematic"``: those and :func:`kinematic_chain`'s) and normalises with the mean and std of
    ``observations``' features; ``inputs`` (observation field names, ``None``: all) limits the network's
    inputs to those fields and their relative features (:func:`input_indices`); ``ppo_kwargs`` go to
    ``PPO``."""
    if features not in FEATURES:
        raise ValueError(f"features must be one of {FEATURES}, got {features!r}")
    env = gym.make(env_id, control_mode=control_mode)
    layout = env.unwrapped.observation_layout
    relative = relative_indices(layout) if features != "raw" else []
    kinematics = kinematic_chain(layout) if features == "kinematic" else None
    raw = torch.as_tensor(np.asarray(observations, np.float32))
    x = with_relative(raw, torch.as_tensor(relative))
    if kinematics:
        x = torch.cat([x, with_kinematic(raw, kinematics)], 1)
    keep = [] if inputs is None else input_indices(layout, inputs, relative, kinematics is not None)
    feats = x.double().numpy()
    if keep:
        feats = feats[:, keep]
    policy_kwargs = dict(
        features_extractor_class=NormalizingExtractor,
        features_extractor_kwargs=dict(
            mean=feats.mean(0).tolist(),
            std=feats.std(0).tolist(),
            relative=relative,
            kinematics=kinematics,
            keep=keep,
        ),
        net_arch=dict(pi=list(net_arch), vf=list(net_arch)),
        log_std_init=log_std_init,
    )
    model = PPO(
        "MlpPolicy", env, policy_kwargs=policy_kwargs, seed=seed, device="cpu", verbose=0, **ppo_kwargs
    )
    env.close()
    # saved in the zip, so `srl-gym evaluate --policy model.zip` runs it in the mode it was trained in
    setattr(model, CONTROL_MODE_ATTRIBUTE, control_mode)
    return model


def _as_arrays(data: Any) -> tuple[np.ndarray, np.ndarray]:
    """(obs, actions) float32 from a Minari dataset, a dataset folder / id, or an ``(obs, actions)`` pair."""
    if isinstance(data, tuple) and len(data) == 2:
        obs, actions = (np.asarray(x, dtype=np.float32) for x in data)
    else:
        from srl_gym import datasets

        dataset = datasets.load(data) if isinstance(data, (str, os.PathLike)) else data
        obs, actions = datasets.to_arrays(dataset)
    if obs.ndim != 2 or actions.ndim != 2 or len(obs) != len(actions) or len(obs) == 0:
        raise ValueError(
            f"need (steps, obs_dim) observations and (steps, act_dim) actions with steps >= 1, "
            f"got {obs.shape} and {actions.shape}"
        )
    return obs, actions


def _action_mean(policy: Any, obs: torch.Tensor) -> torch.Tensor:
    """The Gaussian mean of an SB3 ``ActorCriticPolicy`` (what ``get_distribution`` computes, without
    the distribution objects and the value branch)."""
    features = policy.pi_features_extractor(preprocess_obs(obs, policy.observation_space))
    return policy.action_net(policy.mlp_extractor.forward_actor(features))


def behaviour_cloning(
    data: Any,
    env_id: str,
    control_mode: str = "joint_delta",
    loss: str = "mse",
    batches: int = 10_000,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    net_arch: Sequence[int] = (256, 256),
    seed: int = 0,
    threads: int | None = 1,
    model: PPO | None = None,
    features: str = "relative",
    final_learning_rate: float | None = None,
    channel_weights: Sequence[float] | None = None,
    fixed_actions: dict[Any, float] | None = None,
    inputs: Sequence[str] | None = None,
) -> tuple[PPO, list[float]]:
    """Fits a PPO policy to (observation, expert action) pairs by supervised learning.

    Args:
        data: a ``minari.MinariDataset``, a dataset folder or Minari id (:func:`srl_gym.datasets.load`), or
            an ``(observations, actions)`` pair of arrays.
        env_id: the env the model is for (spaces; ``gymnasium.make(env_id, control_mode=control_mode)``).
        control_mode: the env's control mode (the actions' meaning).
        loss: ``"mse"`` on the Gaussian mean or ``"nll"`` (negative log-likelihood).
        batches: number of gradient steps.
        batch_size: minibatch size (each epoch visits every pair once, in a seeded random order).
        learning_rate: Adam step size.
        net_arch: hidden layers of the policy (and value) network of a new model.
        seed: seeds the model's initialisation and the minibatch order.
        threads: ``torch.set_num_threads`` (``None`` leaves it).
        model: continue training this model (its normalisation is kept) instead of making a new one.
        features: the new model's feature set (:data:`FEATURES`; see :func:`make_model`).
        final_learning_rate: if given, the step size falls from ``learning_rate`` to this along a
            cosine over the ``batches`` steps (settles the fit at the end of each DAgger round).
        channel_weights: ``"mse"`` only: one weight per action channel (default all 1), e.g. to stress
            the orientation channels, whose small errors turn into posture drift.
        fixed_actions: ``{channel: value}``: those channels of the policy's mean are set to the constant
            value (their output weights zeroed, the bias set) and left out of the loss, e.g. the main
            arm holding still with its gripper closed while the secondary arm approaches in Secure-v0
            (``{0: 0, …, 6: 0, 7: 1}`` in ``joint_delta``), as ``baselines/train.py``'s ``fixed_actions``.
        inputs: the observation fields a new model's network sees (``None``: all; see :func:`make_model`).

    Returns:
        The model and the loss of every gradient step.
    """
    if loss not in LOSSES:
        raise ValueError(f"loss must be one of {LOSSES}, got {loss!r}")
    if batches < 1 or batch_size < 1:
        raise ValueError(f"batches and batch_size must be >= 1, got {batches} and {batch_size}")
    _set_threads(threads)
    obs, actions = _as_arrays(data)
    if model is None:
        model = make_model(env_id, obs, control_mode, net_arch, seed=seed, features=features, inputs=inputs)
    policy = model.policy
    if obs.shape[1:] != policy.observation_space.shape or actions.shape[1:] != policy.action_space.shape:
        raise ValueError(
            f"data shapes {obs.shape[1:]} / {actions.shape[1:]} do not match the model's spaces "
            f"{policy.observation_space.shape} / {policy.action_space.shape}"
        )
    obs_t, act_t = torch.as_tensor(obs), torch.as_tensor(actions)
    weights = torch.ones(actions.shape[1])
    if channel_weights is not None:
        weights = torch.as_tensor(np.asarray(channel_weights, np.float32))
        if weights.shape != (actions.shape[1],) or bool((weights < 0).any()):
            raise ValueError(
                f"channel_weights must be {actions.shape[1]} values >= 0, got {list(channel_weights)}"
            )
    fixed = {int(k): float(v) for k, v in (fixed_actions or {}).items()}
    if fixed:
        bad = [k for k in fixed if not 0 <= k < actions.shape[1]]
        if bad:
            raise ValueError(f"fixed_actions channels {bad} are outside 0..{actions.shape[1] - 1}")
        weights[list(fixed)] = 0.0  # no gradient reaches their rows, which keep the constants
        with torch.no_grad():
            for k, v in fixed.items():
                policy.action_net.weight[k].zero_()
                policy.action_net.bias[k].fill_(v)
    generator = torch.Generator().manual_seed(seed)
    optimizer = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    low = learning_rate if final_learning_rate is None else float(final_learning_rate)
    policy.set_training_mode(True)
    losses: list[float] = []
    order = torch.randperm(len(obs), generator=generator)
    cursor = 0
    for step in range(batches):
        if low != learning_rate:
            cosine = 0.5 * (1.0 + np.cos(np.pi * step / max(batches - 1, 1)))
            for group in optimizer.param_groups:
                group["lr"] = low + (learning_rate - low) * cosine
        if cursor >= len(order):
            order, cursor = torch.randperm(len(obs), generator=generator), 0
        idx = order[cursor : cursor + batch_size]
        cursor += batch_size
        if loss == "mse":
            mean = _action_mean(policy, obs_t[idx])
            value = (weights * (mean - act_t[idx]) ** 2).mean()
        else:
            _, log_prob, _ = policy.evaluate_actions(obs_t[idx], act_t[idx])
            value = -log_prob.mean()
        optimizer.zero_grad()
        value.backward()
        optimizer.step()
        losses.append(float(value.detach()))
    policy.set_training_mode(False)
    return model, losses


def _beta_schedule(beta: float | Sequence[float] | Callable[[int], float], rounds: int) -> list[float]:
    if callable(beta):
        values = [float(beta(i)) for i in range(rounds)]
    elif isinstance(beta, (int, float)):
        values = [float(beta) ** i for i in range(rounds)]
    else:
        values = [float(b) for b in beta]
        if len(values) != rounds:
            raise ValueError(f"beta has {len(values)} values for {rounds} rounds")
    bad = [b for b in values if not 0.0 <= b <= 1.0]
    if bad:
        raise ValueError(f"every beta must be in [0, 1], got {bad}")
    return values


@dataclass
class DaggerResult:
    """What :func:`dagger` returns: the learner, the aggregate dataset and one record per round."""

    #: the trained PPO model.
    model: PPO
    #: every labelled observation (initial data first, then the rounds' visited observations in order).
    observations: np.ndarray
    #: the expert's action for each row of ``observations``.
    labels: np.ndarray
    #: per round: round, beta, seeds, steps, dataset_size, expert_steps, success_rate, mean_return, loss.
    rounds: list[dict[str, Any]] = field(default_factory=list)


def _mixture_episode(
    env: gym.Env,
    expert: Any,
    model: PPO | None,
    beta: float,
    seed: int,
    rng: np.random.Generator,
    options: dict[str, Any] | None = None,
    memoryless_stages: frozenset[int] = frozenset(),
    context: dict[int, Any] | None = None,
) -> tuple[list[np.ndarray], list[np.ndarray], int, float, bool]:
    """One episode of the beta-mixture; (visited obs, expert labels, expert steps, return, success).
    In ``memoryless_stages`` the expert is reset before each label (a function of the observation);
    in the stages of ``context`` its policy acts and nothing is labelled."""
    obs, info = env.reset(seed=seed, options=options)
    visited, labels, expert_steps, ret, done = [], [], 0, 0.0, False
    while not done:
        if context and int(info["stage"]) in context:
            action = context[int(info["stage"])].predict(obs, deterministic=True)[0]
            obs, reward, terminated, truncated, info = env.step(action)
            ret += float(reward)
            done = terminated or truncated
            continue
        if int(info["stage"]) in memoryless_stages:
            expert.reset()
        label = expert.predict(obs)[0]  # stepped on every visited observation: exact online labels
        visited.append(np.asarray(obs, np.float32))
        labels.append(np.asarray(label, np.float32))
        if model is None or rng.random() < beta:
            action, expert_steps = label, expert_steps + 1
        else:
            action = model.predict(obs, deterministic=True)[0]
        obs, reward, terminated, truncated, info = env.step(action)
        ret += float(reward)
        done = terminated or truncated
    return visited, labels, expert_steps, ret, bool(info.get("is_success", False))


def dagger(
    env_id: str,
    expert: Any = None,
    rounds: int = 5,
    episodes_per_round: int = 10,
    beta: float | Sequence[float] | Callable[[int], float] = 0.5,
    control_mode: str = "joint_delta",
    initial_data: Any = None,
    batches_per_round: int = 2_000,
    seed: int = 0,
    threads: int | None = 1,
    model: PPO | None = None,
    on_round: Callable[[dict[str, Any], PPO], bool | None] | None = None,
    reset_options: dict[str, Any] | Sequence[dict[str, Any] | None] | None = None,
    memoryless_stages: Sequence[int] = (),
    epochs_per_round: float = 0.0,
    expert_options: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    context: dict[int, Any] | None = None,
    **bc_kwargs: Any,
) -> DaggerResult:
    """Exact DAgger with the expert labelling every visited observation online.

    Args:
        env_id: env to run (``gymnasium.make(env_id, control_mode=control_mode)``).
        expert: an ``srl_gym.ExpertPolicy`` for that env (reset before each episode); ``None`` makes a
            fresh ``ExpertPolicy(env, seed=episode_seed)`` per episode.
        rounds: number of collect-and-train rounds.
        episodes_per_round: episodes collected per round.
        beta: probability that the expert acts: a float ``p`` for ``beta_i = p ** i``, one value per
            round, or a function of the round index.
        control_mode: the env's control mode.
        initial_data: optional BC data to start from (anything :func:`behaviour_cloning` accepts).
        batches_per_round: gradient steps after each round (on the whole aggregate).
        seed: first episode seed; also seeds the mixture's coin flips and the training.
        threads: ``torch.set_num_threads``.
        model: a model to continue from (its normalisation is kept).
        on_round: called after each round's training with the round's record and the model (to
            evaluate or checkpoint the learner; keys it adds to the record are kept); returning
            ``False`` ends the run after that round (a wall-clock budget).
        reset_options: ``env.reset(options=...)`` of every episode, e.g. ``{"stage": 3}`` to start each
            one at a later stage, or a list whose entry ``k % len`` episode ``k`` uses (a curriculum
            that mixes stage starts, so that late stages get labels before the learner reaches them).
        memoryless_stages: stages (1…8, ``info["stage"]``) in which the expert is reset before each
            label, so that the label depends on the observation alone (module doc, *memoryless labels*).
        epochs_per_round: each round trains at least this many passes over the aggregate
            (``ceil(epochs × size / batch_size)`` steps when more than ``batches_per_round``).
        expert_options: keywords of the per-episode ``ExpertPolicy`` (``expert=None``), e.g.
            ``{"approach_from_observation": True, "seed": 0}``: approach labels that are a function of
            the observation, from one planner seed for every episode (module doc, *approach labels*);
            ``seed`` there replaces the episode seed; ``{"options": {"orientation_catch_up": 0.01}}``:
            tracing labels that lead a drifted tool back (module doc, *posture labels*).
        env_kwargs: further ``gymnasium.make`` keywords of the env the mixture runs in, e.g.
            ``{"perturbation": "mild"}`` to learn from perturbed episodes (the expert reads the same
            perturbed observations and knows the configured sensor model, as when it acts alone).
        context: ``{stage: policy}``: stages that fixed policies (SB3-style ``predict``) act in, unlabelled
            and untrained, e.g. earlier and later skills of a chain, so that the learner is trained on
            the states the skill before it leaves (``Assembly-v0``'s tracing after a learned grasp).
        bc_kwargs: further :func:`behaviour_cloning` arguments (loss, batch_size, learning_rate, net_arch,
            features, final_learning_rate, fixed_actions, inputs).
    """
    from srl_gym.expert import ExpertPolicy

    if rounds < 1 or episodes_per_round < 1:
        raise ValueError(f"rounds and episodes_per_round must be >= 1, got {rounds} and {episodes_per_round}")
    betas = _beta_schedule(beta, rounds)
    if epochs_per_round < 0:
        raise ValueError(f"epochs_per_round must be >= 0, got {epochs_per_round}")
    if expert is not None and expert_options:
        raise ValueError("expert_options configure the per-episode experts: pass them with expert=None")
    stages = frozenset(int(k) for k in memoryless_stages)
    if not stages <= frozenset(range(1, 9)):
        raise ValueError(f"memoryless_stages must be stages 1..8, got {sorted(stages)}")
    if context and not set(context) <= set(range(1, 9)):
        raise ValueError(f"context must map stages 1..8 to policies, got stages {sorted(context)}")
    batch_size = int(bc_kwargs.get("batch_size", 256))
    options = list(reset_options) if isinstance(reset_options, (list, tuple)) else [reset_options]
    if not options:
        raise ValueError("reset_options must not be an empty list")

    def steps_for(size: int) -> int:
        return max(batches_per_round, int(np.ceil(epochs_per_round * size / batch_size)))

    _set_threads(threads)
    rng = np.random.default_rng(seed)
    obs_parts, label_parts = [], []
    if initial_data is not None:
        o, a = _as_arrays(initial_data)
        obs_parts.append(o)
        label_parts.append(a)
        model, _ = behaviour_cloning(
            (o, a),
            env_id,
            control_mode,
            batches=steps_for(len(o)),
            seed=seed,
            threads=None,
            model=model,
            **bc_kwargs,
        )
    env = gym.make(env_id, control_mode=control_mode, **(env_kwargs or {}))
    history: list[dict[str, Any]] = []
    episode = 0
    try:
        for i, b in enumerate(betas):
            seeds, steps, expert_steps, returns, successes = [], 0, 0, [], []
            for _ in range(episodes_per_round):
                ep_seed = seed + episode
                episode += 1
                if expert is None:
                    ep_expert = ExpertPolicy(env, **{"seed": ep_seed, **(expert_options or {})})
                else:
                    ep_expert = expert
                    ep_expert.reset()
                visited, labels, n_expert, ret, success = _mixture_episode(
                    env,
                    ep_expert,
                    model,
                    b,
                    ep_seed,
                    rng,
                    options[(episode - 1) % len(options)],
                    stages,
                    context,
                )
                if visited:  # an episode may end inside the context's stages
                    obs_parts.append(np.stack(visited))
                    label_parts.append(np.stack(labels))
                seeds.append(ep_seed)
                steps += len(visited)
                expert_steps += n_expert
                returns.append(ret)
                successes.append(success)
            all_obs, all_labels = np.concatenate(obs_parts), np.concatenate(label_parts)
            model, losses = behaviour_cloning(
                (all_obs, all_labels),
                env_id,
                control_mode,
                batches=steps_for(len(all_obs)),
                seed=seed + i,
                threads=None,
                model=model,
                **bc_kwargs,
            )
            history.append(
                {
                    "round": i,
                    "beta": b,
                    "seeds": seeds,
                    "steps": steps,
                    "expert_steps": expert_steps,
                    "dataset_size": len(all_obs),
                    "batches": len(losses),
                    "success_rate": float(np.mean(successes)),
                    "mean_return": float(np.mean(returns)),
                    "loss": float(np.mean(losses[-min(len(losses), 100) :])),
                }
            )
            if on_round is not None and on_round(history[-1], model) is False:
                break
    finally:
        env.close()
    assert model is not None  # every round trains one
    return DaggerResult(model, np.concatenate(obs_parts), np.concatenate(label_parts), history)


def run_bc(args: argparse.Namespace) -> int:
    """``srl-gym bc``: trains on a dataset and saves the model."""
    from srl_gym import datasets

    ds = datasets.load(args.dataset)
    spec = ds.env_spec
    env_id = args.env or spec.id
    control_mode = (spec.kwargs or {}).get("control_mode", "joint_delta")
    model, losses = behaviour_cloning(
        ds,
        env_id,
        control_mode,
        args.loss,
        args.batches,
        args.batch_size,
        args.lr,
        seed=args.seed,
        threads=args.threads,
        features=args.features,
    )
    model.save(args.out)
    print(
        f"BC on {ds.total_steps} steps, {args.batches} batches: loss {losses[0]:.4g} -> {losses[-1]:.4g}; "
        f"wrote {args.out}"
    )
    return 0


def run_dagger(args: argparse.Namespace) -> int:
    """``srl-gym dagger``: runs DAgger and saves the model."""
    result = dagger(
        args.env,
        None,
        args.rounds,
        args.episodes_per_round,
        args.beta,
        args.control_mode,
        args.dataset,
        args.batches_per_round,
        args.seed,
        args.threads,
        features=args.features,
    )
    result.model.save(args.out)
    for r in result.rounds:
        print(
            f"round {r['round']}: beta {r['beta']:.3f}, {r['steps']} steps, dataset {r['dataset_size']}, "
            f"success {100 * r['success_rate']:.0f} %, loss {r['loss']:.4g}"
        )
    print(f"wrote {args.out}")
    return 0
