"""A real two-node Ray cluster on this machine: ``ray start --head`` and ``ray start --address=...`` as
separate processes with one CPU each. PPO trains on the Rust batch env with one env runner per node and
the same seed samples the same first episodes; ``baselines/train_rllib.py --address`` trains there;
``srl-gym evaluate --ray`` and ``collect --ray`` equal the local runs. Skipped where Ray RLlib is not
installed (``scripts/test.sh`` runs it in its second venv).

The nodes run with ``--block`` and are stopped by terminating those two processes (Ray's own SIGTERM
handler then stops each node's daemons and workers); ``ray stop`` is not used because it stops every Ray
process of the machine, other users' included.
"""

from __future__ import annotations

import json
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

ray = pytest.importorskip("ray", reason="ray[rllib] not installed (it pins gymnasium==1.2.2)")
pytest.importorskip("ray.rllib")

import srl_gym.rllib  # noqa: E402
from srl_gym import cli, cluster, datasets  # noqa: E402
from srl_gym.evaluate import WALL_CLOCK_FIELDS  # noqa: E402

#: Seconds the two nodes get to come up, and to stop.
START_TIMEOUT_S = 90
STOP_TIMEOUT_S = 30


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _ray_command() -> str:
    beside = Path(sys.executable).with_name("ray")  # the venv's own ray, not another one on PATH
    found = str(beside) if beside.is_file() else shutil.which("ray")
    if found is None:
        pytest.skip("the ray command is not installed")
    return found


def _start_node(args: list[str], log: Path) -> subprocess.Popen[bytes]:
    with open(log, "wb") as out:
        command = [_ray_command(), "start", "--block", *args]
        return subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)


def _wait_for(condition: Any, what: str, processes: list[subprocess.Popen[bytes]], logs: list[Path]) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    while not condition():
        dead = [p for p in processes if p.poll() is not None]
        if dead or time.monotonic() > deadline:
            tails = "\n".join(f"--- {log.name}\n{log.read_text(errors='replace')[-2000:]}" for log in logs)
            why = f"a node exited or {START_TIMEOUT_S} s passed"
            raise RuntimeError(f"Ray cluster: {what} failed ({why})\n{tails}")
        time.sleep(0.2)


def _gcs_up(port: int) -> bool:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
        return True
    except OSError:
        return False


@pytest.fixture(scope="module")
def address() -> Iterator[str]:
    """The GCS address of a head node and a worker node, one CPU each; this process is connected."""
    tmp = Path(tempfile.mkdtemp(prefix="srlr", dir="/tmp"))  # short: Ray's Unix socket paths live under it
    port = _free_port()
    common = [
        "--num-cpus=1",
        "--object-store-memory=100000000",
        "--disable-usage-stats",
        f"--temp-dir={tmp}",
        f"--dashboard-agent-listen-port={_free_port()}",  # its fixed default would clash between nodes
    ]
    logs = [tmp / "head.log", tmp / "node.log"]
    client_port = f"--ray-client-server-port={_free_port()}"
    head = ["--head", f"--port={port}", "--include-dashboard=false", client_port]
    processes = [_start_node([*head, *common], logs[0])]
    addr = f"127.0.0.1:{port}"
    try:
        _wait_for(lambda: _gcs_up(port), "the head node's start", processes, logs)
        processes.append(_start_node([f"--address={addr}", *common], logs[1]))
        ray.init(address=addr, log_to_driver=False)
        _wait_for(
            lambda: sum(n["Alive"] for n in ray.nodes()) == 2, "the second node's start", processes, logs
        )
        yield addr
    finally:
        ray.shutdown()
        for p in reversed(processes):
            p.send_signal(signal.SIGTERM)
        for p in reversed(processes):
            try:
                p.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        shutil.rmtree(tmp, ignore_errors=True)


NUM_ENVS = 4
SEED = 3


def _ppo() -> Any:
    from ray.rllib.algorithms.ppo import PPOConfig

    config = srl_gym.rllib.batch_env(
        PPOConfig(), "srl_gym/Reach-v0", num_envs=NUM_ENVS, threads=1, env_config={"time_limit": 0.4}
    )
    return (
        config.env_runners(num_env_runners=2, rollout_fragment_length=16)
        .training(train_batch_size_per_learner=128, minibatch_size=64, num_epochs=1)
        .debugging(seed=SEED)
        .build_algo()
    )


def _first_episodes(algo: Any) -> list[tuple[int, str, list[np.ndarray], list[np.ndarray]]]:
    """Per env runner: its index, node, and the observations / actions of its first sampled episodes."""

    def sample(runner: Any) -> tuple[int, str, list[np.ndarray], list[np.ndarray]]:
        episodes = runner.sample(num_timesteps=NUM_ENVS * 8, random_actions=False)
        return (
            runner.worker_index,
            ray.get_runtime_context().get_node_id(),
            [np.asarray(e.get_observations()) for e in episodes],
            [np.asarray(e.get_actions()) for e in episodes],
        )

    return sorted(algo.env_runner_group.foreach_env_runner(sample, local_env_runner=False))


