"""TorchRL: ``GymEnv("srl_gym/…")`` (its ``frameskip`` probe relies on a ``TypeError`` for an unknown
keyword), ``check_env_specs`` and a rollout, with TorchRL's own frame skip too."""

from __future__ import annotations

import pytest

import srl_gym  # noqa: F401  (registers the ids)

pytest.importorskip("torchrl")

from torchrl.envs import GymEnv
from torchrl.envs.utils import check_env_specs


@pytest.mark.parametrize("env_id", ["srl_gym/Reach-v0", "srl_gym/Assembly-v0"])
def test_gymenv_passes_check_env_specs(env_id: str) -> None:
    env = GymEnv(env_id)
    check_env_specs(env)
    rollout = env.rollout(5)
    assert rollout["next", "observation"].shape == (5, 136)
    assert rollout["action"].shape == (5, 16)
    env.close()


def test_gymenv_frame_skip_and_env_keywords() -> None:
    env = GymEnv("srl_gym/Reach-v0", frame_skip=2, control_mode="joint_position")
    rollout = env.rollout(3)
    assert rollout["next", "reward"].shape == (3, 1)
    assert env._env.unwrapped.config["control_mode"] == "joint_position"
    env.close()
