"""Expert demonstrations as `Minari <https://minari.farama.org>`_ datasets.

Needs ``pip install "srl-gym[datasets]"`` (Minari with its HDF5 backend).

Collect (command line or Python)::

    srl-gym collect --policy expert --env srl_gym/Reach-v0 --control-mode joint_delta \\
        --episodes 100 --seed 0 --out runs/datasets/reach-expert

    >>> from srl_gym import datasets
    >>> ds = datasets.collect("srl_gym/Reach-v0", episodes=100, seed=0, out="runs/datasets/reach-expert")
    >>> ds = datasets.load("runs/datasets/reach-expert")      # or a Minari id under MINARI_DATASETS_PATH
    >>> env = ds.recover_environment()                         # gymnasium.make(ID, control_mode=MODE)
    >>> obs, actions = datasets.to_arrays(ds)                  # flat (steps, 136) / (steps, 16) for BC

Episode ``k`` is ``env.reset(seed=seed + k)`` driven by a fresh ``srl_gym.ExpertPolicy(env, seed=seed + k)``,
so each episode is a pure function of its seed and the same seeds give the same dataset. The dataset holds
per episode the observations (``T + 1`` rows), actions, rewards, terminations, truncations and, when the
env reports the same info keys at ``reset`` as at ``step`` (Minari's requirement), the infos; otherwise
infos are left out and the dataset's description says so (decided at run time from the first episode).
Its metadata holds the env spec (so ``recover_environment()`` works once ``srl_gym`` is imported), the
episode seeds, the control mode and the srl_gym / gymnasium / minari versions (``srl_gym_collection``).

Episodes are written with ``minari.create_dataset_from_buffers`` rather than ``minari.DataCollector``:
the collector's per-step buffer needs JAX (``minari[create]``), this only needs ``minari[hdf5]``.

Measured (2-core machine shared with other jobs, joint_delta, 10 episodes, seeds 0–9, expert planning and
the HDF5 write included, ``collect(..., progress=False)``): Reach-v0 12–16 episodes/s (234 steps each,
2.8–3.7 k steps/s), Trace-v0 3.1–4.2 episodes/s (≈ 1,160 steps each, 3.6–4.9 k steps/s).
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import os
import shutil
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

#: Policies ``collect`` can record.
POLICIES = ("expert",)


def _minari() -> Any:
    try:
        import minari
    except ImportError:
        raise ImportError(
            'srl_gym.datasets needs Minari with its HDF5 backend: pip install "srl-gym[datasets]" '
            '(or "minari[hdf5]>=0.5")'
        ) from None
    return minari


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


class Progress:
    """tqdm over episodes when it is installed, else a plain ``done/total`` counter on stderr."""

    def __init__(self, total: int, desc: str, enabled: bool) -> None:
        self.total, self.desc, self.n, self.bar = total, desc, 0, None
        self.enabled = enabled
        if enabled:
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, desc=desc, unit="episode", file=sys.stderr)
            except ImportError:
                self.bar = None

    def update(self) -> None:
        """One more episode done."""
        self.n += 1
        if self.bar is not None:
            self.bar.update(1)
        elif self.enabled:
            end = "\n" if self.n == self.total else ""
            print(f"\r{self.desc}: {self.n}/{self.total} episodes", end=end, file=sys.stderr, flush=True)

    def close(self) -> None:
        """Closes the bar (if tqdm drew one)."""
        if self.bar is not None:
            self.bar.close()


def _same_keys(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Whether two (nested) info dicts have the same keys, as Minari's ``record_infos`` needs."""
    if a.keys() != b.keys():
        return False
    return all(
        _same_keys(a[k], b[k]) if isinstance(a[k], dict) and isinstance(b[k], dict) else True for k in a
    )


