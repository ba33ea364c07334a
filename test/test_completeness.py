"""
Issue 12, one family at a time: no false failures, no false refusals, proven infeasibility.

Each test draws its own scenes (several, never one tuned instance) and takes its ground truth
from the C-space grid (benchmarks' grid optimum, a certified path) or from a path that exists by
construction; every plan is checked by the independent checker (benchmarks.families.verified).
"""

import dataclasses
import math

import numpy as np
import pytest
from trajga_ros.cli.bench import load_optima
from trajga_ros.core.objective import joint_weights
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import PRESETS, run_ga
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario, scenario_from_dict
from trajga_ros.planning import cspace, plan, PlanningProblem
from trajga_ros.planning.fallback import search_joint_space
from trajga_ros.planning.problem import end_configurations
from trajga_ros.robot.two_link.collision import link_distances, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

from benchmarks.families import verified

PAPER = TwoLinkArm()
WIDE = TwoLinkArm(joint_limits=np.radians([[-90.0, 180.0], [0.0, 180.0]]))
GRID_T = load_optima().cost_deg


def default(seed: int = 0, **overrides):
    return PRESETS['default'].with_overrides(seed=seed, **overrides)


def problem_of(arm, q_start, q_target, obstacles=(), clearance=0.0, **kwargs):
    q_start, q_target = np.asarray(q_start, float), np.asarray(q_target, float)
    return PlanningProblem(arm, Scene(np.array(obstacles, float).reshape(-1, 2), clearance),
                           arm.forward(q_start), arm.forward(q_target), **kwargs)


def optimum(problem, resolution_deg=0.5):
    """Compute the grid optimum T (rad) over every start and target configuration, or None."""
    _, _, starts, targets = end_configurations(problem)
    found = cspace.search(problem.arm, problem.scene, joint_weights(problem.mu), starts,
                          targets, math.radians(resolution_deg))
    return found.cost if found.found else None


def solved(problem, result):
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    assert verified(problem, result.joint_path)
    return result


def paper_case(name):
    return load_scenario(config_path('scenarios', f'{name}.yaml'))


# --- 1. ends on a joint limit ---------------------------------------------------------------

@pytest.mark.parametrize('q_target', [(180.0, 60.0), (0.0, 60.0), (180.0, 0.0), (90.0, 180.0)])
def test_a_target_on_a_joint_limit_is_planned_not_refused(q_target):
    q_start = np.radians([40.0, 50.0])
    problem = problem_of(PAPER, q_start, np.radians(q_target))
    result = solved(problem, plan(problem, default()))
    assert np.all(result.joint_path >= 0.0) and np.all(result.joint_path <= np.pi)


def test_a_start_on_a_joint_limit_is_planned_around_an_obstacle():
    for q_start in ((0.0, 70.0), (180.0, 30.0), (0.0, 180.0 - 1e-9)):
        q_start = np.radians(q_start)
        q_target = np.radians([90.0, 40.0])
        middle = PAPER.forward(0.5 * (q_start + q_target))
        problem = problem_of(PAPER, q_start, q_target, [middle])
        solved(problem, plan(problem, default()))


# --- 2. the stretched and the folded arm ----------------------------------------------------

@pytest.mark.parametrize('seed', range(4))
def test_plans_leave_the_stretched_arm_with_the_smooth_model(seed):
    """Regression: from q = (0, 0) every dense check failed (joint 1 dipped below 0)."""
    rng = np.random.default_rng(seed)
    q_target = np.radians([rng.uniform(20, 170), rng.uniform(20, 160)])
    obstacle = PAPER.forward(0.5 * q_target) + rng.normal(0.0, 0.1, 2)
    problem = problem_of(PAPER, [0.0, 0.0], q_target, [obstacle], 0.02)
    if end_configurations(problem)[0] is not Outcome.SUCCEEDED:
        pytest.skip('the obstacle drawn touches an end')
    result = solved(problem, plan(problem, default(seed)))
    assert result.cost <= 1.05 * optimum(problem)


