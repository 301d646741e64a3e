"""The study's planners through ``srl_gym.planning`` and IK through ``Gen3.inverse_kinematics``."""

import itertools
import json

import numpy as np
import pytest

from srl_gym import Gen3, _core, planning


@pytest.fixture(scope="module")
def query():
    _, start, goal, obstacles = _core.planner_benchmark(0, "rrt_connect")
    return start, goal, json.loads(obstacles)


@pytest.mark.parametrize("method", planning.METHODS)
def test_every_edge_of_a_returned_path_is_collision_free(query, method):
    start, goal, obstacles = query
    result = planning.plan(start, goal, obstacles, method=method, seed=1, avatar="squatting")
    assert result.success, result.failure
    path = result.path
    np.testing.assert_allclose(path[0], start)
    np.testing.assert_allclose(path[-1], goal)
    # Re-check every edge at 5 mrad (finer than the planner's 10 mrad), independently of the planner.
    for a, b in itertools.pairwise(path):
        n = max(2, int(np.ceil(np.abs(b - a).max() / 0.005)) + 1)
        for s in np.linspace(0.0, 1.0, n):
            assert planning.is_valid(a + s * (b - a), obstacles, avatar="squatting")
    assert result.nodes_main > 1 and result.nodes_secondary > 1 and result.time_s > 0


def test_planning_is_deterministic_per_seed(query):
    start, goal, obstacles = query
    a = planning.plan(start, goal, obstacles, seed=3, avatar="squatting")
    b = planning.plan(start, goal, obstacles, seed=3, avatar="squatting")
    c = planning.plan(start, goal, obstacles, seed=4, avatar="squatting")
    np.testing.assert_array_equal(a.path, b.path)
    assert a.iterations == b.iterations
    assert c.iterations != a.iterations or not np.array_equal(c.path, a.path)


def test_the_obstacles_block_the_straight_line(query):
    start, goal, obstacles = query
    mid = 0.5 * (start + goal)
    assert not planning.is_valid(mid, obstacles, avatar="squatting")
    assert planning.is_valid(mid, [obstacles[0]], avatar="squatting") != planning.is_valid(
        mid, obstacles, avatar="squatting"
    )


def test_bad_planning_inputs_raise_clear_errors(query):
    start, goal, _obstacles = query
    with pytest.raises(ValueError, match="method"):
        planning.plan(start, goal, method="prm")
    with pytest.raises(ValueError, match="avatar"):
        planning.plan(start, goal, avatar="sitting")
    with pytest.raises(ValueError, match=r"start must have shape \(14,\)"):
        planning.plan(start[:7], goal)
    with pytest.raises(ValueError, match="obstacles"):
        planning.plan(start, goal, [{"type": "cone"}])
    with pytest.raises(ValueError, match="radius"):
        planning.plan(start, goal, [{"type": "sphere", "center": [0, 0, 1]}])


def test_ik_round_trips_including_near_limits():
    arm = Gen3()
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(arm.lower_limits), arm.lower_limits, -np.pi)
    hi = np.where(np.isfinite(arm.upper_limits), arm.upper_limits, np.pi)
    ok = 0
    for k in range(200):
        q = rng.uniform(lo, hi)
        if k % 2:
            j = rng.choice([1, 3, 5])
            q[j] = hi[j] - 0.03 if rng.random() < 0.5 else lo[j] + 0.03
        target = arm.forward_kinematics(q)
        q_ik, success = arm.inverse_kinematics(target, seed=k)
        if success:
            ok += 1
            got = arm.forward_kinematics(q_ik)
            assert np.linalg.norm(got[:3, 3] - target[:3, 3]) <= 1e-3
            assert np.all(q_ik[[1, 3, 5]] >= lo[[1, 3, 5]]) and np.all(q_ik[[1, 3, 5]] <= hi[[1, 3, 5]])
    assert ok >= 199


def test_ik_rejects_a_non_rotation():
    with pytest.raises(ValueError, match="rotation"):
        Gen3().inverse_kinematics(np.diag([2.0, 1.0, 1.0, 1.0]))
