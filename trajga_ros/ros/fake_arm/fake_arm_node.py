"""
The fake arm node ``fake_arm``: a simulated arm that plays JointTrajectory commands.

It holds the joint state of an arm of any number of joints (from ``initial_positions``),
subscribes ``joint_trajectory`` and publishes ``joint_states`` (positions, and velocities in
trajectory time) at ``publish_rate`` Hz. Trajectories are played like ros2_controllers'
joint_trajectory_controller plays them (:mod:`trajga_ros.control.playback`): interpolated in
time (quintic with accelerations), their joints named in any order, a new trajectory replacing
the one playing from the current state, the last point held at the end; ``time_scale`` speeds
the playback clock up for tests. With ``robot_description`` (URDF XML) set, it stands in for
robot_state_publisher: the URDF is published once on ``robot_description`` (std_msgs/String,
reliable, transient_local, depth 1, so later subscribers get it too), and the joints are the
URDF's movable ones unless ``joint_names`` is set
(:mod:`trajga_ros.ros.fake_arm.fake_arm_parameters`). A malformed trajectory (unknown or
missing joints, sizes, times, NaN), or one whose first point is farther than
``start_tolerance`` from the current state (MoveIt's check), is refused with a logged reason and
the arm keeps its state; a trajectory stamped in the past (a stop sent mid-motion from the
state the sender last heard) is compared with the state where it is now, and played from there,
as joint_trajectory_controller samples it at the current time.
Nothing blocks here: all callbacks share the node's default mutually exclusive group, and the
single-threaded executor is enough.
"""

from __future__ import annotations

import sys
import threading
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.control.playback import JointSample, Playback
from trajga_ros.ros.fake_arm.fake_arm_parameters import FAKE_ARM_PARAMETERS, FakeArmSettings
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.support.node_support import (
    declare_parameters,
    LATCHED_QOS,
    RELIABLE_QOS,
    spin_node,
    watch_parameters,
)

#: Like joint_state_broadcaster: reliable, volatile.
STATE_QOS = RELIABLE_QOS
#: The planner's command publisher uses the same profile.
COMMAND_QOS = RELIABLE_QOS
#: robot_state_publisher's: reliable, transient_local, depth 1.
DESCRIPTION_QOS = LATCHED_QOS


