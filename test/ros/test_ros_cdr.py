"""The trajectory and the path written as CDR bytes read back, with rclpy, as the messages."""

from __future__ import annotations

from builtin_interfaces.msg import Time
from nav_msgs.msg import Path
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.core.timing import time_parameterise, Trajectory
from trajga_ros.ros.messages import cdr, cdr_check, conversions
from trajga_ros.ros.messages.tip_path import tip_path_to_path


def random_trajectory(rng: np.random.Generator, points: int, dof: int) -> Trajectory:
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(1e-3, 0.5, points - 1))])
    return Trajectory(t, rng.normal(size=(points, dof)), rng.normal(size=(points, dof)),
                      rng.normal(size=(points, dof)))


def decoded(data: bytes) -> JointTrajectory:
    return deserialize_message(data, JointTrajectory)


def test_the_middleware_reads_the_bytes_as_the_message() -> None:
    assert cdr_check.serialisation_matches()


@pytest.mark.parametrize('dof', [1, 2, 3])
def test_random_trajectories_every_alignment_of_names_and_frame(dof: int) -> None:
    rng = np.random.default_rng(dof)
    for case in range(24):  # names and frames of every length mod 8 shift the alignment
        names = [f'j{"x" * ((case + k) % 9)}{k}' for k in range(dof)]
        frame_id = 'f' * (case % 8)
        signs = rng.choice([-1.0, 1.0], size=dof) if case % 2 else None
        trajectory = random_trajectory(rng, int(rng.integers(1, 40)), dof)
        expected = conversions.trajectory_to_msg(trajectory, names, frame_id, signs)
        assert decoded(cdr.trajectory_to_cdr(trajectory, names, frame_id, signs)) == expected


def test_a_planned_trajectory_and_the_serialized_switch() -> None:
    path = np.stack([np.linspace(0.2, 2.8, 161), 1.0 + 0.3 * np.sin(np.linspace(0, 3, 161))],
                    axis=1)
    trajectory = time_parameterise(path, 1.0, 2.0)
    names = ['joint1', 'joint2']
    data = conversions.trajectory_to_msg(trajectory, names, 'base_link', serialized=True)
    assert data == cdr.trajectory_to_cdr(trajectory, names, 'base_link')
    message = conversions.trajectory_to_msg(trajectory, names, 'base_link')
    assert decoded(data) == message
    # The same size as the middleware's own encoding of the message, up to its trailing slack.
    assert len(data) <= len(serialize_message(message))


def test_times_that_round_to_the_same_nanosecond_stay_strictly_increasing() -> None:
    trajectory = random_trajectory(np.random.default_rng(5), 5, 2)
    t = np.array([0.0, 1.0, 1.0 + 1e-10, 1.0 + 2e-10, 2.0])
    trajectory = Trajectory(t, trajectory.q, trajectory.qd, trajectory.qdd)
    message = decoded(cdr.trajectory_to_cdr(trajectory, ['a', 'b']))
    nanoseconds = [p.time_from_start.sec * 10 ** 9 + p.time_from_start.nanosec
                   for p in message.points]
    assert nanoseconds == [0, 10 ** 9, 10 ** 9 + 1, 10 ** 9 + 2, 2 * 10 ** 9]
    assert message == conversions.trajectory_to_msg(trajectory, ['a', 'b'])


def test_bad_trajectories_are_refused() -> None:
    trajectory = random_trajectory(np.random.default_rng(6), 4, 2)
    with pytest.raises(ValueError, match='2 joints but 1 joint names'):
        cdr.trajectory_to_cdr(trajectory, ['joint1'])
    broken = Trajectory(np.array([0.0, np.inf, 2.0, 3.0]), trajectory.q, trajectory.qd,
                        trajectory.qdd)
    with pytest.raises(ValueError, match='finite'):
        cdr.trajectory_to_cdr(broken, ['a', 'b'])


def test_paths_of_every_length_frame_and_stamp() -> None:
    rng = np.random.default_rng(7)
    for case in range(27):
        xy = rng.normal(size=(case % 7 * 5, 2))
        yaw = rng.normal(size=len(xy)) if case % 2 else None
        stamp = Time(sec=case, nanosec=1000 * case) if case % 3 else None
        frame_id = 'b' * (case % 9)
        expected = conversions.ee_path_to_path(xy, frame_id, stamp, yaw)
        assert deserialize_message(cdr.path_to_cdr(xy, frame_id, stamp, yaw), Path) == expected


def test_3d_paths_with_orientations_are_the_messages_of_tip_path() -> None:
    rng = np.random.default_rng(8)
    for case in range(18):
        n = case % 6 * 7
        positions = rng.normal(size=(n, 3))
        quaternions = rng.normal(size=(n, 4))
        quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True) if n else 1.0
        stamp = Time(sec=case, nanosec=7 * case) if case % 3 else None
        frame_id = 'panda_link0'[:case % 12]
        expected = tip_path_to_path(positions, frame_id, stamp, quaternions)
        raw = cdr.poses_to_cdr(np.hstack([positions, quaternions]), frame_id, stamp)
        assert deserialize_message(raw, Path) == expected
