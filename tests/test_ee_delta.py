"""``control_mode="ee_delta"`` from Python (docs/action.md, "ee_delta"): the keywords, commanded TCP motion
followed, limits under saturated random actions, bad values, snapshots, the vector env, and the
expert acting in every control mode."""

import pickle

import gymnasium as gym
import numpy as np
import pytest

from srl_gym import ExpertPolicy, _core

REACH = "srl_gym/Reach-v0"


def tcp_pose(env, obs, arm="main"):
    layout = env.unwrapped.observation_layout
    p0, p1 = layout[f"{arm}/tool_pos"]
    r0, r1 = layout[f"{arm}/tool_rot6"]
    x, y = obs[r0 : r0 + 3].astype(np.float64), obs[r0 + 3 : r1].astype(np.float64)
    return obs[p0:p1].astype(np.float64), np.stack([x, y, np.cross(x, y)], axis=1)


def rotation_vector(r):
    """Axis × angle of the rotation matrix ``r`` (angle below π)."""
    angle = np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1))
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return w * (0.5 if angle < 1e-9 else angle / (2 * np.sin(angle)))


def posed_reach():
    """A Reach env (no randomisation) after the expert's first 110 steps, then 10 holding: the main arm
    above the tube, away from its folded pose and limits."""
    env = gym.make(REACH, control_mode="ee_delta", randomize=False)
    obs, _ = env.reset(seed=0)
    policy = ExpertPolicy(env)
    for _ in range(110):
        obs, *_ = env.step(policy.predict(obs)[0])
    for _ in range(10):
        obs, *_ = env.step(np.zeros(16, np.float32))
    return env, obs


def test_control_modes_and_keywords():
    assert "ee_delta" in _core.CONTROL_MODES
    env = gym.make(REACH, control_mode="ee_delta", max_ee_delta=(0.03, 0.05), max_ee_swivel=0.1)
    assert env.unwrapped.config["control_mode"] == "ee_delta"
    assert env.unwrapped.config["max_ee_delta"] == [0.03, 0.05]
    assert env.unwrapped.config["max_ee_swivel"] == 0.1
    defaults = gym.make(REACH).unwrapped.config
    assert defaults["max_ee_delta"] == [0.02, 0.06] and defaults["max_ee_swivel"] == 0.04


# Translation 0.25 and rotation 0.3 of the maxima: within the joint velocity limits in this pose.
FOLLOWED = [(0, 0.25), (1, -0.25), (2, 0.25), (3, 0.3), (4, -0.3), (5, 0.3)]


@pytest.mark.parametrize(("channel", "fraction"), FOLLOWED)
def test_commanded_motion_is_followed_within_10_percent(channel, fraction):
    env, obs = posed_reach()
    p0, r0 = tcp_pose(env, obs)
    action = np.zeros(16, np.float32)
    action[channel] = fraction
    for _ in range(5):
        obs, *_ = env.step(action)
    for _ in range(5):
        obs, *_ = env.step(np.zeros(16, np.float32))
    p1, r1 = tcp_pose(env, obs)
    t_max, r_max = env.unwrapped.config["max_ee_delta"]
    commanded = np.zeros(6)
    commanded[channel] = 5 * fraction * (t_max if channel < 3 else r_max)
    measured = np.concatenate([p1 - p0, rotation_vector(r1 @ r0.T)])
    part = slice(0, 3) if channel < 3 else slice(3, 6)
    error = np.linalg.norm(measured[part] - commanded[part])
    # float32 observation: ~1e-7 m of rounding, far below the 10 %.
    assert error <= 0.1 * np.linalg.norm(commanded[part]), (measured, commanded)