class FakeArmNode(Node):
    """
    Simulate an arm that executes joint trajectories (see the module docstring).

    :param node_name: the node's name.
    :param kwargs: passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``...).
    :raises ConfigurationError: when a parameter is refused; the error is logged first.
    """

    def __init__(self, node_name: str = 'fake_arm', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._settings = declare_parameters(self, FAKE_ARM_PARAMETERS,
                                            FakeArmSettings.from_values)
        self._lock = threading.Lock()
        self._state = JointSample.at_rest(self._settings.initial_positions)
        self._playback: Playback | None = None
        self._playback_time = 0.0
        self._pushed = np.zeros(len(self._settings.joint_names))
        self._last_update = self.get_clock().now()
        self.accepted_count = 0
        self.rejected_count = 0
        self.last_rejection = ''

        self._publisher = self.create_publisher(JointState, 'joint_states', STATE_QOS)
        self._description = None
        if self._settings.robot_description:
            self._description = self.create_publisher(String, 'robot_description',
                                                      DESCRIPTION_QOS)
            self._description.publish(String(data=self._settings.robot_description))
        self.create_subscription(JointTrajectory, 'joint_trajectory', self._on_trajectory,
                                 COMMAND_QOS)
        self._timer = self.create_timer(1.0 / self._settings.publish_rate, self._on_timer)
        watch_parameters(self, FAKE_ARM_PARAMETERS, FakeArmSettings.from_values,
                         self._apply_settings)
        described = '' if self._settings.description is None else \
            f', publishing robot_description ({self._settings.summary()})'
        self.get_logger().info(
            f'ready: joints {list(self._settings.joint_names)} at '
            f'{self._settings.initial_positions.tolist()} rad, {self._settings.publish_rate:g} '
            f'Hz, time_scale {self._settings.time_scale:g}{described}')

    @property
    def state(self) -> JointSample:
        """The current joint state (rad, rad/s, rad/s^2), advanced to now."""
        with self._lock:
            self._advance(self.get_clock().now())
            return self._state

    @property
    def publish_period(self) -> float:
        """The period (s) of joint_states in force: ``1 / publish_rate``."""
        return self._timer.timer_period_ns * 1e-9

    def push(self, offset: np.ndarray) -> None:
        """
        Push the arm by ``offset`` (rad per joint), as a hand or a collision would.

        A playing trajectory goes on displaced by it (the arm no longer follows the commanded
        path) until a new trajectory arrives, which starts from the displaced state; an arm at
        rest is moved there. For tests of the planner's tracking check.
        """
        offset = np.asarray(offset, dtype=float)
        with self._lock:
            self._advance(self.get_clock().now())
            state = self._state
            self._state = JointSample(state.q + offset, state.qd, state.qdd)
            if self._playback is not None:
                self._pushed = self._pushed + offset

    @property
    def playing(self) -> bool:
        """True while a trajectory is being played."""
        with self._lock:
            return self._playback is not None

    # --- parameters ---------------------------------------------------------------------------

    def _apply_settings(self, settings: FakeArmSettings, parameters: list[Parameter]) -> None:
        with self._lock:
            # The time played so far is counted at the old speed.
            self._advance(self.get_clock().now())
            old, self._settings = self._settings, settings
        if settings.publish_rate != old.publish_rate:
            # Changed in place: destroying a timer the executor may be waiting on is unsafe.
            self._timer.timer_period_ns = int(round(1e9 / settings.publish_rate))

    # --- playback -----------------------------------------------------------------------------

    def _advance(self, now: Time) -> None:
        """Move the playback clock and the state to ``now`` (the lock is held)."""
        elapsed = (now - self._last_update).nanoseconds * 1e-9
        self._last_update = now
        if self._playback is None:
            return
        self._playback_time += max(elapsed, 0.0) * self._settings.time_scale
        sample, finished = self._playback.sample(self._playback_time)
        self._state = JointSample(sample.q + self._pushed, sample.qd, sample.qdd)
        if finished:
            self._playback = None
            self.get_logger().info(f'trajectory done: holding {self._state.q.tolist()} rad')

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        now = self.get_clock().now()
        with self._lock:
            self._advance(now)
            reason = self._start(msg, now)
        if reason:
            self.rejected_count += 1
            self.last_rejection = reason
            self.get_logger().error(f'trajectory refused, keeping the current state: {reason}')
        else:
            self.accepted_count += 1

    def _start(self, msg: JointTrajectory, now: Time) -> str:
        """Replace the trajectory playing with ``msg``; return why it is refused, or ''."""
        settings = self._settings
        try:
            trajectory = conversions.trajectory_from_msg(msg, settings.joint_names)
        except ValueError as exc:
            return str(exc)
        if len(trajectory) == 0:
            self._playback = None
            self._state = JointSample.at_rest(self._state.q)
            self.get_logger().info('empty trajectory: stopping where the arm is')
            return ''
        stamp = conversions.nanoseconds_from_time(msg.header.stamp)
        # A zero stamp starts now; another starts at that time (in the past: part played).
        before_time = 0.0 if stamp == 0 \
            else (now.nanoseconds - stamp) * 1e-9 * settings.time_scale
        if stamp != 0 and before_time >= trajectory.duration:
            return f'it ended {before_time - trajectory.duration:.3f} s ago (header.stamp)'
        playback = Playback(trajectory, self._state, before_time)
        # Mid-motion, a trajectory stamped in the past (e.g. a stop from the state the arm was
        # in when the sender heard it) is compared where it is now, not at its first point.
        expected = trajectory.q[0] if before_time <= trajectory.t[0] \
            else playback.sample(before_time)[0].q
        deviation = float(np.max(np.abs(expected - self._state.q)))
        if settings.start_tolerance > 0 and deviation > settings.start_tolerance:
            where = 'its first point' if before_time <= trajectory.t[0] \
                else f'its point at {before_time:.3f} s (header.stamp)'
            return (f'{where} {expected.tolist()} rad is {deviation:.4f} rad '
                    f'from the current state {self._state.q.tolist()} rad (start_tolerance '
                    f'{settings.start_tolerance:g} rad)')
        self._playback = playback
        self._pushed = np.zeros_like(self._pushed)
        self._playback_time = before_time
        self.get_logger().info(
            f'playing a trajectory of {len(trajectory)} points over {trajectory.duration:.3f} '
            f's (time_scale {settings.time_scale:g})')
        return ''

    def _on_timer(self) -> None:
        now = self.get_clock().now()
        with self._lock:
            self._advance(now)
            state = self._state
            names = self._settings.joint_names
        self._publisher.publish(conversions.joint_state(names, state.q, state.qd, now.to_msg()))


def main(args: list[str] | None = None) -> int:
    """
    Run the fake arm until interrupted (the ``fake_arm_node`` executable).

    :param args: command-line arguments (default: ``sys.argv``), e.g. ``--ros-args
        --params-file config/fake_arm.yaml``.
    :return: the exit status: 0, or 1 when a parameter was refused at start-up.
    """
    return spin_node(FakeArmNode, args)


if __name__ == '__main__':
    sys.exit(main())
