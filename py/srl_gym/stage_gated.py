"""A stage-gated composite of learned policies: each step goes to the sub-policy trained for the stage
the observation shows (its ``stage/one_hot`` field), e.g. the ``Reach-v0`` learner for stages 1–2, the
``Trace-v0`` learner for 3–6 and the ``Secure-v0`` learner for 7–8 on ``Assembly-v0``: skill chaining,
where each skill was learned on its own sub-task env.

Saved as a JSON manifest beside (or relative to) its model zips::

    {"format": "srl_gym.stage_gated/1", "control_mode": "ee_delta",
     "stages": {"1-2": "dagger-ee_reach_s0.zip", "3-6": "dagger-ee_trace_s0.zip", "7-8": "..."}}

``srl-gym evaluate --policy composite.json`` and ``baselines/evaluate.py`` load it like a model zip.
Every stage 1…8 must map to exactly one model, and every model must act in the manifest's control mode.
Instead of a zip a stage may name ``"hold"`` (:class:`HoldPolicy`: the arms keep their targets and
grippers, as the expert does in stage 1, while the worker squats, and in stage 8, while both arms hold
the tube and the worker lets go; ``joint_delta`` and ``ee_delta`` only)
or ``"teacher:NAME"`` (a scripted teacher of :mod:`srl_gym.teachers`). :func:`stage_entries` and
:func:`load_stage_policies` read such a stage map on its own, e.g. as the fixed skills around a learner
(``baselines/imitate.py``'s ``context``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from .policy import ObservationPolicy

#: The manifest's ``format`` value.
FORMAT = "srl_gym.stage_gated/1"

#: The manifest entry for :class:`HoldPolicy` instead of a model zip.
HOLD = "hold"

#: Control modes in which a zero arm command holds the arm (the targets stay where they are).
HOLD_MODES = ("joint_delta", "ee_delta")


class HoldPolicy(ObservationPolicy):
    """Holds both arms: zero arm channels (in ``joint_delta`` and ``ee_delta`` the joint targets stay),
    each gripper commanded to the state the observation shows.

    Args:
        layout: the env's ``observation_layout``.
    """

    def __init__(self, layout: dict[str, tuple[int, int]]) -> None:
        self._grippers = (layout["main/gripper"][0], layout["secondary/gripper"][0])

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The holding action of one observation (gripper channels −1 open … +1 closed)."""
        action = np.zeros(16, np.float32)
        for channel, index in zip((7, 15), self._grippers, strict=True):
            action[channel] = 2.0 * float(obs[index]) - 1.0
        return action


def _stage_range(key: str) -> list[int]:
    """``"3-6"`` → [3, 4, 5, 6]; ``"7"`` → [7]; anything else (or outside 1…8) raises ``ValueError``."""
    lo, sep, hi = key.partition("-")
    try:
        first, last = int(lo), int(hi if sep else lo)
    except ValueError:
        raise ValueError(f"stage key {key!r} must be 'k' or 'k-m' with stages 1..8") from None
    if not 1 <= first <= last <= 8:
        raise ValueError(f"stage key {key!r} must be 'k' or 'k-m' with 1 <= k <= m <= 8")
    return list(range(first, last + 1))


def read_manifest(path: str | Path) -> dict[str, Any]:
    """The manifest at ``path``, checked (format, control mode, every stage mapped once), with each
    model path made absolute (relative ones are taken from the manifest's folder)."""
    path = Path(path)
    try:
        manifest = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not a readable stage-gated manifest ({e})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise ValueError(f"{path}: 'format' must be {FORMAT!r}")
    mode = manifest.get("control_mode")
    if not isinstance(mode, str):
        raise ValueError(f"{path}: 'control_mode' must name the env control mode the models act in")
    by_stage = stage_entries(manifest.get("stages"), path.parent, str(path))
    missing = sorted(set(range(1, 9)) - set(by_stage))
    if missing:
        raise ValueError(f"{path}: stages {missing} have no model")
    return {"format": FORMAT, "control_mode": mode, "by_stage": by_stage}


