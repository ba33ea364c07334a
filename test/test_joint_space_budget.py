"""
The joint-space planner keeps its time budget, on a fake clock that advances with the work done.

The robot below is the toy arm with a clock: every certificate advances it by a fixed cost per
configuration, inverse kinematics by a fixed cost, every reading by a tick. Nothing here reads
the wall clock: the planner's own reports (``plan_time_s`` on the fake clock, the times its
certificates started) are what is asserted.
"""

from __future__ import annotations

import numpy as np
import pytest
from support.toy_robots import PlanarArm
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import PATH_SOURCES
from trajga_ros.planning.joint_space import (
    JOINT_SPACE_CONFIG,
    JOINT_SPACE_SOURCES,
    JointSpaceProblem,
    plan,
)
from trajga_ros.planning.joint_space import planner as planner_module
from trajga_ros.planning.joint_space.budget import Budget, CHUNK
from trajga_ros.planning.joint_space.planner import FINISH_SHARE
from trajga_ros.robot import Obstacles, PoseGoal
from trajga_ros.robot.chain import inverse

#: Fake seconds per certified configuration, per inverse kinematics call, per clock reading.
PER_CONFIGURATION, PER_INVERSE, TICK = 2e-5, 0.05, 1e-7


class ClockedArm(PlanarArm):
    """The toy arm whose work advances a fake clock (s); it records when each certificate began."""

    def __init__(self, *args, inverse_cost: float = PER_INVERSE, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.now = 0.0
        self.inverse_cost = inverse_cost
        self.certificates: list[tuple[float, float]] = []  # (began, cost) (s)

    def clock(self) -> float:
        self.now += TICK
        return self.now

    def certify(self, q_path, obstacles, clearance):
        q = np.asarray(q_path, dtype=float)
        cost = PER_CONFIGURATION * q.size / self.dof
        self.certificates.append((self.now, cost))
        self.now += cost
        return super().certify(q_path, obstacles, clearance)

    def inverse(self, goal, seeds=None):
        self.now += self.inverse_cost
        return super().inverse(goal, seeds)


def wall() -> Obstacles:
    """Spheres across the outer sweep at 60 degrees: the stretched arm cannot pass."""
    r = np.array([1.6, 1.8, 2.0, 2.2])
    angle = np.radians(60.0)
    return Obstacles(sphere_centers=np.stack([r * np.cos(angle), r * np.sin(angle), 0 * r], 1),
                     sphere_radii=np.full(4, 0.08))


def enclosed(arm: ClockedArm) -> JointSpaceProblem:
    """Build a goal the one-link arm reaches only through a point either way round: no path."""
    points = np.array([[0.0, 0.5, 0.0], [0.0, -0.5, 0.0]])
    return JointSpaceProblem(arm, Obstacles(points=points), [0.0], [3.0], clearance=0.0)


def _plan(problem: JointSpaceProblem, budget: float, seed: int):
    config = JOINT_SPACE_CONFIG.with_overrides(max_planning_time=budget, seed=seed)
    return plan(problem, config, clock=problem.robot.clock)


@pytest.mark.parametrize('budget', [0.02, 0.05, 0.2, 1.0])
@pytest.mark.parametrize('seed', [1, 2])
def test_a_detour_keeps_the_budget(budget, seed):
    arm = ClockedArm([1.0, 0.8, 0.5], link_radius=0.02)
    problem = JointSpaceProblem(arm, wall(), [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], clearance=0.01)
    started = arm.now
    result = _plan(problem, budget, seed)
    assert result.outcome in (Outcome.SUCCEEDED, Outcome.TIMED_OUT), result.reason
    # No certificate begins after the budget, and one overruns it by at most its own cost.
    assert all(began - started <= budget for began, _ in arm.certificates)
    longest = max(cost for _, cost in arm.certificates)
    assert result.plan_time_s <= budget + longest
    if result.outcome is Outcome.SUCCEEDED:
        assert np.all(PlanarArm.certify(arm, result.joint_path, problem.obstacles, 0.01))


@pytest.mark.parametrize('budget', [0.01, 0.1, 0.5])
def test_a_hopeless_search_times_out_within_the_budget(budget):
    arm = ClockedArm([1.0], link_radius=0.01)
    started = arm.now
    result = _plan(enclosed(arm), budget, 4)
    assert result.outcome in (Outcome.TIMED_OUT, Outcome.NO_VALID_PATH)
    assert all(began - started <= budget for began, _ in arm.certificates)
    assert result.plan_time_s <= budget + max(cost for _, cost in arm.certificates)


def test_inverse_kinematics_past_the_budget_times_out_before_any_search():
    arm = ClockedArm([1.0, 0.8, 0.5], link_radius=0.02, inverse_cost=2.0)
    target = PlanarArm.tip_position(arm, np.array([1.5, 0.5, -0.4]))
    problem = JointSpaceProblem(arm, Obstacles(points=np.array([[0.0, -1.5, 0.0]])),
                                [0.0, 0.0, 0.0], PoseGoal(target, tolerance=1e-4), clearance=0.01)
    result = _plan(problem, 1.0, 1)
    assert result.outcome is Outcome.TIMED_OUT and 'inverse kinematics' in result.reason
    assert arm.certificates == []


class SlowInverseArm(ClockedArm):
    """The clocked arm whose frames cost 10 ms each, with an inverse that takes a deadline."""

    def joint_frames(self, q):
        self.now += 0.01
        return super().joint_frames(q)

    def inverse(self, goal, seeds=None, deadline=None, clock=None):
        self.deadline = deadline
        return inverse.solve(self, goal, seeds=seeds, rng=np.random.default_rng(0),
                             deadline=deadline, clock=clock)


@pytest.mark.parametrize('budget', [0.1, 0.5])
def test_inverse_kinematics_stops_at_the_deadline(budget):
    arm = SlowInverseArm([1.0, 0.8, 0.5], link_radius=0.02, inverse_cost=0.0)
    started = arm.now
    problem = JointSpaceProblem(arm, Obstacles(), [0.0, 0.0, 0.0],
                                PoseGoal(np.array([5.0, 0.0, 0.0]), tolerance=1e-4))
    result = _plan(problem, budget, 1)
    # Out of reach: without a deadline its 150 iterations would cost 1.5 s of frames.
    assert result.outcome is Outcome.TIMED_OUT and 'inverse kinematics' in result.reason
    assert arm.deadline == pytest.approx(started + budget * (1 - FINISH_SHARE), abs=1e-5)
    assert result.plan_time_s <= budget * (1 - FINISH_SHARE) + 0.03  # one iteration's frames


def test_a_certificate_that_would_end_past_the_limit_is_refused():
    now = [0.0]

    def clock() -> float:
        return now[0]

    calls = []

    def certify(paths):
        calls.append(paths.shape[1])
        now[0] += 0.001 * paths.shape[1]  # 1 ms per configuration
        return np.ones((1, paths.shape[1] - 1), dtype=bool)

    budget = Budget(1.0, 0.15, clock)
    path = np.zeros((20 * CHUNK + 1, 2))
    assert not budget.certify(certify, path) and budget.refused
    # The first chunk measures the rate (65 ms); chunks go on while one more ends by 1 s.
    assert now[0] <= 1.0 and len(calls) == int(1.0 // (0.001 * (CHUNK + 1)))
    short = Budget(10.0, 0.15, clock)
    assert short.certify(certify, path[:CHUNK + 1]) and not short.refused


def test_the_joint_space_sources_are_path_sources_each_documented():
    assert set(JOINT_SPACE_SOURCES) <= set(PATH_SOURCES)
    for source in JOINT_SPACE_SOURCES:
        assert f"``'{source}'``" in planner_module.__doc__


def near_the_line(arm: PlanarArm, seed: int) -> JointSpaceProblem | None:
    """Build a small sphere near the tip's place half way along the straight line (or None)."""
    rng = np.random.default_rng(seed)
    goal = rng.uniform(-2.0, 2.0, 3)
    centre = arm.tip_position(0.5 * goal) + np.r_[rng.normal(0.0, 0.05, 2), 0.0]
    obstacles = Obstacles(sphere_centers=centre[None, :], sphere_radii=np.array([0.05]))
    if not np.all(arm.clearance(np.array([np.zeros(3), goal]), obstacles) > 0.01):
        return None
    return JointSpaceProblem(arm, obstacles, np.zeros(3), goal, clearance=0.01)


@pytest.mark.parametrize('seed', range(8))
def test_the_source_says_whether_a_ga_ran(seed):
    problem = near_the_line(PlanarArm([1.0, 0.8, 0.5], link_radius=0.02), seed)
    config = JOINT_SPACE_CONFIG.with_overrides(max_planning_time=5.0, seed=1)
    result = plan(problem, config)
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    assert result.path_source in JOINT_SPACE_SOURCES
    if result.generations == 0:
        assert result.path_source not in ('ga', 'seeded_ga')
    if result.path_source in ('ga', 'seeded_ga'):
        assert result.generations >= 1 and result.stop_reason != 'trivial'
    if seed in (0, 1):  # a seed good enough that no GA ran (as planned on 2026-12-21)
        assert result.path_source == 'seed_polished' and result.stop_reason == 'trivial'