def _stack_infos(infos: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-key arrays over an episode's infos; strings (and ``None``, as ``b""``, e.g. an optional reason)
    become fixed-width bytes, which HDF5 stores."""
    out: dict[str, Any] = {}
    for key, first in infos[0].items():
        values = [info[key] for info in infos]
        if isinstance(first, dict):
            out[key] = _stack_infos(values)
        elif any(v is None or isinstance(v, str) for v in values):
            out[key] = np.array([(v or "").encode() for v in values], dtype="S")
        else:
            out[key] = np.asarray(values)
    return out


def _run_episode(env: gym.Env, seed: int) -> tuple[Any, bool]:
    """One expert episode as a Minari ``EpisodeBuffer``, with its infos where the reset info keys equal
    every step's (Minari's condition for recording them). Returns the buffer and whether they did."""
    from minari.data_collector import EpisodeBuffer

    from srl_gym.expert import ExpertPolicy

    expert = ExpertPolicy(env, seed=seed)
    obs, info = env.reset(seed=seed)
    observations, actions, rewards, terminations, truncations, infos = [obs], [], [], [], [], [info]
    done = False
    while not done:
        action = expert.predict(obs)[0]
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        actions.append(action)
        rewards.append(float(reward))
        terminations.append(bool(terminated))
        truncations.append(bool(truncated))
        infos.append(info)
        done = terminated or truncated
    same_keys = all(_same_keys(infos[0], i) for i in infos[1:])
    buffer = EpisodeBuffer(
        id=None,
        seed=seed,
        observations=np.stack(observations),
        actions=np.stack(actions),
        rewards=rewards,
        terminations=terminations,
        truncations=truncations,
        infos=_stack_infos(infos) if same_keys else None,
    )
    return buffer, same_keys


def record_episodes(
    env_id: str, control_mode: str, seeds: list[int], on_episode: Callable[[], None] | None = None
) -> list[tuple[Any, bool]]:
    """Each seed's expert episode (env reset seed = expert seed), in order: ``(EpisodeBuffer, same info
    keys at reset and every step)``, the buffer holding the infos where they were. A pure function of
    the seeds, so any split of them recorded anywhere gives the same buffers; :func:`settle_infos` makes
    the run's infos decision over them."""
    env = gym.make(env_id, control_mode=control_mode)
    try:
        episodes = []
        for seed in seeds:
            episodes.append(_run_episode(env, seed))
            if on_episode is not None:
                on_episode()
        return episodes
    finally:
        env.close()


def settle_infos(episodes: list[tuple[Any, bool]], record_infos: bool | None) -> tuple[list[Any], bool]:
    """The buffers of :func:`record_episodes` and whether their infos are recorded: ``record_infos``, or
    where it is ``None`` the first episode's keys decide; recorded infos need every episode's keys to have
    stayed the same (``ValueError`` otherwise), unrecorded ones are dropped from every buffer."""
    record = episodes[0][1] if record_infos is None else bool(record_infos)
    if record:
        for buffer, same_keys in episodes:
            if not same_keys:
                raise ValueError(
                    f"episode seed {buffer.seed}: the info keys changed within the episode, so infos cannot "
                    "be recorded (the first episode had the same keys at reset and at every step)"
                )
        return [buffer for buffer, _ in episodes], True
    return [dataclasses.replace(buffer, infos=None) for buffer, _ in episodes], False


