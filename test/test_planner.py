"""
The planner on the paper's case studies and on random scenes.

The quality thresholds come from PAPER_NOTES.md: T of the paper's own interior points (158.4 deg
for case 1, 111.73 deg for case 2) for the ``paper`` preset, and the C-space grid optimum
(108.39, 104.89 and 131.14 deg) for the ``default`` preset; "within 5 %" means at most 5 %
above. Every feasible plan is re-checked by the independent checker of the tests.
"""

from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from support.plans import assert_valid_plan
from support.scenes import known_path_problem, random_problem
from trajga_ros.cli.bench import load_optima
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.validate import FieldError
from trajga_ros.ga import PRESETS
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import PathModel, plan, PlanningProblem
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

SEEDS = range(10)
PAPER_T = {'paper_one_obstacle_neg': 158.4, 'paper_one_obstacle_pos': 158.4,
           'paper_four_obstacles': 111.73}
#: The grid optimum T (deg) of config/optima.yaml: the cost of a certified grid path, so an
#: upper bound on the true optimum, which a smooth path may beat by a little.
GRID_T = {name: cost for name, cost in load_optima().cost_deg.items() if cost is not None}


def _scenario(name):
    return load_scenario(config_path('scenarios', f'{name}.yaml'))


def _run(name, preset):
    scenario = _scenario(name)
    results = [plan(scenario.problem, scenario.ga_config(preset, seed=seed)) for seed in SEEDS]
    for result in results:
        if result.feasible:
            assert_valid_plan(scenario.problem, result)
    return results


@pytest.mark.parametrize('name', sorted(PAPER_T) + ['paper_near_start'])
def test_paper_preset_on_the_paper_cases(name):
    results = _run(name, 'paper')
    feasible = [r.cost_deg for r in results if r.feasible]
    assert len(feasible) >= 9
    if name in PAPER_T:
        assert np.median(feasible) <= 1.05 * PAPER_T[name]


@pytest.mark.parametrize('name', ['paper_one_obstacle_neg', 'paper_one_obstacle_pos',
                                  'paper_four_obstacles', 'paper_near_start'])
def test_default_preset_is_near_the_optimum(name):
    results = _run(name, 'default')
    costs = [r.cost_deg for r in results if r.feasible]
    assert len(costs) == len(SEEDS)
    assert np.median(costs) <= 1.05 * GRID_T[name]
    # The grid's 0.25 deg cells cost it at most a few tenths of a degree on these cases: a
    # plan far below it would mean a broken cost or a collision the checks missed.
    assert min(costs) >= GRID_T[name] - 0.5


@pytest.mark.parametrize('preset', ['paper', 'default'])
def test_the_strict_near_start_case_is_always_infeasible(preset):
    scenario = _scenario('paper_near_start_strict')
    for seed in range(5):
        result = plan(scenario.problem, scenario.ga_config(preset, seed=seed))
        assert result.outcome is Outcome.NO_VALID_PATH
        assert not result.feasible and result.reason
        assert len(result.joint_path) == 0 and result.trajectory is None


def test_equal_seeds_give_equal_plans():
    scenario = _scenario('paper_four_obstacles')
    first, second = (plan(scenario.problem, scenario.ga_config('default', seed=5))
                     for _ in range(2))
    assert_array_equal(first.joint_path, second.joint_path)
    assert first.best_history == second.best_history
    third = plan(scenario.problem, scenario.ga_config('default', seed=6))
    assert third.best_history != first.best_history


PAPER_ARM = TwoLinkArm()


def _problem(start=(1.7, 0.8), target=(-1.8, 0.2), obstacles=((-0.2, 1.5),), clearance=0.0,
             arm=PAPER_ARM, **kwargs):
    return PlanningProblem(arm, Scene(np.array(obstacles, dtype=float).reshape(-1, 2), clearance),
                           np.array(start), np.array(target), **kwargs)


@pytest.mark.parametrize(('kwargs', 'text'), [
    ({'start': (1.0,)}, 'start must be an [x, y] pair, got [1.0]'),
    ({'mu': 1.5}, 'mu must be a number in [0, 1], got 1.5'),
    ({'interior_points': -1}, 'interior_points must be an integer >= 0, got -1'),
    ({'steps': 2.0}, 'steps must be an integer >= 1, got 2.0'),
    ({'dense_factor': 0}, 'dense_factor must be an integer >= 1, got 0'),
    ({'path_tolerance': -0.1}, 'path_tolerance must be a finite number >= 0, got -0.1'),
    ({'max_velocity': [1.0, -1.0]}, 'max_velocity[1] must be a finite number > 0, got -1.0'),
    ({'search_bounds': [[1.0, -1.0], [0.0, 1.0]]}, 'search_bounds[0] must have lower < upper'),
])
def test_bad_problems_are_refused_naming_the_field(kwargs, text):
    with pytest.raises(FieldError) as caught:
        _problem(**kwargs)
    assert str(caught.value).startswith(text)