def stage_entries(stages: Any, base: Path, where: str) -> dict[int, str]:
    """``{stage: entry}`` of a stage map (``{"1-2": entry, "7": entry}``): each entry ``"hold"``,
    ``"teacher:NAME"`` or a model zip (made absolute, relative ones taken from ``base``). Raises
    ``ValueError`` (prefixed by ``where``) for a malformed map or a stage mapped twice."""
    if not isinstance(stages, dict) or not stages:
        raise ValueError(f"{where}: 'stages' must map stage ranges ('1-2', '7') to model zips")
    by_stage: dict[int, str] = {}
    for key, model in stages.items():
        if not isinstance(model, str):
            raise ValueError(f"{where}: stage {key!r} must name a model zip, 'hold' or 'teacher:NAME'")
        for k in _stage_range(key):
            if k in by_stage:
                raise ValueError(f"{where}: stage {k} is mapped twice")
            fixed = model == HOLD or model.startswith("teacher:")
            by_stage[k] = model if fixed else str((base / model).resolve())
    return by_stage


def load_stage_policies(by_stage: dict[int, str], env: Any, where: str) -> dict[int, Any]:
    """The policies of :func:`stage_entries`' map for ``env`` (each distinct entry loaded once); every
    model must act in the env's control mode."""
    from .evaluate import control_mode_of, load_model

    base = getattr(env, "unwrapped", env)
    env_mode = base.config.get("control_mode", "joint_delta")
    loaded: dict[str, Any] = {}
    for model in set(by_stage.values()):
        if model == HOLD:
            if env_mode not in HOLD_MODES:
                raise ValueError(f"{where}: 'hold' holds the arms in {HOLD_MODES} only, not in {env_mode!r}")
            loaded[model] = HoldPolicy(base.observation_layout)
        elif model.startswith("teacher:"):
            from .teachers import make_teacher

            loaded[model] = make_teacher(model.removeprefix("teacher:"), env)
        else:
            mode = control_mode_of(model)
            if mode is not None and mode != env_mode:
                raise ValueError(f"{where}: {model} acts in {mode!r}, the env is in {env_mode!r}")
            loaded[model] = load_model(model)
    return {k: loaded[m] for k, m in by_stage.items()}


class StageGatedPolicy:
    """SB3-style ``predict`` that hands each observation to the model of its stage.

    Args:
        models: one loaded model (anything with SB3's ``predict``) per stage 1…8.
        stage_slice: ``(start, end)`` of ``stage/one_hot`` in the observation
            (``env.unwrapped.observation_layout["stage/one_hot"]``).
    """

    def __init__(self, models: dict[int, Any], stage_slice: tuple[int, int]) -> None:
        if sorted(models) != list(range(1, 9)):
            raise ValueError(f"models must cover stages 1..8, got {sorted(models)}")
        if stage_slice[1] - stage_slice[0] != 8:
            raise ValueError(f"stage_slice must span the 8 stages, got {stage_slice}")
        self._models = models
        self._stage = slice(*stage_slice)

    @classmethod
    def load(cls, path: str | Path, env: Any) -> StageGatedPolicy:
        """The composite of the manifest at ``path`` for ``env`` (whose control mode must be the
        manifest's); each distinct zip is loaded once."""
        manifest = read_manifest(path)
        base = getattr(env, "unwrapped", env)
        env_mode = base.config.get("control_mode", "joint_delta")
        if env_mode != manifest["control_mode"]:
            raise ValueError(
                f"{path}: the models act in {manifest['control_mode']!r}, the env is in {env_mode!r}"
            )
        models = load_stage_policies(manifest["by_stage"], env, str(path))
        return cls(models, tuple(base.observation_layout["stage/one_hot"]))

    def stage_of(self, observation: np.ndarray) -> int:
        """The stage (1…8) an observation shows."""
        return int(np.argmax(observation[self._stage])) + 1

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The action of the observation's stage model, for one observation or a batch ``(n, obs)``."""
        obs = np.asarray(observation, dtype=np.float32)
        if obs.ndim == 1:
            model = self._models[self.stage_of(obs)]
            return model.predict(obs, deterministic=deterministic)[0], None
        actions = [self._models[self.stage_of(o)].predict(o, deterministic=deterministic)[0] for o in obs]
        return np.stack(actions), None
