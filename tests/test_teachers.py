"""The scripted task-space teachers (srl_gym.teachers): they solve their task, their labels are a
function of the observation, bad settings raise, and they label DAgger and run in ``evaluate``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401 (registers the ids)
from srl_gym import evaluate
from srl_gym.teachers import (
    SecureGraspTeacher,
    _rotation_vector,
    _turn,
    make_teacher,
)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@pytest.fixture(scope="module")
def secure_ee():
    env = gym.make("srl_gym/Secure-v0", control_mode="ee_delta")
    yield env
    env.close()


def test_rotation_vector_inverts_the_exponential():
    rng = np.random.default_rng(0)
    for _ in range(200):
        axis, angle = rng.normal(size=3), rng.uniform(0, np.pi)
        w = _rotation_vector(_rotation(axis, angle))
        assert np.allclose(w, axis / np.linalg.norm(axis) * angle, atol=1e-6)


def test_the_turn_does_not_jump_at_half_a_turn():
    # Either side of a half turn about an axis across TURN_AXIS (where log flips its axis), the
    # label turns the same way: the rotation vectors of angle π − ε and π + ε (= π − ε the other
    # way round) differ by about 2ε, not by 2π.
    axis = np.array([0.3, 0.5, -0.8])
    for eps in (1e-3, 1e-2, 0.1):
        before = _turn(_rotation(axis, np.pi - eps))
        after = _turn(_rotation(axis, np.pi + eps))
        assert np.linalg.norm(before - after) < 3 * eps
        assert before @ np.array([0.0, 0.0, -1.0]) >= 0


def test_secure_grasp_teacher_secures_the_tube(secure_ee):
    teacher = SecureGraspTeacher(secure_ee)
    for seed in (10000, 10001):
        obs, info = secure_ee.reset(seed=seed)
        done, closest = False, np.inf
        while not done:
            obs, _, terminated, truncated, info = secure_ee.step(teacher.predict(obs)[0])
            done = terminated or truncated
            closest = min(closest, info["min_human_distance"])
        assert info["is_success"], (seed, info["failure"])
        assert closest > 0.03, closest  # clear of the worker, with room for a learner's error


def test_labels_are_a_function_of_the_observation(secure_ee):
    teacher = SecureGraspTeacher(secure_ee)
    obs, _ = secure_ee.reset(seed=3)
    batch = [obs]
    for _ in range(60):
        obs, *_ = secure_ee.step(teacher.predict(obs)[0])
        batch.append(obs)
    labels = teacher.predict(np.stack(batch))[0]
    fresh = SecureGraspTeacher(secure_ee)
    assert np.array_equal(labels, np.stack([fresh.predict(o)[0] for o in batch]))
    assert labels.shape == (61, 16) and np.all(np.abs(labels) <= 1)
    assert np.all(labels[:, :7] == 0) and np.all(labels[:, 7] == 1)  # the main arm holds still


def test_bad_settings_and_envs_raise(secure_ee):
    with pytest.raises(ValueError, match="speed must be in"):
        SecureGraspTeacher(secure_ee, speed=0.0)
    with pytest.raises(ValueError, match="swivel must be in"):
        SecureGraspTeacher(secure_ee, swivel=float("nan"))
    with pytest.raises(ValueError, match="control_mode='ee_delta'"):
        SecureGraspTeacher(gym.make("srl_gym/Secure-v0"))
    with pytest.raises(ValueError, match="Secure-v0"):
        SecureGraspTeacher(gym.make("srl_gym/Reach-v0", control_mode="ee_delta"))
    with pytest.raises(ValueError, match="the teachers are"):
        make_teacher("nope", secure_ee)


def test_evaluate_runs_a_teacher_and_matches_its_own_loop():
    result = evaluate.evaluate("teacher:secure_grasp", "srl_gym/Secure-v0", 1, 10000, control_mode="ee_delta")
    assert result["summary"]["success_rate"] == 1.0
    assert result["summary"]["robot_human_contacts"] == 0


def _one_dagger_round(teacher, **kwargs):
    """One DAgger round of one Secure-v0 episode labelled by ``teacher`` (a few gradient steps)."""
    from srl_gym import imitation

    return imitation.dagger(
        "srl_gym/Secure-v0",
        teacher,
        rounds=1,
        episodes_per_round=1,
        control_mode="ee_delta",
        batches_per_round=5,
        seed=0,
        **kwargs,
    )


def test_a_teacher_labels_dagger(secure_ee):
    teacher = SecureGraspTeacher(secure_ee)
    result = _one_dagger_round(teacher)
    assert len(result.observations) == len(result.labels) > 100
    assert np.array_equal(result.labels, teacher.predict(result.observations)[0])


def test_dagger_context_stages_act_unlabelled(secure_ee):
    from srl_gym import imitation
    from srl_gym.stage_gated import HoldPolicy

    layout = secure_ee.unwrapped.observation_layout
    stage = slice(*layout["stage/one_hot"])
    teacher = SecureGraspTeacher(secure_ee)
    result = _one_dagger_round(teacher, context={8: HoldPolicy(layout)})
    # every labelled step is in stage 7: stage 8 (after the grasp) was the hold policy's, unlabelled
    stages = np.argmax(result.observations[:, stage], axis=1) + 1
    assert len(stages) > 100 and set(stages.tolist()) == {7}
    with pytest.raises(ValueError, match=r"context must map stages 1\.\.8"):
        imitation.dagger(
            "srl_gym/Secure-v0", teacher, rounds=1, control_mode="ee_delta", context={9: teacher}
        )


def test_reach_grasp_teacher_grasps_the_tube():
    env = gym.make("srl_gym/Reach-v0", control_mode="ee_delta")
    teacher = make_teacher("reach_grasp", env)
    obs, info = env.reset(seed=10000)
    done = False
    while not done:
        action = teacher.predict(obs)[0]
        assert np.all(action[8:15] == 0) and action[15] == -1  # the secondary arm holds, open
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    assert info["is_success"], info["failure"]
    env.close()
