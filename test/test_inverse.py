"""Numerical inverse kinematics of chains: the planar toy arm and the Panda (Pinocchio frames)."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pinocchio as pin
import pytest
from support.toy_robots import PlanarArm
from trajga_ros.io.paths import config_path
from trajga_ros.robot import PoseGoal
from trajga_ros.robot.chain import inverse

PANDA_URDF = str(config_path('robots', 'panda', 'panda.urdf'))


class PinocchioChain:
    """
    The Panda's arm joints as the IK needs them, from Pinocchio (not the project's model).

    Every joint of the Panda turns about its own z axis.
    """

    def __init__(self, urdf: str = PANDA_URDF, tip: str = 'panda_hand') -> None:
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        self.tip = self.model.getFrameId(tip)
        self.joint_limits = np.stack([self.model.lowerPositionLimit,
                                      self.model.upperPositionLimit], 1)
        self.dof = self.model.nq

    def _each(self, q: np.ndarray):
        q = np.atleast_2d(np.asarray(q, dtype=float))
        for row in q:
            pin.forwardKinematics(self.model, self.data, row)
            pin.updateFramePlacements(self.model, self.data)
            yield row

    def joint_frames(self, q):
        axes, origins = [], []
        for _ in self._each(q):
            placements = self.data.oMi[1:]
            axes.append([m.rotation[:, 2] for m in placements])
            origins.append([m.translation for m in placements])
        return np.array(axes), np.array(origins)

    def tip_pose(self, q):
        positions, quaternions = [], []
        for _ in self._each(q):
            frame = self.data.oMf[self.tip]
            positions.append(frame.translation.copy())
            quaternions.append(pin.Quaternion(frame.rotation).coeffs().copy())  # x, y, z, w
        return np.array(positions), np.array(quaternions)


@pytest.fixture(scope='module')
def panda() -> PinocchioChain:
    return PinocchioChain()


ARM = PlanarArm([1.0, 0.8, 0.5])


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3))
def test_toy_positions_are_reached_inside_the_limits(q):
    target = ARM.tip_position(np.array(q))
    found = inverse.solve(ARM, PoseGoal(target + [0.0, 0.0, 0.4]), rng=np.random.default_rng(1))
    assert len(found.configurations) >= 1
    reached = ARM.tip_position(found.configurations)
    assert np.all(np.linalg.norm(reached[:, :2] - target[:2], axis=1) <= 1e-4)
    assert np.all(ARM.within_limits(found.configurations))
    gaps = np.linalg.norm(found.configurations[:, None] - found.configurations[None], axis=-1)
    assert np.all(gaps[~np.eye(len(gaps), dtype=bool)] > 0.1)


def test_a_redundant_arm_gets_several_configurations():
    found = inverse.solve(ARM, PoseGoal(np.array([1.2, 0.6, 0.0])), count=5)
    assert len(found.configurations) == 5


def test_planar_orientation_counts_about_z():
    q = np.array([0.4, -0.9, 1.3])
    position, quaternion = ARM.tip_pose(q)
    found = inverse.solve(ARM, PoseGoal(position, quaternion))
    assert len(found.configurations) >= 1
    angles = np.sum(found.configurations, axis=1)
    assert np.allclose(np.angle(np.exp(1j * (angles - q.sum()))), 0.0, atol=1e-3)


def test_an_unreachable_goal_reports_how_close_it_came():
    found = inverse.solve(ARM, PoseGoal(np.array([3.0, 0.0, 0.0])))
    assert len(found.configurations) == 0
    # The stretched arm is singular: damped steps approach the edge of the reach slowly.
    assert 0.7 <= found.position_error <= 0.702


def test_equal_generators_give_equal_answers():
    goal = PoseGoal(np.array([0.5, 1.2, 0.0]))
    first = inverse.solve(ARM, goal, rng=np.random.default_rng(7))
    second = inverse.solve(ARM, goal, rng=np.random.default_rng(7))
    assert np.array_equal(first.configurations, second.configurations)


def test_limits_are_respected():
    arm = PlanarArm([1.0, 1.0], limits=[[-0.5, 0.5], [0.0, 2.0]])
    found = inverse.solve(arm, PoseGoal(np.array([1.0, 1.0, 0.0])))
    assert np.all(arm.within_limits(found.configurations))
    assert len(found.configurations) >= 1


def test_bad_goals_raise():
    with pytest.raises(ValueError, match='position'):
        inverse.solve(ARM, PoseGoal(np.array([np.nan, 0.0, 0.0])))
    with pytest.raises(ValueError, match='quaternion'):
        inverse.solve(ARM, PoseGoal(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 2.0, 0.0])))


def test_rotation_error_is_the_rotation_still_to_make():
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    angle = 2.5
    goal = np.concatenate([np.sin(angle / 2) * axis, [np.cos(angle / 2)]])
    assert np.allclose(inverse.rotation_error(goal, np.array([0.0, 0.0, 0.0, 1.0])),
                       angle * axis)


def test_panda_reaches_random_poses(panda):
    rng = np.random.default_rng(4)
    lower, upper = panda.joint_limits.T
    for _ in range(6):
        q = lower + rng.random(7) * (upper - lower)
        position, quaternion = panda.tip_pose(q)
        goal = PoseGoal(position[0], quaternion[0], tolerance=1e-4, angle_tolerance=1e-3)
        found = inverse.solve(panda, goal, count=4, rng=np.random.default_rng(0))
        assert len(found.configurations) >= 1
        reached, orientation = panda.tip_pose(found.configurations)
        assert np.all(np.linalg.norm(reached - position, axis=1) <= 1e-4)
        errors = np.linalg.norm(inverse.rotation_error(quaternion[0], orientation), axis=1)
        assert np.all(errors <= 1e-3)
        assert np.all((found.configurations >= lower) & (found.configurations <= upper))


def test_panda_position_only_and_unreachable(panda):
    found = inverse.solve(panda, PoseGoal(np.array([0.4, 0.2, 0.5])), count=4)
    assert len(found.configurations) == 4
    far = inverse.solve(panda, PoseGoal(np.array([2.0, 0.0, 0.3])), starts=16, iterations=100)
    assert len(far.configurations) == 0
    assert 0.5 < far.position_error < 2.0
