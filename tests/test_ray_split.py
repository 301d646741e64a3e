"""``--ray`` without a cluster: how :mod:`srl_gym.cluster` cuts the seeds, what it refuses before
connecting, and the error where Ray is not installed (these run in both venvs; the cluster runs are in
``tests/test_ray_cluster.py``)."""

from __future__ import annotations

import sys

import pytest

from srl_gym import cli, cluster


@pytest.mark.parametrize("n, chunks", [(1, 1), (5, 2), (7, 3), (3, 8), (10, 10), (64, 6)])
def test_split_keeps_order_and_balances(n: int, chunks: int) -> None:
    seeds = list(range(100, 100 + n))
    pieces = cluster.split(seeds, chunks)
    assert [s for piece in pieces for s in piece] == seeds
    assert len(pieces) == min(n, chunks) and all(pieces)
    assert max(map(len, pieces)) - min(map(len, pieces)) <= 1


def test_split_rejects_a_bad_chunk_count() -> None:
    for chunks in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="chunks must be a positive integer"):
            cluster.split([1, 2], chunks)  # type: ignore[arg-type]


def test_without_ray_the_option_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    common = ["--env", "srl_gym/Reach-v0", "--episodes", "1", "--ray", "auto"]
    for command in (["evaluate", *common], ["collect", *common, "--no-progress"]):
        with pytest.raises(ImportError, match=r'pip install "srl-gym\[ray\]"'):
            cli.main(command)


def test_refuses_what_would_differ_from_the_local_run(tmp_path) -> None:
    with pytest.raises(ValueError, match="'random' cannot be split over Ray"):
        cluster.evaluate("auto", "random", "srl_gym/Reach-v0", 4)
    with pytest.raises(ValueError, match="no file"):
        cluster.evaluate("auto", str(tmp_path / "missing.zip"), "srl_gym/Reach-v0", 4)
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        cluster.evaluate("auto", "expert", "srl_gym/Reach-v0", 0)
    with pytest.raises(ValueError, match="the Ray address"):
        cluster.evaluate("", "expert", "srl_gym/Reach-v0", 1)