def test_problem_values_are_normalised():
    problem = _problem(start=np.array([[1.7, 0.8]]), max_acceleration=3, mu=np.float32(0.25))
    assert problem.start.shape == (2,) and problem.max_acceleration.tolist() == [3.0, 3.0]
    assert type(problem.mu) is float


@pytest.mark.parametrize('kwargs, outcome', [
    ({'start': (2.5, 0.0)}, Outcome.START_UNREACHABLE),
    ({'target': (0.0, 2.5)}, Outcome.GOAL_UNREACHABLE),
    ({'start': (1.7, -0.8)}, Outcome.START_UNREACHABLE),            # outside the joint limits
    ({'target': (-0.2, 1.45), 'clearance': 0.1}, Outcome.GOAL_IN_COLLISION),
    ({'obstacles': ((1.348, 0.445),), 'clearance': 0.01}, Outcome.START_IN_COLLISION),
    ({'start': (np.nan, 0.8)}, Outcome.INVALID_INPUT),
])
def test_bad_endpoints_are_reported_with_a_reason(kwargs, outcome):
    result = plan(_problem(**kwargs), 'default')
    assert result.outcome is outcome and result.outcome.is_input_error
    assert result.reason and not result.feasible and result.generations == 0


def test_no_interior_points_plans_the_direct_path():
    arm = TwoLinkArm(joint_limits=np.array([[-np.pi, np.pi], [0.0, np.pi]]))
    problem = _problem(obstacles=(), interior_points=0, arm=arm)
    result = plan(problem, 'paper')
    assert result.feasible and result.generations == 1 and len(result.interior_points) == 0
    # Without obstacles the straight joint motion is free: it has the least T of any path.
    assert result.path_source == 'straight_joint_motion'
    q = result.joint_path
    assert result.cost == pytest.approx(0.5 * np.abs(q[-1] - q[0]).sum())
    # The GA's own candidate, the Hermite path through two knots, is the straight line.
    model = PathModel(problem, q[0], 'cartesian')
    xy, _, valid = model.joint_paths(np.zeros((1, 0)), 40)
    xy = xy[:, 0].T
    direction = (xy[-1] - xy[0]) / np.linalg.norm(xy[-1] - xy[0])
    offset = xy - xy[0]
    assert valid.all()
    assert_allclose(offset[:, 0] * direction[1] - offset[:, 1] * direction[0], 0.0, atol=1e-9)


def test_start_equal_to_target_is_a_trivial_plan():
    result = plan(_problem(target=(1.7, 0.8)), 'default')
    assert result.feasible and result.cost == 0.0 and len(result.joint_path) == 1


def _free_problem():
    """Return a scene where every candidate is feasible: no obstacle, points near the chord."""
    arm = TwoLinkArm(joint_limits=np.array([[-np.pi, np.pi], [0.0, np.pi]]))
    return _problem(obstacles=(), interior_points=1, arm=arm,
                    search_bounds=np.array([[-0.1, 0.0], [0.45, 0.55]]))


def _blocked_problem():
    """Return the paper's strict near-start case: no path exists (see the test above)."""
    return _scenario('paper_near_start_strict').problem


def test_preemption_after_the_first_generation():
    config = PRESETS['paper'].with_overrides(seed=1)
    preempted = plan(_free_problem(), config, should_stop=lambda: True)
    assert preempted.generations == 1 and preempted.stop_reason == 'cancelled'
    assert preempted.outcome is Outcome.SUCCEEDED and 'preempted' in preempted.note
    blocked = plan(_blocked_problem(), config, should_stop=lambda: True)
    assert blocked.generations == 1 and blocked.stop_reason == 'cancelled'
    assert blocked.outcome is Outcome.PREEMPTED and len(blocked.joint_path) == 0


def test_a_time_budget_shorter_than_a_generation():
    config = PRESETS['paper'].with_overrides(seed=1, max_planning_time=1e-6)
    timed = plan(_free_problem(), config)
    assert timed.generations == 1 and timed.stop_reason == 'time'
    assert timed.outcome is Outcome.SUCCEEDED and 'time budget reached' in timed.note
    blocked = plan(_blocked_problem(), config)
    assert blocked.generations == 1 and blocked.outcome is Outcome.TIMED_OUT
    assert 'max_planning_time' in blocked.reason
    # Elsewhere the outcome is generation 1's: pinned by a run of one generation, no budget.
    problem = _problem()
    timed = plan(problem, config)
    reference = plan(problem, config.with_overrides(generations=1, max_planning_time=60.0))
    assert timed.generations == 1 and timed.stop_reason == 'time'
    assert timed.feasible == reference.feasible
    assert_array_equal(timed.joint_path, reference.joint_path)
    assert timed.outcome is (Outcome.SUCCEEDED if reference.feasible else Outcome.TIMED_OUT)


