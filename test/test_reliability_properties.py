"""
Reliability, properties over random scenes (hypothesis, derandomized so that CI is reproducible).

test_planner.py already checks that every plan reported feasible on a random scene passes the
independent dense check and ends at the target, and that the planner succeeds where a path is
known to exist. Here: equal seeds give equal plans; the GA never ends with a worse best than its
initial population; a plan cut short by ``max_planning_time`` is what the GA stopped after as
many generations gives (the best collision-free path so far, or a clear failure), never a
colliding one; and what a controller executes (the trajectory played back as
joint_trajectory_controller interpolates it, between the checked waypoints) keeps the clearance
too. The properties that are about successful plans run on scenes with a known path
(:func:`support.scenes.known_path_problem`) and require most plans to succeed.
"""

from __future__ import annotations

import math
from typing import Any

from hypothesis import event, given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_array_equal
import pytest
from support.plans import assert_valid_plan
from support.scenes import known_path_problem, random_problem
from trajga_ros.control.playback import JointSample, Playback
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import PRESETS, rank_order, run_ga
from trajga_ros.planning import PathModel, plan, PlanningProblem

from benchmarks.independent_check import link_segments, point_segment_distance

pytestmark = pytest.mark.timeout(120)

#: Small GA settings: properties need many scenes, not good plans.
SMALL = {'population_size': 16, 'generations': 15, 'stagnation_generations': 0}
PROPERTY = settings(max_examples=25, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


scenes = {'seed': st.integers(0, 2**31 - 1), 'count': st.integers(0, 10),
          'clearance': st.sampled_from([0.0, 0.02, 0.1]), 'k': st.integers(0, 3),
          'preset': st.sampled_from(['paper', 'default'])}


#: Fraction of plans that must succeed on scenes with a known path, with the small settings
#: above (measured on other seeds: 0.8 for the paper preset, 0.97 for the default one).
MIN_SUCCESS = 0.75


def test_equal_seeds_give_equal_plans_on_random_scenes() -> None:
    """Equal plans, failures and successes alike; enough successes to compare trajectories."""
    feasible = []

    @PROPERTY
    @given(**scenes)
    def run(seed: int, count: int, clearance: float, k: int, preset: str) -> None:
        problem, _ = known_path_problem(seed, count, clearance, k)
        config = PRESETS[preset].with_overrides(seed=seed, **SMALL)
        first, second = plan(problem, config), plan(problem, config)
        event(first.outcome.value)
        assert first.outcome is second.outcome and first.reason == second.reason
        assert_array_equal(first.joint_path, second.joint_path)
        assert_array_equal(first.interior_points, second.interior_points)
        assert first.best_history == second.best_history
        assert first.cost == second.cost or (math.isinf(first.cost) and math.isinf(second.cost))
        if first.feasible:
            assert_array_equal(first.trajectory.t, second.trajectory.t)
        feasible.append(first.feasible)

    run()
    assert np.mean(feasible) >= MIN_SUCCESS, feasible


class FirstGeneration:
    """Wrap an evaluator and keep what it returned for its first call (generation 1)."""

    def __init__(self, evaluate: Any) -> None:
        self.evaluate = evaluate
        self.first: tuple[np.ndarray, np.ndarray] | None = None

    def __call__(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cost, violation = self.evaluate(values)
        if self.first is None:
            self.first = (np.asarray(cost, dtype=float), np.asarray(violation, dtype=float))
        return cost, violation


@PROPERTY
@given(**scenes, generations=st.integers(1, 30), elitism=st.sampled_from([None, 0]))
def test_the_ga_never_ends_worse_than_its_initial_population(
        seed: int, count: int, clearance: float, k: int, preset: str, generations: int,
        elitism: int | None) -> None:
    """Best first by (violation, cost), as the GA ranks: not above generation 1's best."""
    problem = random_problem(seed, count, clearance, max(k, 1))
    q_start = problem.arm.inverse(problem.start)
    if np.isnan(q_start).any():
        return
    overrides = {**SMALL, 'generations': generations, 'seed': seed}
    if elitism is not None:
        overrides['elitism'] = elitism  # the paper's GA keeps no elite: the best can be lost
    config = PRESETS[preset].with_overrides(**overrides)
    model = PathModel(problem, q_start, config.path_space)
    evaluate = FirstGeneration(model.evaluate)
    bounds = problem.arm.workspace_bounds()
    result = run_ga(evaluate, np.tile(bounds[:, 0], problem.interior_points),
                    np.tile(bounds[:, 1], problem.interior_points), config)
    cost, violation = evaluate.first
    best = rank_order(cost, violation)[0]
    event('feasible at generation 1' if violation[best] == 0 else 'infeasible at generation 1')
    event('improved' if (result.best_violation, result.best_cost) < (violation[best], cost[best])
          else 'not improved')
    assert (result.best_violation, result.best_cost) <= (violation[best], cost[best])
    history = np.array(result.best_history)
    finite = history[np.isfinite(history)]
    assert np.all(np.diff(finite) <= 0)  # the best so far never gets worse
    if violation[best] == 0:
        assert result.feasible and history[0] == cost[best]


@PROPERTY
@given(**scenes, budget=st.sampled_from([1e-6, 1e-3, 0.01]))
def test_a_plan_cut_short_by_its_budget_is_never_a_colliding_one(
        seed: int, count: int, clearance: float, k: int, preset: str, budget: float) -> None:
    """
    Check a plan stopped by the clock against the same GA stopped after as many generations.

    The GA is deterministic and checks the clock between generations, so the plan is what
    that generation count gives: the best collision-free path so far, or TIMED_OUT where
    the count alone gives NO_VALID_PATH; never a colliding path. The joint-space search, which
    follows a GA that finds nothing, rarely has time left here (the reference goes without);
    when it does, it may prove that no path exists.
    """
    problem = random_problem(seed, count, clearance, k)
    config = PRESETS[preset].with_overrides(seed=seed, generations=10**6,
                                            stagnation_generations=0,
                                            max_planning_time=budget)
    result = plan(problem, config)
    event(f'{result.outcome.value}, stopped by {result.stop_reason or "-"}')
    if result.outcome.is_input_error:
        return
    reference = plan(problem, config.with_overrides(generations=result.generations,
                                                    max_planning_time=60.0),
                     joint_space_search=False)
    assert result.feasible == reference.feasible
    assert_array_equal(result.joint_path, reference.joint_path)
    if result.feasible:
        assert_valid_plan(problem, result)
        if result.stop_reason == 'time':
            assert 'best collision-free path found so far' in result.note
    else:
        # Out of time; or, when the joint-space search fits in what is left, a proof.
        assert result.outcome is Outcome.TIMED_OUT or (
            result.outcome is Outcome.NO_VALID_PATH and result.proven_infeasible), result.outcome
        assert result.reason and len(result.joint_path) == 0 and result.trajectory is None


def executed_clearance(problem: PlanningProblem, result: Any, samples: int = 3000) -> float:
    """Smallest link-obstacle distance (m) of the trajectory played like the controller."""
    trajectory = result.trajectory
    arrays = trajectory
    playback = Playback(arrays, JointSample.at_rest(trajectory.q[0]))
    # Every waypoint and the instants between them.
    times = np.union1d(np.linspace(0.0, trajectory.duration, samples), trajectory.t)
    q = np.array([playback.sample(t)[0].q for t in times])
    obstacles = problem.scene.obstacles
    return min(float(point_segment_distance(segment[:, 0], segment[:, 1], obstacles).min())
               for segment in link_segments(q, problem.arm.link_lengths))


def test_the_executed_trajectory_keeps_the_clearance() -> None:
    """Between waypoints the controller follows quintics, not the checked straight lines."""
    feasible = []

    @settings(max_examples=40, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(seed=st.integers(0, 2**31 - 1), count=st.integers(1, 10),
           clearance=st.sampled_from([0.0, 0.02, 0.1]), k=st.integers(1, 4),
           space=st.sampled_from(['cartesian', 'polar']))
    def run(seed: int, count: int, clearance: float, k: int, space: str) -> None:
        problem, _ = known_path_problem(seed, count, clearance, k)
        config = PRESETS['default'].with_overrides(seed=seed, path_space=space, **SMALL)
        result = plan(problem, config)
        event(result.outcome.value)
        if result.feasible:
            assert executed_clearance(problem, result) >= clearance
        feasible.append(result.feasible)

    run()
    assert np.mean(feasible) >= MIN_SUCCESS, feasible