@pytest.mark.parametrize('flat', [True, False])
def test_the_smooth_model_leaves_the_stretched_arm_only_along_the_circle(flat, monkeypatch):
    """The root cause: a path leaving (2, 0) radially swings joint 1 below its limit 0."""
    from trajga_ros.planning import model as model_module
    from trajga_ros.planning.planner import first_dense_feasible

    if not flat:
        monkeypatch.setattr(model_module, 'FLAT_END_SINE', 0.0)
    feasible = 0
    for q_target in ((5.2, 40.1), (90.0, 60.0), (148.6, 50.2)):
        problem = problem_of(PAPER, [0.0, 0.0], np.radians(q_target), [[-0.2, 1.5]])
        model = model_module.PathModel(problem, np.zeros(2), 'polar')
        bounds = PAPER.workspace_bounds()
        ga = run_ga(model.evaluate, np.tile(bounds[:, 0], 2), np.tile(bounds[:, 1], 2),
                    default(1), kernel=model.kernel_spec())
        feasible += first_dense_feasible(model, ga.candidates[ga.candidate_violations == 0]) \
            is not None
    assert feasible == (3 if flat else 0)


def test_plans_reach_the_folded_arm_of_unequal_links():
    arm = TwoLinkArm(np.array([1.0, 0.6]), np.array([[0.0, np.pi], [0.0, np.pi]]))
    for q_start in ((30.0, 60.0), (150.0, 20.0)):
        problem = problem_of(arm, np.radians(q_start), np.radians([100.0, 180.0]),
                             [arm.forward(np.radians([70.0, 90.0]))])
        result = solved(problem, plan(problem, default()))
        assert result.cost <= 1.05 * optimum(problem)


# --- 3. joint 1 over more than a turn -------------------------------------------------------

@pytest.mark.parametrize('limits_deg', [(-200.0, 200.0), (-270.0, 270.0)])
def test_the_start_takes_the_turn_of_joint_1_nearest_the_target(limits_deg):
    """The pose at 168.5 deg is also -191.5 deg; from there the target is 342 deg away."""
    arm = TwoLinkArm(joint_limits=np.radians([limits_deg, (0.0, 180.0)]))
    for q1_target in (150.0, 120.0):
        problem = problem_of(arm, np.radians([168.5, 30.0]), np.radians([q1_target, 50.0]),
                             [arm.forward(np.radians([0.5 * (168.5 + q1_target), 90.0]))])
        result = solved(problem, plan(problem, default()))
        # The least motion of joint 1 between the turns of the start and of the target.
        moved = math.degrees(abs(result.joint_path[-1, 0] - result.joint_path[0, 0]))
        assert moved == pytest.approx(168.5 - q1_target)
        assert result.cost <= 1.02 * optimum(problem)
        # Pinned to the other turn (the arm's joint state), the plan starts there.
        # Pinned to the other turn (the arm's joint state), the plan starts there, or fails:
        # from -191.5 deg, joint 1 sweeps link 2 past the obstacle, which may shut the way.
        pinned = dataclasses.replace(problem, start_joints=np.radians([-191.5, 30.0]))
        result = plan(pinned, default())
        if result.outcome is not Outcome.NO_VALID_PATH:
            solved(pinned, result)
            assert math.degrees(result.joint_path[0, 0]) == pytest.approx(-191.5)


def test_start_joints_that_do_not_match_the_start_are_refused():
    problem = problem_of(PAPER, np.radians([40.0, 50.0]), np.radians([120.0, 40.0]))
    for joints, outcome in (([0.5, 0.5], Outcome.INVALID_INPUT),
                            ([np.nan, 0.5], Outcome.INVALID_INPUT),
                            (np.radians([90.0, -50.0]), Outcome.START_UNREACHABLE)):
        result = plan(dataclasses.replace(problem, start_joints=np.array(joints)), default())
        assert result.outcome is outcome and result.reason


# --- 4. narrow passages, large clearance, small arms ----------------------------------------

