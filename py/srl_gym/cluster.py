"""Evaluation and dataset collection over a Ray cluster (``srl-gym evaluate/collect ... --ray ADDRESS``).

The episode seeds are cut into contiguous chunks, one Ray task each (one CPU per task); each task runs its
seeds exactly as the local command does (:func:`srl_gym.evaluate.evaluate_seeds`,
:func:`srl_gym.datasets.record_episodes`), and the driver merges the chunks in seed order and builds the
summary or the dataset from them with the local code. Every episode is a pure function of its seed (the
expert resets to its seed each episode), so the result equals the local run for the same seeds: the same
JSON but for the wall-clock fields (:data:`srl_gym.evaluate.WALL_CLOCK_FIELDS`), the same dataset.

``address`` is what ``ray.init`` takes: ``auto`` (the cluster this machine belongs to), ``HOST:PORT`` (the
head's GCS port of ``ray start --head``) or ``ray://HOST:10001`` (Ray Client). Every node needs ``srl-gym``
installed (the tasks import it); a saved SB3 model travels with the tasks, so it needs to exist on the
driver only. Needs Ray: ``pip install "srl-gym[ray]"``.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

#: Policies ``evaluate`` may split: ``random`` draws every episode's actions from one generator running
#: through the episodes in order, so its episodes depend on the ones before and a split would differ.
SEQUENTIAL_POLICIES = ("random",)
#: Chunks per cluster CPU when ``chunks`` is not given (a few per CPU even out unequal episodes).
CHUNKS_PER_CPU = 2


def _ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ImportError(
            '--ray needs Ray on this machine and on every node: pip install "srl-gym[ray]"'
        ) from None
    return ray


@contextmanager
def connected(address: str) -> Iterator[Any]:
    """The ``ray`` module connected to ``address`` (an existing connection is used and left open; one
    made here is closed after)."""
    if not isinstance(address, str) or not address:
        raise ValueError(f"the Ray address must be 'auto', 'HOST:PORT' or 'ray://HOST:PORT', got {address!r}")
    ray = _ray()
    if ray.is_initialized():
        yield ray
        return
    ray.init(address=address, log_to_driver=False)
    try:
        yield ray
    finally:
        ray.shutdown()


def split(seeds: list[int], chunks: int) -> list[list[int]]:
    """``seeds`` cut into ``min(chunks, len(seeds))`` contiguous chunks whose sizes differ by at most one,
    in order (their concatenation is ``seeds``)."""
    if isinstance(chunks, bool) or not isinstance(chunks, int) or chunks < 1:
        raise ValueError(f"chunks must be a positive integer, got {chunks!r}")
    n = min(chunks, len(seeds))
    size, extra = divmod(len(seeds), n) if n else (0, 0)
    out, start = [], 0
    for i in range(n):
        end = start + size + (i < extra)
        out.append(seeds[start:end])
        start = end
    return out


def _chunk_count(ray: Any, chunks: int | None) -> int:
    if chunks is not None:
        return chunks
    return max(1, CHUNKS_PER_CPU * int(ray.cluster_resources().get("CPU", 1)))


def _policy_payload(policy: str) -> tuple[str, bytes | None]:
    """A saved model's bytes travel with the tasks (the path may not exist on the other nodes)."""
    if policy in ("expert", "zero"):
        return policy, None
    if policy.endswith(".json"):
        raise ValueError(
            f"{policy!r}: a stage-gated manifest names several zips; evaluate it without --ray "
            "(the cluster ships one model zip per task)"
        )
    if not Path(policy).is_file():
        raise ValueError(f"policy must be 'expert', 'zero' or a saved SB3 model zip; no file {policy!r}")
    return Path(policy).name, Path(policy).read_bytes()


