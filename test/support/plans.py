"""Checks of a plan from scratch, shared by the planner's tests."""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import PlanningProblem, PlanResult

from benchmarks.independent_check import path_violations


def assert_valid_plan(problem: PlanningProblem, result: PlanResult) -> None:
    """Check a feasible result from scratch: ends, limits, collisions, cost, timing."""
    assert result.outcome is Outcome.SUCCEEDED and result.reason == ''
    arm = problem.arm
    q = result.joint_path
    assert_allclose(arm.forward(q[0]), problem.start, atol=1e-9)
    assert_allclose(arm.forward(q[-1]), problem.target, atol=1e-9)
    assert_allclose(arm.forward(q), result.ee_path, atol=1e-9)
    assert np.all(q >= arm.joint_limits[:, 0] - 1e-12)
    assert np.all(q <= arm.joint_limits[:, 1] + 1e-12)
    assert path_violations(q, arm.link_lengths, problem.scene.obstacles,
                           problem.scene.clearance) == (0, 0)
    cost = 0.5 * np.abs(np.diff(q, axis=0)).sum(axis=0) @ [2 * problem.mu, 2 * (1 - problem.mu)]
    assert result.cost == pytest.approx(cost)
    trajectory = result.trajectory
    assert_allclose(trajectory.q, q, atol=1e-9)
    assert np.all(np.diff(trajectory.t) > 0)
    assert_allclose(trajectory.qd[[0, -1]], 0.0)
    assert np.all(np.abs(trajectory.qd) <= problem.max_velocity * (1 + 1e-3))