def test_limits_hold_under_saturated_random_actions():
    # 3000 steps here (10 000 in the Rust test): no NaN, targets inside the joint ranges.
    env = gym.make(REACH, control_mode="ee_delta", terminate_on_contact=False)
    obs, _ = env.reset(seed=1)
    rng = np.random.default_rng(2)
    layout = env.unwrapped.observation_layout
    action = np.ones(16, np.float32)
    for step in range(3000):
        if step % 7 == 0:
            action = rng.choice([-1.0, 1.0], 16).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        assert np.all(np.isfinite(obs)) and np.isfinite(reward) and info["error"] == ""
        for arm in ("main", "secondary"):
            a, b = layout[f"{arm}/q_limited"]
            assert np.all(np.abs(obs[a:b]) <= np.array([2.2497294, 2.5795966, 2.0996311]) + 1e-5)
        if terminated or truncated:
            obs, _ = env.reset(seed=step)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"max_ee_delta": (0.0, 0.1)},
        {"max_ee_delta": (float("nan"), 0.1)},
        {"max_ee_delta": (0.02,)},
        {"max_ee_delta": "ab"},
        {"max_ee_delta": (0.02, 5.0)},
        {"max_ee_swivel": 0.0},
        {"max_ee_swivel": float("inf")},
    ],
)
def test_bad_keyword_values_raise_naming_the_keyword(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        gym.make(REACH, control_mode="ee_delta", **kwargs)


def test_bad_actions_raise_and_change_nothing():
    env = gym.make(REACH, control_mode="ee_delta")
    env.reset(seed=3)
    env.step(np.full(16, 0.2, np.float32))
    before = env.unwrapped.get_state()
    for bad in (np.full(16, np.nan, np.float32), np.zeros(15, np.float32)):
        with pytest.raises(ValueError):
            env.step(bad)
    assert env.unwrapped.get_state() == before


def test_snapshot_and_pickle_continue_bit_identically():
    env = gym.make(REACH, control_mode="ee_delta")
    env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(20):
        env.step(rng.uniform(-1, 1, 16).astype(np.float32))
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    restored = gym.make(REACH, control_mode="ee_delta").unwrapped
    restored.set_state(env.unwrapped.get_state())
    for _ in range(30):
        a = rng.uniform(-1, 1, 16).astype(np.float32)
        o1, r1, *_ = env.unwrapped.step(a)
        o2, r2, *_ = copy.step(a)
        o3, r3, *_ = restored.step(a)
        assert o1.tobytes() == o2.tobytes() == o3.tobytes() and r1 == r2 == r3


def test_vector_env_runs_ee_delta():
    venv = gym.make_vec(
        REACH,
        num_envs=2,
        vectorization_mode="vector_entry_point",
        threads=1,
        control_mode="ee_delta",
        max_ee_delta=(0.03, 0.05),
    )
    obs, _ = venv.reset(seed=7)
    single = gym.make(REACH, control_mode="ee_delta", max_ee_delta=(0.03, 0.05))
    o, _ = single.reset(seed=7)
    assert np.array_equal(obs[0], o)
    actions = np.tile(np.linspace(-1, 1, 16, dtype=np.float32), (2, 1))
    for _ in range(5):
        obs, *_ = venv.step(actions)
        o, *_ = single.step(actions[0])
    assert np.array_equal(obs[0], o)


def run_expert(env, seed):
    obs, _ = env.reset(seed=seed)
    policy = ExpertPolicy(env)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        done = terminated or truncated
    return info, env.unwrapped.metrics


@pytest.mark.parametrize(("env_id", "seed"), [(REACH, 10_000), (REACH, 10_001), ("srl_gym/Trace-v0", 10_000)])
def test_expert_succeeds_in_ee_delta(env_id, seed):
    info, metrics = run_expert(gym.make(env_id, control_mode="ee_delta"), seed)
    assert info["is_success"], info
    assert metrics["contact_steps"] == 0
    if env_id.endswith("Trace-v0"):
        assert 0 < metrics["max_tracking_error_yz"] <= 0.02


@pytest.mark.parametrize("control_mode", _core.CONTROL_MODES)
def test_expert_acts_in_every_control_mode(control_mode):
    # Torque mode at frame_skip 1: the expert's own PID then runs at physics rate (docs/expert.md).
    frame_skip = 1 if control_mode == "torque" else 10
    steps = 600 * 10 // frame_skip
    env = gym.make(REACH, control_mode=control_mode, frame_skip=frame_skip, max_episode_steps=steps)
    info, metrics = run_expert(env, 10_002)
    assert info["is_success"], (control_mode, info)
    assert metrics["contact_steps"] == 0
