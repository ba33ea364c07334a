"""The joint-space planner on the Panda from its URDF, held against the independent checker."""

from __future__ import annotations

import numpy as np
import pytest
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.chain_scenario import load_any_scenario
from trajga_ros.io.paths import config_path
from trajga_ros.planning.joint_space import JOINT_SPACE_CONFIG, JointSpaceProblem, plan
from trajga_ros.robot import PoseGoal
from trajga_ros.robot.chain import inverse
from trajga_ros.robot.chain.robot import ChainRobot

SCENES = config_path('scenarios', 'arms', 'panda')
check = pytest.importorskip('benchmarks.chain_check')


@pytest.fixture(scope='module')
def box_scene():
    scenario = load_any_scenario(SCENES / 'box' / '0007.yaml')
    spec = scenario.robot
    robot = ChainRobot.from_urdf(str(spec.urdf), spec.base_link, spec.tip_link,
                                 joints=spec.joints, fixed_joints=dict(spec.fixed_joints),
                                 srdf=str(spec.srdf))
    return scenario, robot


def independent_verdict(scenario, robot, joint_path):
    spec = scenario.robot
    return check.check_path(str(spec.urdf), str(spec.srdf), robot.joint_names,
                            dict(spec.fixed_joints), spec.base_link, scenario.obstacles,
                            joint_path, scenario.clearance)


def test_a_detour_on_the_panda_is_certified_and_passes_the_independent_checker(box_scene):
    scenario, robot = box_scene
    problem = JointSpaceProblem(robot, scenario.obstacles, scenario.start,
                                scenario.target_joints, clearance=scenario.clearance)
    straight = np.linspace(problem.start, problem.goal, 129)
    assert not np.all(robot.certify(straight, problem.obstacles, problem.clearance))
    config = JOINT_SPACE_CONFIG.with_overrides(max_planning_time=30.0, seed=5)
    result = plan(problem, config)
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    assert result.path_source != 'straight_joint_motion'
    q = result.joint_path
    assert np.allclose(q[0], problem.start) and np.allclose(q[-1], problem.goal)
    assert np.all(robot.certify(q, problem.obstacles, problem.clearance))
    verdict = independent_verdict(scenario, robot, q)
    assert verdict.ok, verdict.reason
    assert result.cost >= np.abs(problem.goal - problem.start).sum() - 1e-9
    assert result.ee_path.shape == (len(q), 3)
    assert np.all(np.abs(result.trajectory.qd) <= problem.max_velocity * 1.001)
    again = plan(problem, config)
    assert np.array_equal(again.joint_path, q)


def test_panda_inverse_kinematics_reaches_poses_of_random_configurations(box_scene):
    _, robot = box_scene
    rng = np.random.default_rng(11)
    lower, upper = robot.joint_limits.T
    for _ in range(5):
        q = lower + rng.random(robot.dof) * (upper - lower)
        position, quaternion = robot.tip_pose(q)
        found = robot.inverse(PoseGoal(position, quaternion))
        assert len(found.configurations) >= 1
        reached, orientation = robot.tip_pose(found.configurations)
        assert np.all(np.linalg.norm(reached - position, axis=1) <= 1e-4)
        assert np.all(np.linalg.norm(inverse.rotation_error(quaternion, orientation),
                                     axis=1) <= 1e-3)
        assert np.all(robot.within_limits(found.configurations))
    far = robot.inverse(PoseGoal(np.array([1.5, 0.0, 0.5])))
    assert len(far.configurations) == 0 and far.position_error > 0.3


def test_a_pose_goal_on_the_panda_reports_how_far_inverse_kinematics_came(box_scene):
    scenario, robot = box_scene
    problem = JointSpaceProblem(robot, scenario.obstacles, scenario.start,
                                PoseGoal(np.array([1.5, 0.0, 0.5])))
    result = plan(problem, JOINT_SPACE_CONFIG.with_overrides(seed=1))
    assert result.outcome is Outcome.GOAL_UNREACHABLE
    assert 'mm of the position' in result.reason


PLANAR = config_path('scenarios', 'planar_chains')


def chain_of(scenario) -> ChainRobot:
    spec = scenario.robot
    return ChainRobot.from_urdf(str(spec.urdf), spec.base_link, spec.tip_link,
                                joints=spec.joints, fixed_joints=dict(spec.fixed_joints),
                                srdf=None if spec.srdf is None else str(spec.srdf))


@pytest.mark.parametrize('name', ['example_planar3_006', 'example_planar3_001'])
def test_planar_chains_from_their_urdfs_pass_the_independent_checker(name):
    scenario = load_any_scenario(PLANAR / f'{name}.yaml')
    robot = chain_of(scenario)
    goal = scenario.target_joints if scenario.target_joints is not None \
        else scenario.target_pose
    problem = JointSpaceProblem(robot, scenario.obstacles, scenario.start, goal,
                                clearance=scenario.clearance,
                                interior_points=scenario.interior_points)
    result = plan(problem, JOINT_SPACE_CONFIG.with_overrides(max_planning_time=20.0, seed=2))
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    q = result.joint_path
    assert np.all(robot.certify(q, problem.obstacles, problem.clearance))
    spec = scenario.robot
    verdict = check.check_path(str(spec.urdf), None, robot.joint_names,
                               dict(spec.fixed_joints), spec.base_link, scenario.obstacles, q,
                               scenario.clearance)
    assert verdict.ok, verdict.reason
    if isinstance(goal, PoseGoal):
        assert np.linalg.norm(result.ee_path[-1, :2] - goal.position[:2]) <= goal.tolerance
    else:
        assert np.allclose(q[-1], goal)
