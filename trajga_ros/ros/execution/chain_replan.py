"""
Replanning while a serial arm moves: a chain goal of ``plan_trajectory`` with ``replan``.

:class:`ChainReplanning` is :class:`~trajga_ros.ros.execution.replan.Replanning` (the same
watch, stop, replan-from-the-stop's-end and resend loop, the same outcomes, ``max_replans`` and
feedback) with the chain's geometry: the obstacles are the chain request's
(:func:`~trajga_ros.ros.requests.chain_request.chain_obstacles`: the goal's points, the
``obstacles`` topic, the scene inputs), the rest of the executing trajectory is checked from
where the arm is with the chain's continuous certificate (the controller's curve sampled densely
enough that its polyline stays within ``margin`` m of it, :func:`lever_lengths`), the stop is
:func:`~trajga_ros.ros.execution.chain_execution.chain_stop`, and the replan is a joint-space
problem from the stop's end to the same goal.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from trajga_ros.control.execution_monitor import Execution, Verdict
from trajga_ros.control.replan_curve import ControllerCurve, locate
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import PlanResult
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.ros.execution.chain_execution import (
    chain_halt,
    chain_stop,
    lever_lengths,
    state_cruise,
)
from trajga_ros.ros.execution.execution import Braking, execution_limits, ExecutionFollower
from trajga_ros.ros.execution.replan import Blocked, FEEDBACK_PERIOD, Replanning, Wording
from trajga_ros.ros.execution.replan_stop import ReplanEvent, Stop
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.requests.chain_request import chain_obstacles, chain_problem
from trajga_ros.ros.requests.inputs import Snapshot
from trajga_ros.ros.requests.job import PlanJob
from trajga_ros.ros.requests.request import Request, RequestRefused
from trajga_ros.ros.requests.typed_messages import execution_feedback, replanning_feedback


class ChainReplanning(Replanning):
    """
    Execute a chain goal's plan with replanning (see the module docstring).

    :param interface: the typed interface (its node, request path, command publisher, log,
        ``scene``).
    :param run: the goal.
    :param call: the goal's request (a chain request).
    :param goal: the goal message (its ``obstacles``, ``ignore_obstacles_topic``).
    :param word: words how a followed execution ended.
    """

    def __init__(self, interface: Any, run: Any, call: Request, goal: Any,
                 word: Wording) -> None:
        super().__init__(interface, run, call, np.zeros((0, 3)),
                         not goal.ignore_obstacles_topic, word)
        self._goal = goal

    def scene(self, inputs: Snapshot | None = None) -> Obstacles | None:
        """Return the chain request's obstacles now; None (logged) when a message is bad."""
        try:
            return chain_obstacles(self._call, self._goal,
                                   inputs or self._path.inputs.snapshot(), self._ui.scene)
        except RequestRefused as exc:
            self._log.warning(f'replanning: obstacles not used: {exc.reason}')
            return None

    def _state(self) -> tuple[np.ndarray, np.ndarray | None, Any] | None:
        """Return the arm's latest positions, velocities (or None) and stamp; None without."""
        msg = self._path.inputs.snapshot().joint_state
        if msg is None:
            return None
        try:
            q, qd = conversions.joint_state_positions(msg, self._call.joint_names)
        except ValueError:
            return None
        return q, qd, msg.header.stamp

    def _segment(self, call: Request, result: PlanResult,
                 follower: ExecutionFollower) -> Verdict:
        """Watch one trajectory until it ends (its verdict) or is stopped (raises Blocked)."""
        run = self._run
        curve = ControllerCurve.build(result.trajectory,
                                      lever_lengths(call.problem.robot, result.joint_path[0]))
        index, next_feedback = 0, 0.0
        self._listener.force(time.monotonic())  # the obstacles may have changed while planning
        try:
            while True:
                if run.goal_handle.is_cancel_requested:
                    run.interrupt(Outcome.CANCELED, 'canceled by the client')
                news = self._listener.wait(FEEDBACK_PERIOD)
                verdict = follower.wait(0.0)
                if follower.stopped is not None:  # a cancel or a newer goal: stop the arm
                    self._note = chain_halt(self._ui, run, call, follower, result.trajectory)
                    return verdict
                if verdict.state is not Execution.RUNNING:
                    if verdict.deviated:
                        self._stop_now('deviation', curve, index, time.monotonic(),
                                       verdict.reason, follower)
                    return verdict
                if news is not None:
                    index = self._check(curve, index, news, follower)
                now = time.monotonic()
                if now >= next_feedback:
                    next_feedback = now + FEEDBACK_PERIOD
                    run.goal_handle.publish_feedback(execution_feedback(
                        result, self._call.config.generations, verdict.progress, run.elapsed))
        finally:
            run.settled()
            self._path.executions.finish(follower)

    def _check(self, curve: ControllerCurve, index: int, received: float,
               follower: ExecutionFollower) -> int:
        """Certify the rest of the curve, from the arm, against the obstacles; stop if blocked."""
        state, obstacles = self._state(), self.scene()
        if state is None or obstacles is None:
            return index
        problem = self._call.problem
        index, _ = locate(curve, state[0], index)
        rest = np.vstack([state[0], curve.q[index + 1:]])
        clearance = problem.clearance + curve.margin
        touching = bool(problem.robot.clearance(state[0], obstacles) < problem.clearance)
        certified = problem.robot.certify(rest, obstacles, clearance) if len(rest) > 1 \
            else np.ones(0, dtype=bool)
        if touching or not np.all(certified):
            first = int(np.argmin(certified)) if len(certified) else 0
            where = 'the arm now' if touching else \
                f'the path {float(curve.t[min(index + first, len(curve) - 1)]):.2f} s into ' \
                f'the trajectory'
            self._stop_now('obstacles', curve, index, received,
                           f'a new obstacle is within the clearance of {where}', follower,
                           state, obstacles)
        return index

    def _stop_now(self, kind: str, curve: ControllerCurve, index: int, received: float,
                  why: str, follower: ExecutionFollower, state: Any = None,
                  scene: Any = None) -> None:
        """Publish the chain's stop at once, follow it; raise Blocked."""
        call, settings = self._call, self._settings
        state = state or self._state()
        if state is None:
            raise Blocked(kind, None, ReplanEvent(kind, received), why + '; no joint state')
        obstacles = scene if scene is not None else (self.scene() or call.chain_obstacles)
        q, qd, stamp = state
        trajectory, along, safe = chain_stop(call, curve.trajectory, q, qd,
                                             state_cruise(self._ui.node, stamp), obstacles)
        touching = bool(call.problem.robot.clearance(q, obstacles) < call.problem.clearance)
        stop = Stop(trajectory, along, touching, safe and not touching)
        msg = conversions.trajectory_to_msg(trajectory, call.joint_names, settings.frame_id)
        if conversions.nanoseconds_from_time(stamp) > 0:
            msg.header.stamp = stamp
        self._path.executions.finish(follower)
        self._ui.command.publish(msg)
        published = time.monotonic()
        stopping = ExecutionFollower(call.number, trajectory, published,
                                     execution_limits(settings), call.joint_names,
                                     call.joint_signs)
        self._path.executions.sent(call.number, 'replanning stop', stopping,
                                   Braking(trajectory, published))
        event = ReplanEvent(kind, received, published, trajectory.q[-1].copy(),
                            trajectory.duration, stop.safe, stop.along)
        self._ui.replan_events.append(event)
        self._log.warning(f'request {call.number}: {why}: stop published '
                          f'{1000 * event.reaction_s:.1f} ms after the news, at rest in '
                          f'{event.duration:.2f} s at {np.round(event.stop, 3).tolist()}')
        raise Blocked(kind, stop, event, why, stopping)

    def _submit_replan(self, call: Request, rest: np.ndarray
                       ) -> tuple[Request, PlanJob | None, PlanResult | None]:
        """Plan from ``rest`` (where the stop ends) to the goal among the latest obstacles."""
        run = self._run

        def read(new: Request, inputs: Snapshot) -> None:
            new.ga, new.target, new.chain = call.ga, call.target, call.chain
            new.start_joints = np.asarray(rest, dtype=float)
            new.start = call.chain.robot.tip_position(new.start_joints)
            new.start_source = 'replanning stop'
            obstacles = self.scene(inputs)
            new.chain_obstacles = obstacles if obstacles is not None else call.chain_obstacles
            new.problem = chain_problem(new, call.problem.goal)

        def feedback(progress: Any) -> None:
            run.goal_handle.publish_feedback(replanning_feedback(
                progress, new_call.config.generations, run.elapsed))

        new_call, refused = self._path.prepare('plan_trajectory', read, send=True,
                                               follow=True, on_progress=feedback)
        run.goal_handle.publish_feedback(replanning_feedback(None, new_call.config.generations,
                                                             run.elapsed))
        if refused is not None:
            return new_call, None, refused
        job = self._path.submit(new_call)
        run.attach(job)
        return new_call, job, None