@pytest.mark.parametrize('clearance', [0.1, 0.2])
def test_the_four_obstacles_with_a_large_clearance(clearance):
    """Regression: at 0.2 m the GA found nothing, or a path at 3.3 x the optimum."""
    scenario = paper_case('paper_four_obstacles')
    problem = dataclasses.replace(scenario.problem,
                                  scene=Scene(scenario.problem.scene.obstacles, clearance))
    best = optimum(problem)
    costs = [solved(problem, plan(problem, default(seed))).cost for seed in range(3)]
    assert np.median(costs) <= 1.05 * best


@pytest.mark.parametrize('name', ['paper_one_obstacle_neg', 'paper_four_obstacles',
                                  'paper_near_start'])
def test_the_paper_cases_scaled_to_1_cm_links(name):
    """Angles do not scale: T is the paper's; the margins are a fraction of the reach."""
    tiny = scenario_from_dict(_scaled(_plain(paper_case(name)), 0.01)).problem
    assert tiny.arm.outer_radius == pytest.approx(0.02)
    assert tiny.execution_margin == pytest.approx(1e-5)
    result = solved(tiny, plan(tiny, default()))
    assert result.cost_deg <= 1.05 * GRID_T[name]


def _corridor(rng):
    """Obstacles 4-10 mm beyond the clearance on both sides of the straight joint motion."""
    while True:
        q = np.radians(np.stack([rng.uniform(20, 160, 2), rng.uniform(30, 150, 2)], axis=1))
        path = q[0] + np.linspace(0.0, 1.0, 2000)[:, None] * (q[1] - q[0])
        candidates = rng.uniform(-2.0, 2.0, (4000, 2))
        distance = link_distances(path, PAPER.link_lengths, candidates).min(axis=(0, 1))
        walls = candidates[(distance > 0.024) & (distance < 0.03)]
        if len(walls) >= 5:
            return problem_of(PAPER, q[0], q[1], walls, 0.02)


def test_a_corridor_a_few_mm_wider_than_twice_the_clearance_is_solved_never_proven():
    rng = np.random.default_rng(4)
    for _ in range(3):
        problem = _corridor(rng)
        result = solved(problem, plan(problem, default()))
        assert not result.proven_infeasible


# --- 5. few steps -----------------------------------------------------------------------------

@pytest.mark.parametrize('steps', [1, 2, 5])
@pytest.mark.parametrize('name', ['paper_one_obstacle_neg', 'paper_four_obstacles'])
def test_few_steps_are_planned(name, steps):
    """Regression: steps 5 (or 1) failed with any budget; long intervals are now halved."""
    problem = dataclasses.replace(paper_case(name).problem, steps=steps)
    result = solved(problem, plan(problem, default()))
    assert result.cost_deg <= 1.05 * GRID_T[name]


# --- 6. quality -------------------------------------------------------------------------------

def test_more_interior_points_are_no_worse():
    scenario = paper_case('paper_four_obstacles')
    medians = {}
    for k in (3, 5, 8):
        problem = dataclasses.replace(scenario.problem, interior_points=k)
        medians[k] = np.median([solved(problem, plan(problem, default(seed))).cost_deg
                                for seed in range(5)])
    assert medians[5] <= 1.01 * medians[3] and medians[8] <= 1.01 * medians[3]
    assert max(medians.values()) <= 1.03 * GRID_T['paper_four_obstacles']


def test_near_the_reach_the_straight_joint_motion_is_planned_when_free():
    rng = np.random.default_rng(6)
    for _ in range(3):
        q = np.radians(np.stack([rng.uniform(10, 170, 2), rng.uniform(0.0, 3.0, 2)], axis=1))
        problem = problem_of(PAPER, q[0], q[1], [[0.0, 0.5]] if q[0, 0] > 100 else [])
        result = solved(problem, plan(problem, default()))
        assert result.path_source == 'straight_joint_motion'
        assert result.cost == pytest.approx(0.5 * np.abs(q[1] - q[0]).sum(), rel=1e-9)


