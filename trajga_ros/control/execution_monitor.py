"""
Watching a trajectory being executed: did the arm start, arrive within tolerance and stop.

The planner sends a trajectory on ``joint_trajectory`` and then reads ``joint_states``; this
module decides, from the states alone, how the execution ended, the way MoveIt's trajectory
execution manager does but with the reason spelled out:

- *arrived*: every joint within ``goal_tolerance`` (rad) of the last point, and at rest (every
  joint slower than ``rest_velocity``, rad/s: from the state's velocities, or from two
  consecutive positions when a driver publishes none);
- *did not start*: nothing moved (nor arrived) within ``start_timeout`` (s) of sending, which
  is what a controller that refused the trajectory looks like from outside;
- *did not arrive*: not arrived by the trajectory's duration plus ``arrival_margin`` (s);
- *no joint states*: no state at all within ``start_timeout``;
- *left the trajectory*: once moving, the arm is farther than ``max_tracking_error`` (rad,
  Euclidean in joint space) from the polyline of the waypoints (pushed, or a controller that
  does not follow); a lag along the path is not an error here (the deadline catches it).
  :attr:`Verdict.deviated` tells this failure apart (a replanning goal replans on it).

Progress is the time along the trajectory of the waypoint nearest to the arm's state, as a
fraction of the duration, never decreasing: a stuck arm shows a stuck progress, not a clock.
Pure Python and numpy (no rclpy): the node feeds it states and the time, and tests feed it
whatever they like.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import enum

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


class Execution(enum.Enum):
    """Where an execution stands."""

    RUNNING = 'running'
    ARRIVED = 'arrived'
    FAILED = 'failed'


@dataclass(frozen=True)
class ExecutionLimits:
    """
    Tolerances of :class:`ExecutionMonitor`.

    :param goal_tolerance: rad every joint may end from the last point.
    :param rest_velocity: rad/s below which a joint counts as at rest.
    :param start_timeout: s after sending within which the arm must move (or be there).
    :param arrival_margin: s past the trajectory's duration allowed for arriving.
    :param max_tracking_error: rad (joint space) the moving arm may be from the waypoints'
        polyline; 0 disables the check.
    """

    goal_tolerance: float = 0.01
    rest_velocity: float = 0.01
    start_timeout: float = 2.0
    arrival_margin: float = 2.0
    max_tracking_error: float = 0.0


@dataclass(frozen=True)
class Verdict:
    """
    The state of an execution: :class:`Execution`, a reason when it failed, progress 0..1.

    :ivar deviated: True when it failed because the arm left the trajectory.
    """

    state: Execution
    reason: str = ''
    progress: float = 0.0
    deviated: bool = False


class ExecutionMonitor:
    """
    Follow one execution of a trajectory from the moment it was sent.

    :param times: ``time_from_start`` of the waypoints (s), shape ``(n,)``, increasing.
    :param positions: waypoints (rad), shape ``(n, dof)``; the last one is the goal.
    :param sent_at: when the trajectory was sent (s, the clock the caller uses for ``now``).
    :param limits: tolerances.
    """

    def __init__(self, times: ArrayLike, positions: ArrayLike, sent_at: float,
                 limits: ExecutionLimits = ExecutionLimits()) -> None:
        self._times = np.asarray(times, dtype=float).reshape(-1)
        self._positions = np.atleast_2d(np.asarray(positions, dtype=float))
        if len(self._times) != len(self._positions) or len(self._times) == 0:
            raise ValueError('times and positions must describe the same, non-empty waypoints')
        self._sent_at = float(sent_at)
        self._limits = limits
        self._duration = float(self._times[-1])
        self._first_state: FloatArray | None = None
        self._previous: tuple[float, FloatArray] | None = None
        self._moved = False
        self._progress = 0.0
        self._verdict = Verdict(Execution.RUNNING)

    @property
    def verdict(self) -> Verdict:
        """The latest verdict (final once it is not RUNNING)."""
        return self._verdict

    @property
    def deadline(self) -> float:
        """The time (s) by which the arm must have arrived."""
        return self._sent_at + self._duration + self._limits.arrival_margin

    def update(self, now: float, positions: ArrayLike,
               velocities: ArrayLike | None = None) -> Verdict:
        """
        Take one joint state (in the trajectory's joint order) received at ``now`` (s).

        :param now: the time the state was received.
        :param positions: joint positions (rad), shape ``(dof,)``.
        :param velocities: joint velocities (rad/s), or None / empty when the driver gives none.
        :return: the verdict after this state.
        """
        if self._verdict.state is not Execution.RUNNING:
            return self._verdict
        q = np.asarray(positions, dtype=float).reshape(-1)
        if q.shape != self._positions[0].shape or not np.all(np.isfinite(q)):
            return self.tick(now)
        speed = self._speed(now, q, velocities)
        if self._first_state is None:
            self._first_state = q
        if np.max(np.abs(q - self._first_state)) > self._limits.goal_tolerance \
                or speed > self._limits.rest_velocity:
            self._moved = True
        nearest = int(np.argmin(np.max(np.abs(self._positions - q), axis=1)))
        if self._duration > 0.0:
            self._progress = max(self._progress, float(self._times[nearest] / self._duration))
        at_goal = np.max(np.abs(q - self._positions[-1])) <= self._limits.goal_tolerance
        if at_goal and speed <= self._limits.rest_velocity:
            self._verdict = Verdict(Execution.ARRIVED, progress=1.0)
            return self._verdict
        limit = self._limits.max_tracking_error
        if limit > 0.0 and self._moved:
            error = polyline_distance(self._positions, q)
            if error > limit:
                self._fail(f'the arm left its trajectory: {error:.3f} rad from its path '
                           f'(max_tracking_error {limit:g} rad)')
                self._verdict = dataclasses.replace(self._verdict, deviated=True)
                return self._verdict
        return self.tick(now)

    def tick(self, now: float) -> Verdict:
        """
        Check the deadlines at ``now`` (s) without a new state (call it from a timer too).

        :return: the verdict.
        """
        if self._verdict.state is not Execution.RUNNING:
            return self._verdict
        elapsed = now - self._sent_at
        if self._first_state is None and elapsed > self._limits.start_timeout:
            return self._fail(f'no joint_states received within {self._limits.start_timeout:g} s '
                              f'of sending the trajectory')
        if not self._moved and elapsed > self._limits.start_timeout:
            return self._fail(f'the arm did not start moving within '
                              f'{self._limits.start_timeout:g} s (did the controller refuse '
                              f'the trajectory?)')
        if now > self.deadline:
            left = np.max(np.abs(self._previous[1] - self._positions[-1])) \
                if self._previous is not None else float('nan')
            return self._fail(f"the arm did not arrive within the trajectory's "
                              f'{self._duration:.2f} s + {self._limits.arrival_margin:g} s '
                              f'(still {np.degrees(left):.2f} deg from the goal)')
        self._verdict = Verdict(Execution.RUNNING, progress=self._progress)
        return self._verdict

    def _speed(self, now: float, q: FloatArray, velocities: ArrayLike | None) -> float:
        """Largest joint speed (rad/s): reported, else from the previous state."""
        reported = np.asarray(velocities if velocities is not None else [], dtype=float)
        previous = self._previous
        self._previous = (now, q)
        if reported.shape == q.shape and np.all(np.isfinite(reported)):
            return float(np.max(np.abs(reported)))
        if previous is None or now <= previous[0]:
            # Nothing to differentiate yet: not known to be at rest.
            return float('inf')
        return float(np.max(np.abs(q - previous[1])) / (now - previous[0]))

    def _fail(self, reason: str) -> Verdict:
        self._verdict = Verdict(Execution.FAILED, reason, self._progress)
        return self._verdict


def polyline_distance(points: FloatArray, q: FloatArray) -> float:
    """
    Distance (rad, Euclidean in joint space) from ``q`` to the polyline through ``points``.

    :param points: the polyline's vertices, shape ``(n, dof)``.
    :param q: the configuration, shape ``(dof,)``.
    """
    if len(points) == 1:
        return float(np.linalg.norm(q - points[0]))
    a, b = points[:-1], points[1:]
    ab = b - a
    length2 = np.einsum('ij,ij->i', ab, ab)
    u = np.clip(np.einsum('ij,ij->i', q - a, ab) / np.maximum(length2, 1e-300), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + u[:, None] * ab - q, axis=1)))