def test_ppo_one_env_runner_per_node_and_seeded(address: str) -> None:
    algo = _ppo()
    try:
        first = _first_episodes(algo)
        kinds = algo.env_runner_group.foreach_env_runner(
            lambda r: (type(r.env.unwrapped).__name__, r.num_envs), local_env_runner=False
        )
        results = [algo.train() for _ in range(2)]
    finally:
        algo.stop()
    assert kinds == [("ReachVectorEnv", NUM_ENVS)] * 2  # the Rust batch env, not N Python envs
    assert [k for k, *_ in first] == [1, 2] and first[0][1] != first[1][1]  # one runner per node
    runners = results[-1]["env_runners"]
    assert runners["num_env_steps_sampled_lifetime"] >= 2 * 128
    assert np.isfinite(runners["episode_return_mean"])
    # The seed rule: env i of runner k starts from seed (SEED + k) * NUM_ENVS + i.
    single = gym.make("srl_gym/Reach-v0")
    for k, _, observations, _ in first:
        for i in range(NUM_ENVS):
            expected = single.reset(seed=(SEED + k) * NUM_ENVS + i)[0]
            np.testing.assert_array_equal(observations[i][0], expected)
    # The same seed, a new algorithm: the same first episodes, actions included.
    again = _ppo()
    try:
        second = _first_episodes(again)
    finally:
        again.stop()
    for (k1, _, obs1, act1), (k2, _, obs2, act2) in zip(first, second, strict=True):
        assert k1 == k2 and len(obs1) == len(obs2)
        for a, b in zip(obs1 + act1, obs2 + act2, strict=True):
            np.testing.assert_array_equal(a, b)


def test_train_rllib_script_on_the_cluster(address: str, tmp_path: Path) -> None:
    script = Path(__file__).resolve().parents[1] / "baselines" / "train_rllib.py"
    args = ["--address", address, "--runners", "2", "--envs-per-runner", "2", "--iterations", "1"]
    args += ["--train-batch", "64", "--minibatch", "32", "--epochs", "1", "--time-limit", "0.4"]
    out = subprocess.run(
        [sys.executable, str(script), *args, "--out", str(tmp_path / "ckpt")],
        check=True,
        capture_output=True,
        text=True,
        timeout=180,
    ).stdout
    assert "iteration    1" in out and (tmp_path / "ckpt").is_dir(), out


def _without_wall_clock(result: dict[str, Any]) -> dict[str, Any]:
    drop = lambda d: {k: v for k, v in d.items() if k not in WALL_CLOCK_FIELDS}  # noqa: E731
    return {"summary": drop(result["summary"]), "episodes": [drop(e) for e in result["episodes"]]}


def test_evaluate_ray_equals_local(address: str, tmp_path: Path) -> None:
    args = ["evaluate", "--policy", "expert", "--env", "srl_gym/Reach-v0", "--episodes", "5", "--seed", "11"]
    assert cli.main([*args, "--json", str(tmp_path / "local.json")]) == 0
    # A separate driver, as a user runs it: it connects to the cluster and disconnects after.
    subprocess.run(
        [sys.executable, "-m", "srl_gym.cli", *args, "--json", str(tmp_path / "ray.json"), "--ray", address],
        check=True,
        capture_output=True,
        timeout=120,
    )
    local, remote = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("local", "ray"))
    assert [e["seed"] for e in remote["episodes"]] == list(range(11, 16))
    assert _without_wall_clock(remote) == _without_wall_clock(local)
    # Only the timings are dropped from the comparison (wall time, the policy's inference time).
    dropped = set(local["summary"]) - set(_without_wall_clock(local)["summary"])
    assert dropped == {"wall_s_per_episode_median", "inference_ms_per_step_median"}


def test_collect_ray_equals_local(address: str, tmp_path: Path) -> None:
    local = datasets.collect("srl_gym/Reach-v0", episodes=3, seed=20, out=tmp_path / "local", progress=False)
    remote = cluster.collect(
        address, "srl_gym/Reach-v0", episodes=3, seed=20, out=tmp_path / "ray", progress=False, chunks=2
    )
    pairs = list(zip(local.iterate_episodes(), remote.iterate_episodes(), strict=True))
    assert len(pairs) == 3
    for a, b in pairs:
        assert a.id == b.id
        for field in ("observations", "actions", "rewards", "terminations", "truncations"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    metadata = [json.loads((tmp_path / n / "data" / "metadata.json").read_text()) for n in ("local", "ray")]
    assert metadata[0] == metadata[1]