_RANDOM_SETTINGS = {'population_size': 24, 'generations': 25, 'stagnation_generations': 0}


# Derandomized: CI must be reproducible; the examples still cover hundreds of obstacles.
@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(0, 12),
       clearance=st.sampled_from([0.0, 0.02, 0.1]), k=st.integers(0, 4),
       space=st.sampled_from(['cartesian', 'polar']))
def test_every_feasible_plan_passes_the_independent_check(seed, count, clearance, k, space):
    """Obstacles anywhere, a path may not exist: whatever the answer, it is never a wrong one."""
    problem = random_problem(seed, count, clearance, k)
    config = PRESETS['default'].with_overrides(seed=seed % 2**31, path_space=space,
                                               **_RANDOM_SETTINGS)
    result = plan(problem, config)
    if result.feasible:
        assert_valid_plan(problem, result)
    else:
        assert result.reason and len(result.joint_path) == 0


#: Success rates (measured: 0.99 polar, 0.97 Cartesian with k >= 1) the planner must keep on
#: scenes with a known path, with the small settings above.
MIN_SUCCESS = {'polar': 0.9, 'cartesian': 0.8}


def test_plans_succeed_where_a_path_is_known():
    """
    Obstacles away from a known path: the planner must find one, nearly always.

    The known path is the arc about the base that the polar path space draws without interior
    points: with ``k = 0`` in polar space the plan must succeed every time; otherwise at the
    rates of :data:`MIN_SUCCESS` (the Cartesian direct line, k = 0, has no known path).
    """
    outcomes = {'polar': [], 'cartesian': []}

    @settings(max_examples=60, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(seed=st.integers(0, 2**32 - 1), count=st.integers(0, 12),
           clearance=st.sampled_from([0.0, 0.02, 0.1]), k=st.integers(0, 4),
           space=st.sampled_from(['cartesian', 'polar']))
    def run(seed, count, clearance, k, space):
        problem, _ = known_path_problem(seed, count, clearance, k)
        config = PRESETS['default'].with_overrides(seed=seed % 2**31, path_space=space,
                                                   **_RANDOM_SETTINGS)
        result = plan(problem, config)
        if result.feasible:
            assert_valid_plan(problem, result)
        if space == 'polar' and k == 0:
            assert result.feasible, result.reason
        if space == 'polar' or k > 0:
            outcomes[space].append(result.feasible)

    run()
    for space, feasible in outcomes.items():
        assert len(feasible) >= 15, space
        assert np.mean(feasible) >= MIN_SUCCESS[space], (space, np.mean(feasible))


def test_a_path_through_the_unreachable_hole_is_never_feasible():
    """Regression: with a full-turn joint 1, unreachable samples once counted as valid."""
    arm = TwoLinkArm(link_lengths=np.array([1.0, 0.5]),
                     joint_limits=np.array([[-np.pi, np.pi], [0.0, np.pi]]))
    problem = _problem(start=(1.0, 0.3), target=(-0.3, -1.0), obstacles=(), arm=arm,
                       interior_points=0)
    # The paper preset's Cartesian line from start to target passes 0.49 m from the base,
    # inside the hole of radius 0.5 m: the GA's one candidate is infeasible.
    model = PathModel(problem, arm.inverse(problem.start), 'cartesian')
    _, violation = model.evaluate(np.zeros((1, 0)))
    assert violation[0] > 0
    # The plan is the straight joint motion, which goes round the hole.
    result = plan(problem, 'paper')
    assert result.path_source == 'straight_joint_motion'
    assert_valid_plan(problem, result)


def test_dozens_of_obstacles_with_clearance():
    rng = np.random.default_rng(8)
    angles = rng.uniform(np.radians(200), np.radians(340), 40)   # all below the x axis
    obstacles = np.stack([1.5 * np.cos(angles), 1.5 * np.sin(angles)], axis=1)
    problem = _problem(obstacles=obstacles, clearance=0.05, interior_points=3)
    result = plan(problem, 'default')
    assert_valid_plan(problem, result)


def test_interior_points_are_reported_in_the_order_the_path_visits_them():
    scenario = _scenario('paper_four_obstacles')
    result = plan(scenario.problem, scenario.ga_config('paper', seed=2))
    points = result.interior_points
    direction = scenario.problem.target - scenario.problem.start
    assert points.shape == (3, 2) and np.all(np.diff(points @ direction) >= 0)
    # The path passes through each of them, in that order.
    distance = np.linalg.norm(result.ee_path[:, None, :] - points[None, :, :], axis=-1)
    visits = np.argmin(distance, axis=0)
    assert np.all(distance[visits, np.arange(3)] < 1e-9) and np.all(np.diff(visits) > 0)