def _evaluate_chunk(
    policy: str, model: bytes | None, env_id: str, seeds: list[int], policy_seed: int, env_kwargs: dict
) -> list[dict[str, Any]]:
    """One task: the rows of ``seeds`` (a shipped model is written to a temporary file and loaded)."""
    from srl_gym.evaluate import evaluate_seeds

    if model is None:
        return evaluate_seeds(policy, env_id, seeds, policy_seed, **env_kwargs)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, policy)
        with open(path, "wb") as f:
            f.write(model)
        return evaluate_seeds(path, env_id, seeds, policy_seed, **env_kwargs)


def evaluate(
    address: str,
    policy: str,
    env_id: str,
    episodes: int,
    seed: int = 0,
    chunks: int | None = None,
    **env_kwargs: Any,
) -> dict[str, Any]:
    """:func:`srl_gym.evaluate.evaluate` with the seeds split over Ray tasks (``chunks`` of them; default
    :data:`CHUNKS_PER_CPU` per cluster CPU); the same result, wall-clock fields aside."""
    from srl_gym import evaluate as local

    if policy in SEQUENTIAL_POLICIES:
        raise ValueError(
            f"policy {policy!r} cannot be split over Ray: its episodes share one action generator, so each "
            "depends on the ones before; use expert, zero or a saved model, or run it without --ray"
        )
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if "control_mode" not in env_kwargs and (mode := local.control_mode_of(policy)) is not None:
        env_kwargs = {**env_kwargs, "control_mode": mode}
    name, model = _policy_payload(policy)
    seeds = [seed + k for k in range(episodes)]
    with connected(address) as ray:
        task = ray.remote(num_cpus=1)(_evaluate_chunk)
        pieces = split(seeds, _chunk_count(ray, chunks))
        model_ref = ray.put(model)
        refs = [task.remote(name, model_ref, env_id, piece, seed, env_kwargs) for piece in pieces]
        rows = [row for chunk in ray.get(refs) for row in chunk]
    return {"summary": local.summary_for(policy, env_id, rows, env_kwargs), "episodes": rows}


def _collect_chunk(env_id: str, control_mode: str, seeds: list[int]) -> list[tuple[Any, bool]]:
    from srl_gym.datasets import record_episodes

    return record_episodes(env_id, control_mode, seeds)


def collect(
    address: str,
    env_id: str,
    control_mode: str = "joint_delta",
    episodes: int = 10,
    seed: int = 0,
    out: str | os.PathLike[str] | None = None,
    policy: str = "expert",
    dataset_id: str | None = None,
    record_infos: bool | None = None,
    progress: bool = True,
    chunks: int | None = None,
) -> Any:
    """:func:`srl_gym.datasets.collect` with the episodes recorded by Ray tasks (``chunks`` of them; the
    progress bar advances as chunks finish) and the dataset written here; the same dataset as the local
    run for the same seeds."""
    from srl_gym import datasets

    datasets.check_collect_args(episodes, out, policy)
    seeds = [seed + k for k in range(episodes)]
    bar = datasets.Progress(episodes, f"collect {env_id} on Ray", progress)
    try:
        with connected(address) as ray:
            task = ray.remote(num_cpus=1)(_collect_chunk)
            pieces = split(seeds, _chunk_count(ray, chunks))
            refs = [task.remote(env_id, control_mode, piece) for piece in pieces]
            index = {ref: i for i, ref in enumerate(refs)}
            done: list[list[tuple[Any, bool]]] = [[] for _ in refs]
            pending = list(refs)
            while pending:
                (ready,), pending = ray.wait(pending, num_returns=1)
                done[index[ready]] = ray.get(ready)
                for _ in done[index[ready]]:
                    bar.update()
    finally:
        bar.close()
    recorded = [episode for chunk in done for episode in chunk]
    buffers, record_infos = datasets.settle_infos(recorded, record_infos)
    return datasets.write_dataset(env_id, control_mode, seeds, buffers, record_infos, out, policy, dataset_id)


__all__ = ["CHUNKS_PER_CPU", "SEQUENTIAL_POLICIES", "collect", "connected", "evaluate", "split"]
