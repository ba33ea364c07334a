"""The task-space form for planar chains (issue 18, item 3), held to the independent checker."""

from __future__ import annotations

from itertools import combinations

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from trajga_ros.cli.plan_chain import chain_problem, load_robot
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.chain_scenario import load_any_scenario
from trajga_ros.io.paths import config_path
from trajga_ros.planning import PATH_SOURCES
from trajga_ros.planning.joint_space import JointSpaceProblem
from trajga_ros.planning.task_space_chain import (
    plan,
    plan_both,
    PlanarChain,
    TASK_SPACE_CONFIG,
    TASK_SPACE_SOURCES,
)
from trajga_ros.planning.task_space_chain.both import winner
from trajga_ros.planning.task_space_chain.ends import check_ends
from trajga_ros.planning.task_space_chain.geometry import unwrap, wrap
from trajga_ros.planning.task_space_chain.model import TaskSpaceModel
from trajga_ros.robot import PoseGoal
from trajga_ros.robot.chain.robot import ChainRobot

from benchmarks.chain_check import check_path
from benchmarks.planar_chains import chain_urdf, solvable_scene, unsolvable_scene

PLANAR = config_path('scenarios', 'planar_chains')


def _scene(path):
    scenario = load_any_scenario(path)
    robot = load_robot(scenario)
    return scenario, robot, chain_problem(scenario, robot)


def _config(budget: float = 2.0, seed: int = 1):
    return TASK_SPACE_CONFIG.with_overrides(max_planning_time=budget, seed=seed)


def _assert_certified(scenario, robot, problem, result):
    """Certified by the robot, inside the limits, and accepted by the independent checker."""
    q = result.joint_path
    assert result.path_source in TASK_SPACE_SOURCES
    assert set(TASK_SPACE_SOURCES) <= set(PATH_SOURCES)
    assert np.allclose(q[0], problem.start)
    assert np.all(robot.within_limits(q))
    assert np.all(robot.certify(q, problem.obstacles, problem.clearance))
    spec = scenario.robot
    verdict = check_path(str(spec.urdf), None, list(spec.joints), dict(spec.fixed_joints),
                         spec.base_link, scenario.obstacles, q, scenario.clearance)
    assert verdict.ok, verdict.reason
    assert result.cost == pytest.approx(float(problem.cost(q)))
    assert result.ee_path.shape == (len(q), 3)
    assert np.all(np.abs(result.trajectory.qd) <= problem.max_velocity * 1.001)


@pytest.fixture(scope='module')
def planar3():
    return _scene(PLANAR / 'example_planar3_001.yaml')


def test_the_planar_model_is_the_robots_kinematics_and_its_inverse_reaches_back(planar3):
    _, robot, _ = planar3
    chain = PlanarChain.of(robot)
    rng = np.random.default_rng(3)
    limits = robot.joint_limits
    q = rng.uniform(limits[:, 0], limits[:, 1], (200, robot.dof))
    assert np.allclose(chain.tip(q), robot.tip_position(q)[:, :2], atol=1e-9)
    assert np.allclose(chain.joints(chain.absolute(q)), q)
    for pair in ((0, 1), (0, 2), (1, 2)):
        free = [i for i in range(robot.dof) if i not in pair]
        branch = np.sign(np.sin(chain.elbow(q, pair)))
        for sign in (1.0, -1.0):
            mine = branch == sign
            back, out = chain.inverse(chain.tip(q[mine]), q[mine][:, free], pair, sign)
            assert np.all(out == 0)
            assert np.allclose(wrap(back - q[mine]), 0.0, atol=1e-7)
    branch = np.sign(np.sin(chain.link_elbow(q)))
    for sign in (1.0, -1.0):
        mine = branch == sign
        back, out = chain.inverse_absolute(chain.tip(q[mine]), chain.absolute(q[mine])[:, 2:],
                                           sign)
        assert np.all(out == 0)
        assert np.allclose(wrap(back - q[mine]), 0.0, atol=1e-7)
    far = chain.tip(q[:1]) + 10.0
    assert chain.inverse(far, q[:1, 2:], (0, 1), 1.0)[1][0] > 0
    assert chain.inverse_absolute(far, q[:1, 2:], 1.0)[1][0] > 0


