"""The joint-space path model, seeds, polish and the RRT-Connect fallback, on the toy arm."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from support.toy_robots import PlanarArm
from test_joint_space_planner import independent_distance, wall
from trajga_ros.planning.joint_space import JointSpaceProblem
from trajga_ros.planning.joint_space.connect import (
    EdgeChecker,
    partial_shortcut,
    rrt_connect,
    shortcut,
    spread_knots,
)
from trajga_ros.planning.joint_space.model import densify, HermiteJointModel
from trajga_ros.planning.joint_space.seeds import initial_seeds, polish
from trajga_ros.robot import Obstacles

ARM = PlanarArm([1.0, 0.8, 0.5], link_radius=0.02)


def model_for(start, goal, obstacles=None, k=3) -> HermiteJointModel:
    problem = JointSpaceProblem(ARM, obstacles or Obstacles(), start, goal, interior_points=k)
    return HermiteJointModel(problem, problem.start, problem.goal, 0.01)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6), st.integers(1, 6))
def test_evenly_spaced_interior_points_give_the_straight_line(ends, k):
    model = model_for(ends[:3], ends[3:], k=k)
    path = model.sample(model.straight[None])[0]
    s = np.linspace(0.0, 1.0, len(path))[:, None]
    assert np.allclose(path, model.start + s * (model.goal - model.start), atol=1e-12)
    assert model.problem.cost(path) == np.float64(model.lower_bound) or np.isclose(
        model.problem.cost(path), model.lower_bound)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-2.0, 2.0), min_size=15, max_size=15))
def test_the_path_passes_through_its_knots_and_costs_no_less_than_the_line(genes):
    model = model_for(genes[:3], genes[3:6], k=3)
    values = np.array(genes[6:])
    steps = model.problem.steps
    path = model.sample(values[None])[0]
    knots = model.knots(values[None])[0]
    # Knot i sits at parameter i of k + 1 segments: sample i * steps / (k + 1) when whole.
    for i in range(model.k + 2):
        at = i * steps / (model.k + 1)
        if float(at).is_integer():
            assert np.allclose(path[int(at)], knots[i])
    assert model.problem.cost(path) >= model.lower_bound - 1e-9


def test_scores_rank_limit_violations_below_collisions():
    model = model_for([0.0, 0.0, 0.0], [2.0, 0.0, 0.0], wall())
    outside = model.straight.copy()
    outside[1] = 3.5  # joint 2 of the first interior point beyond pi
    cost, violation = model.score(np.array([model.straight, outside]))
    assert 0 < violation[0] <= 1.0 < violation[1]
    assert np.all(np.isfinite(cost))


def test_seeds_start_with_the_line_and_stay_in_the_box():
    model = model_for([0.0, 0.0, 0.0], [2.0, 0.0, 0.0])
    seeds = initial_seeds(model, np.random.default_rng(0))
    assert np.allclose(seeds[0], model.straight)
    assert np.all((seeds >= model.lower) & (seeds <= model.upper))
    # Monotone timings cost exactly the straight line's T.
    cost, violation = model.score(seeds[1:2 * model.n + 1])
    assert np.all(violation == 0)
    assert np.allclose(cost, model.lower_bound, rtol=0.02)


def test_polish_only_accepts_certified_cheaper_paths():
    model = model_for([0.0, 0.0, 0.0], [2.0, 0.0, 0.0])
    detour = model.straight + 0.5
    cost, violation = model.score(detour[None])
    assert violation[0] == 0
    better, better_cost = polish(model, detour, float(cost[0]), deadline=np.inf)
    assert better_cost < cost[0]
    cost, violation = model.score(better[None])
    assert violation[0] == 0 and np.isclose(cost[0], better_cost)


def test_rrt_connect_and_shortcut_give_certified_polylines():
    obstacles = wall()
    checker = EdgeChecker(ARM, obstacles, 0.01)
    start, goal = np.zeros(3), np.array([2.0, 0.0, 0.0])
    rng = np.random.default_rng(2)
    path, why = rrt_connect(checker, start, goal, ARM.joint_limits, np.ones(3), rng, np.inf)
    assert why == '' and np.allclose(path[0], start) and np.allclose(path[-1], goal)
    short = shortcut(checker, path, rng, np.inf)
    assert np.allclose(short[0], start) and np.allclose(short[-1], goal)
    cost = lambda q: float(np.abs(np.diff(q, axis=0)).sum())  # noqa: E731
    partial = partial_shortcut(checker, short, rng, np.inf, cost, 0.0)
    assert np.allclose(partial[0], start) and np.allclose(partial[-1], goal)
    assert cost(partial) <= cost(short) + 1e-9
    for polyline in (path, short, partial):
        dense = np.concatenate([checker.pieces(a, b)[:-1] for a, b in zip(polyline[:-1],
                                                                          polyline[1:])]
                               + [polyline[-1:]])
        assert np.all(ARM.certify(dense, obstacles, 0.01))
        distance = independent_distance(dense, ARM.lengths, ARM.link_radius,
                                        obstacles.sphere_centers, obstacles.sphere_radii)
        assert distance >= 0.01 - 5e-4
    motion = np.abs(np.diff(short, axis=0)).sum()
    assert motion <= np.abs(np.diff(path, axis=0)).sum() + 1e-9


def test_rrt_connect_reports_why_it_stopped():
    arm = PlanarArm([1.0], link_radius=0.01)
    points = Obstacles(points=np.array([[0.0, 0.5, 0.0], [0.0, -0.5, 0.0]]))
    checker = EdgeChecker(arm, points, 0.0)
    path, why = rrt_connect(checker, np.zeros(1), np.array([3.0]), arm.joint_limits,
                            np.ones(1), np.random.default_rng(0), np.inf, max_nodes=200)
    assert path is None and why == 'nodes'
    path, why = rrt_connect(checker, np.zeros(1), np.array([3.0]), arm.joint_limits,
                            np.ones(1), np.random.default_rng(0), np.inf,
                            should_stop=lambda: True)
    assert path is None and why == 'cancelled'


def test_resampled_knots_keep_the_waypoints_and_spread_evenly():
    polyline = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.1], [3.0, 0.1]])
    knots = spread_knots(polyline, 8)
    assert len(knots) == 8
    for waypoint in polyline[1:-1]:
        assert np.any(np.all(np.isclose(knots, waypoint), axis=1))
    many = np.cumsum(np.ones((20, 2)), axis=0)
    assert len(spread_knots(many, 8)) == 8


def test_densify_keeps_the_motion():
    path = np.array([[0.0, 0.0], [1.0, 2.0], [1.0, -1.0]])
    dense = densify(path, 4)
    assert len(dense) == 9 and np.allclose(dense[::4], path)
    assert np.isclose(np.abs(np.diff(dense, axis=0)).sum(), np.abs(np.diff(path, axis=0)).sum())