def test_a_target_a_hair_from_the_start_gives_no_motion():
    for q_start in ((40.0, 50.0), (100.0, 1.0), (10.0, 170.0)):
        start = PAPER.forward(np.radians(q_start))
        problem = PlanningProblem(PAPER, Scene(np.array([[-0.2, 1.5]])), start,
                                  start + np.array([1e-7, -1e-7]))
        result = solved(problem, plan(problem, default()))
        assert result.path_source == 'straight_joint_motion'     # the least T there is
        assert result.cost < 1e-4 and np.ptp(result.joint_path, axis=0).max() < 1e-4


# --- 7. mu of 0 or 1 ----------------------------------------------------------------------

@pytest.mark.parametrize('mu', [0.0, 1.0])
def test_mu_of_exactly_0_or_1_is_planned(mu):
    data = _plain(paper_case('paper_one_obstacle_neg'))
    problem = scenario_from_dict({**data, 'mu': mu}).problem
    result = solved(problem, plan(problem, default()))
    moved = np.abs(np.diff(result.joint_path, axis=0)).sum(axis=0)
    assert result.cost == pytest.approx(moved @ [mu, 1.0 - mu])
    assert result.cost <= 1.05 * optimum(problem) + 1e-9


# --- 8. proven infeasibility --------------------------------------------------------------

def test_the_strict_case_is_reported_proven():
    scenario = paper_case('paper_near_start_strict')
    for preset in ('default', 'paper'):
        result = plan(scenario.problem, scenario.ga_config(preset, seed=0))
        assert result.outcome is Outcome.NO_VALID_PATH and result.proven_infeasible
        assert 'no collision-free path exists (proven: ' in result.reason
        assert result.reason.startswith('no collision-free path found in ')


@pytest.mark.parametrize('seed', range(3))
def test_a_wall_without_a_gap_is_reported_proven(seed):
    """Points along a ray from the base, closer than 2c: link 1 must pass over it."""
    rng = np.random.default_rng(seed)
    # Link 2 points away from the wall at both ends (stretched at the start).
    q = np.radians([[rng.uniform(10, 60), 0.0], [rng.uniform(120, 170), 40.0]])
    alpha = rng.uniform(q[0, 0] + 0.2, q[1, 0] - 0.2)
    radii = np.arange(0.3, 2.0, 0.03)
    wall = np.stack([radii * np.cos(alpha), radii * np.sin(alpha)], axis=1)
    problem = problem_of(PAPER, q[0], q[1], wall, 0.02)
    result = plan(problem, default(seed))
    assert result.outcome is Outcome.NO_VALID_PATH and result.proven_infeasible
    assert 'no collision-free path exists (proven' in result.reason


def test_none_found_is_not_a_proof():
    """Pockets whose gap (2c + 5 cm) a fine grid threads: a coarse one does not, nor proves."""
    from benchmarks.family_scenes import _wall

    rng = np.random.default_rng(1)
    for _ in range(2):
        problem = scenario_from_dict(_wall(rng, 0.05)).problem
        _, _, starts, targets = end_configurations(problem)
        if end_configurations(problem)[0] is not Outcome.SUCCEEDED or optimum(problem) is None:
            continue
        search = search_joint_space(problem, starts, targets, max_nodes=2_000)
        assert not search.proven
        if not search.found:
            assert search.reason().startswith('none found within the budget')


# --- helpers ------------------------------------------------------------------------------

def _plain(scenario):
    problem = scenario.problem
    return {'arm': {'link_lengths': problem.arm.link_lengths.tolist(),
                    'joint_limits': problem.arm.joint_limits.tolist()},
            'start': problem.start.tolist(), 'target': problem.target.tolist(),
            'obstacles': problem.scene.obstacles.tolist(),
            'clearance': problem.scene.clearance, 'mu': problem.mu,
            'interior_points': problem.interior_points}


def _scaled(data, factor):
    from benchmarks.family_scenes import _scaled as scaled

    return scaled(data, factor)