def test_a_robot_that_is_not_a_planar_chain_is_refused(tmp_path):
    urdf = chain_urdf('tilted', (0.5, 0.4, 0.3), np.array([[-3, 3], [-2.6, 2.6], [-2.6, 2.6]]))
    tilted = urdf.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>', 1)
    robot = ChainRobot.from_urdf(tilted, 'base_link', 'tool0')
    with pytest.raises(ValueError, match='planar'):
        PlanarChain.of(robot)
    problem = JointSpaceProblem(robot, load_any_scenario(PLANAR / 'example_planar3_001.yaml')
                                .obstacles, np.zeros(3), np.full(3, 0.3))
    result = plan(problem, _config())
    assert result.outcome is Outcome.INVALID_INPUT and 'planar' in result.reason


@pytest.mark.parametrize('seed,links', [(330, 3), (331, 3), (340, 4), (341, 4)])
def test_own_solvable_scenes_of_3_and_4_links_are_solved_and_pass_the_checker(tmp_path, seed,
                                                                              links):
    scenario, robot, problem = _scene(solvable_scene(seed, links=links).write(tmp_path))
    result = plan(problem, _config(budget=5.0))
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    _assert_certified(scenario, robot, problem, result)
    assert np.allclose(result.joint_path[-1], problem.goal)
    assert result.cost >= float(np.abs(problem.goal - problem.start).sum()) - 1e-9
    assert result.interior_points.shape == (problem.interior_points, links)


def test_a_position_goal_frees_the_goals_redundancy(planar3):
    scenario, robot, problem = planar3
    result = plan(problem, _config())
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    _assert_certified(scenario, robot, problem, result)
    assert np.linalg.norm(result.ee_path[-1, :2] - problem.goal.position[:2]) \
        <= problem.goal.tolerance


def test_the_same_seed_gives_the_same_path(tmp_path):
    _, _, problem = _scene(solvable_scene(331, links=3).write(tmp_path))
    # A budget the search never reaches: only the seed decides (the GA stops by stagnation).
    first = plan(problem, _config(budget=60.0, seed=4))
    again = plan(problem, _config(budget=60.0, seed=4))
    assert first.feasible
    assert np.array_equal(first.joint_path, again.joint_path)


@pytest.mark.parametrize('name,outcome,words', [
    ('example_planar4_008', Outcome.START_IN_COLLISION, 'from collision'),
    ('example_planar5_010', Outcome.GOAL_IN_COLLISION, 'from collision'),
    ('example_planar3_011', Outcome.NO_VALID_PATH, 'other branch')])
def test_refusals_of_shipped_scenes_say_why(name, outcome, words):
    _, _, problem = _scene(PLANAR / f'{name}.yaml')
    result = plan(problem, _config())
    assert result.outcome is outcome
    assert words in result.reason and not result.feasible and len(result.joint_path) == 0


def test_refusals_of_bad_ends(planar3):
    scenario, robot, problem = planar3
    limits = robot.joint_limits
    outside = problem.start.copy()
    outside[1] = limits[1, 1] + 0.1
    cases = [({'start': outside}, Outcome.START_UNREACHABLE),
             ({'goal': PoseGoal(np.array([50.0, 0.0, 0.0]))}, Outcome.GOAL_UNREACHABLE),
             ({'goal': PoseGoal(problem.goal.position, np.array([0.0, 0.0, 0.0, 1.0]))},
              Outcome.INVALID_INPUT)]
    for change, outcome in cases:
        fields = {'robot': robot, 'obstacles': problem.obstacles, 'start': problem.start,
                  'goal': problem.goal, 'clearance': problem.clearance}
        fields.update(change)
        result = plan(JointSpaceProblem(**fields), _config())
        assert result.outcome is outcome, result.reason
        assert result.reason
    trivial = plan(JointSpaceProblem(robot, problem.obstacles, problem.start, problem.start,
                                     clearance=problem.clearance), _config())
    assert trivial.outcome is Outcome.SUCCEEDED and trivial.path_source == 'trivial'
    stopped = plan(JointSpaceProblem(robot, problem.obstacles, problem.start,
                                     problem.goal, clearance=problem.clearance), _config(),
                   should_stop=lambda: True)
    assert stopped.outcome is Outcome.PREEMPTED