@contextmanager
def _datasets_root(path: Path) -> Iterator[None]:
    """Points Minari's ``MINARI_DATASETS_PATH`` at ``path`` for the duration (restored after)."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(path)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def default_dataset_id(env_id: str, control_mode: str, policy: str = "expert") -> str:
    """``srl_gym/Reach-v0``, ``joint_delta`` → ``srl_gym/reach/expert-joint_delta-v0``."""
    task = env_id.split("/")[-1].split("-")[0].lower()
    return f"srl_gym/{task}/{policy}-{control_mode.replace('_', '-')}-v0"


def collect(
    env_id: str,
    control_mode: str = "joint_delta",
    episodes: int = 10,
    seed: int = 0,
    out: str | os.PathLike[str] | None = None,
    policy: str = "expert",
    dataset_id: str | None = None,
    record_infos: bool | None = None,
    progress: bool = True,
) -> Any:
    """Records ``episodes`` expert episodes (seeds ``seed, seed + 1, ...``) as a Minari dataset.

    Args:
        env_id: a registered srl_gym id; the env is ``gymnasium.make(env_id, control_mode=control_mode)``.
        control_mode: the env's control mode (the expert acts in any of them).
        episodes: number of episodes (≥ 1).
        seed: first episode seed (also the expert's seed for that episode).
        out: dataset folder (created; must not exist yet); ``None`` stores it under Minari's root
            (``MINARI_DATASETS_PATH``, default ``~/.minari/datasets``) as ``dataset_id``, for
            ``minari.load_dataset(dataset_id)``.
        policy: ``"expert"`` (the only one for now).
        dataset_id: Minari id (default :func:`default_dataset_id`).
        record_infos: ``None`` records the infos when reset and step report the same keys, ``False``
            never, ``True`` always (``ValueError`` when the keys differ).
        progress: show a progress bar (tqdm when installed, else a counter on stderr).

    Returns:
        The ``minari.MinariDataset``.
    """
    check_collect_args(episodes, out, policy)
    seeds = [seed + k for k in range(episodes)]
    bar = Progress(episodes, f"collect {env_id}", progress)
    try:
        recorded = record_episodes(env_id, control_mode, seeds, bar.update)
    finally:
        bar.close()
    buffers, record_infos = settle_infos(recorded, record_infos)
    return write_dataset(env_id, control_mode, seeds, buffers, record_infos, out, policy, dataset_id)


def check_collect_args(episodes: int, out: str | os.PathLike[str] | None, policy: str) -> None:
    """The checks :func:`collect` makes before recording anything (Minari installed included)."""
    _minari()
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if out is not None and Path(out).exists():
        raise FileExistsError(f"dataset folder {str(out)!r} already exists; pick a new --out")


def write_dataset(
    env_id: str,
    control_mode: str,
    seeds: list[int],
    buffers: list[Any],
    record_infos: bool,
    out: str | os.PathLike[str] | None,
    policy: str = "expert",
    dataset_id: str | None = None,
) -> Any:
    """Writes the episode ``buffers`` of ``seeds`` as the Minari dataset :func:`collect` describes (same
    arguments); returns the ``minari.MinariDataset``."""
    minari = _minari()
    import srl_gym

    episodes = len(seeds)
    dataset_id = dataset_id or default_dataset_id(env_id, control_mode, policy)
    out_path = Path(out) if out is not None else None
    if out_path is not None and out_path.exists():
        raise FileExistsError(f"dataset folder {str(out_path)!r} already exists; pick a new --out")
    env = gym.make(env_id, control_mode=control_mode)
    versions = {d: _version(d) for d in ("srl-gym", "gymnasium", "minari")}
    infos_note = (
        "Infos are recorded (same keys at reset and step)."
        if record_infos
        else "Infos are NOT recorded: this srl_gym build reports different info keys at reset and at step, "
        "which Minari cannot store."
    )
    description = (
        f"{policy} demonstrations on {env_id} (control_mode={control_mode}): {episodes} episodes, "
        f"episode seeds {seeds[0]}..{seeds[-1]} (env reset seed = ExpertPolicy seed). {infos_note} "
        "Versions: " + ", ".join(f"{d} {v}" for d, v in versions.items()) + ". "
        "Import srl_gym before recover_environment()."
    )
    kwargs = dict(
        buffer=buffers,
        env=env,
        eval_env=env.spec,
        algorithm_name=f"srl_gym.ExpertPolicy ({policy})",
        author="srl_gym.datasets.collect",
        code_permalink="https://pypi.org/project/srl-gym/",
        description=description,
        requirements=[f"srl-gym=={srl_gym.__version__}"],
        data_format="hdf5",
    )
    extra = {
        "srl_gym_collection": {
            "env_id": env_id,
            "control_mode": control_mode,
            "policy": policy,
            "episode_seeds": seeds,
            "expert_seeds": seeds,
            "record_infos": bool(record_infos),
            "versions": versions,
        }
    }
    try:
        with warnings.catch_warnings():
            # Minari warns about every metadata field left empty; the one we have no value for is an e-mail.
            warnings.filterwarnings("ignore", message="`author_email` is set to None", category=UserWarning)
            if out_path is None:
                dataset = minari.create_dataset_from_buffers(dataset_id, **kwargs)
                dataset.storage.update_metadata(extra)
                return dataset
            out_path.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=out_path.parent) as tmp, _datasets_root(Path(tmp)):
                dataset = minari.create_dataset_from_buffers(dataset_id, **kwargs)
                dataset.storage.update_metadata(extra)
                shutil.move(str(Path(dataset.storage.data_path).parent), out_path)
        return load(out_path)
    finally:
        env.close()


def load(path_or_id: str | os.PathLike[str]) -> Any:
    """The ``minari.MinariDataset`` in a folder written by :func:`collect` (or its ``data/`` folder), or a
    Minari dataset id under ``MINARI_DATASETS_PATH``."""
    minari = _minari()
    import srl_gym  # noqa: F401 (registers the ids recover_environment() makes)

    path = Path(path_or_id)
    for data in (path / "data", path):
        if (data / "metadata.json").is_file():
            return minari.MinariDataset(str(data))
    try:
        return minari.load_dataset(str(path_or_id))
    except (FileNotFoundError, ValueError) as e:
        raise FileNotFoundError(
            f"{str(path_or_id)!r} is neither a dataset folder (with data/metadata.json) nor a local Minari "
            f"dataset id ({e})"
        ) from None


def to_arrays(dataset: Any) -> tuple[np.ndarray, np.ndarray]:
    """Flat ``(observations, actions)`` over every episode, one row per step (the observation each action
    was taken in; the final observation of each episode is dropped), float32."""
    obs, actions = [], []
    for episode in dataset.iterate_episodes():
        obs.append(np.asarray(episode.observations[:-1], dtype=np.float32))
        actions.append(np.asarray(episode.actions, dtype=np.float32))
    if not obs:
        raise ValueError("the dataset has no episodes")
    return np.concatenate(obs), np.concatenate(actions)