@pytest.mark.parametrize('seed', [200, 201])
def test_unsolvable_scenes_are_never_solved(tmp_path, seed):
    _, _, problem = _scene(unsolvable_scene(seed).write(tmp_path))
    result = plan(problem, _config(budget=0.5))
    assert not result.feasible and result.reason


def test_seeds_on_the_straight_joint_line_cost_at_least_its_t(tmp_path):
    _, robot, problem = _scene(solvable_scene(340, links=4).write(tmp_path))
    chain = PlanarChain.of(robot)
    s = np.arange(1, 4)[:, None] / 4
    for pair, branch, absolute in check_ends(problem).pairs:
        model = TaskSpaceModel(problem, chain, problem.start, problem.goal, pair, branch,
                               problem.clearance, absolute=absolute)
        genes = model.genes_of(problem.start + s * (problem.goal - problem.start))
        paths, excess = model.joint_paths(genes[None, :])
        assert np.allclose(paths[0, 0], problem.start)
        if excess[0] == 0:
            assert np.allclose(paths[0, -1], problem.goal)
            assert float(problem.cost(paths[0])) >= model.lower_bound - 1e-9
        # The knots sit where the straight joint line's configurations are (on its branch).
        tips, _ = model.knots(genes[None, :])
        assert np.allclose(tips[0, 1:-1], chain.tip(problem.start + s * (problem.goal
                                                                           - problem.start)),
                           atol=1e-9)


def test_both_forms_on_one_scene_and_the_winner(planar3):
    _, _, problem = planar3
    planned = plan_both(problem, budget=2.0, seed=1)
    results = planned.results
    assert set(results) == {'joint_space', 'task_space'}
    solved = [form for form, result in results.items() if result.feasible]
    assert planned.winner in solved
    assert planned.best.cost == min(results[form].cost for form in solved)
    assert winner({form: results[form] for form in results}) == planned.winner


def test_a_goal_with_the_elbow_on_the_other_branch_is_reached_through_another_pair():
    scenario, robot, problem = _scene(PLANAR / 'example_planar3_002.yaml')
    chain = PlanarChain.of(robot)
    # Links 1 and 2 bend the other way at the goal: the pair (1, 2) cannot keep its branch.
    assert np.sign(np.sin(chain.link_elbow(problem.start))) \
        != np.sign(np.sin(chain.link_elbow(problem.goal)))
    assert all(pair != (0, 1) for pair, _, _ in check_ends(problem).pairs)
    result = plan(problem, _config(budget=5.0))
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    _assert_certified(scenario, robot, problem, result)
    assert np.allclose(result.joint_path[-1], problem.goal)


def test_a_scene_file_planned_with_both_forms():
    from benchmarks.planar_forms import plan_scene
    scenario, robot, problem, planned = plan_scene(PLANAR / 'example_planar4_009.yaml', 2.0, 1)
    for result in planned.results.values():
        if result.feasible:
            spec = scenario.robot
            assert check_path(str(spec.urdf), None, list(spec.joints), {}, spec.base_link,
                              scenario.obstacles, result.joint_path, scenario.clearance).ok
    assert planned.winner == winner(planned.results)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 6), st.integers(0, 2 ** 31 - 1))
def test_every_pair_inverts_the_kinematics_of_random_chains(n, seed):
    rng = np.random.default_rng(seed)
    chain = PlanarChain(rng.uniform(-1, 1, 2), rng.uniform(0.1, 1.0, n),
                        rng.uniform(-np.pi, np.pi, n), rng.choice([-1.0, 1.0], n))
    q = rng.uniform(-np.pi, np.pi, (50, n))
    for u, v in combinations(range(n), 2):
        free = [i for i in range(n) if i not in (u, v)]
        sine = np.sin(chain.elbow(q, (u, v)))
        for sign in (1.0, -1.0):
            mine = (np.sign(sine) == sign) & (np.abs(sine) > 1e-3)
            back, out = chain.inverse(chain.tip(q[mine]), q[mine][:, free], (u, v), sign)
            assert np.all(out == 0)
            assert np.allclose(wrap(back - q[mine]), 0.0, atol=1e-6)
    # A path of small steps comes back continuous from the start, whatever the turns.
    path = q[0] + np.cumsum(rng.uniform(-0.3, 0.3, (30, n)), axis=0)
    assert np.allclose(unwrap(path + 2 * np.pi * rng.integers(-2, 3, path.shape), path[0]),
                       path)
