"""
Replanning while the arm moves: a ``plan_trajectory`` goal with ``execute`` and ``replan``.

:class:`Replanning` follows the goal's execution in the goal's thread, woken by every
obstacles message and joint state (:class:`~trajga_ros.ros.execution.replan_stop.ReplanListener`).
On an obstacles message (only the latest counts) it checks what remains of the executing
trajectory, as the controller interpolates it, from where the arm is now
(:mod:`trajga_ros.control.replan_curve`). When that is blocked, or the arm left its path by more
than ``max_tracking_error`` (the execution monitor's ``deviated`` verdict), it at once
publishes a stop within the acceleration limits, along the path
(:mod:`trajga_ros.control.replan_brake`), stamped with the time of the joint state it starts from
(the controller plays it from where the arm is by then; it brakes only after the age of that
state plus ``replan_stop.STOP_LATENCY``: the arm goes on meanwhile), plans at once (while the
arm brakes, feedback REPLANNING) from the configuration where the stop ends (``start_joints``)
to the same goal among the latest obstacles, and, once the arm is at rest there (within
``goal_tolerance``), sends the new trajectory, which is watched the same way. At most
``max_replans`` replans per goal; the result's ``replans`` counts them. A failed replan leaves
the arm at rest: its outcome (e.g. NO_VALID_PATH, proven or not) and reason end the goal. An
obstacle within the clearance of the arm now, or on its stop, ends the goal at once
CONTROL_FAILED, the stop sent all the same. A cancel or a newer goal while REPLANNING ends the
goal at once (CANCELED, PREEMPTED), the replan dropped: the arm plays its stop to rest and
nothing more is sent; a newer goal that starts from the arm's state starts from that rest
(:attr:`~trajga_ros.ros.execution.execution.Executions.braking`). While EXECUTING, cancel and
preemption act as without replanning: a stop along the path
(:func:`~trajga_ros.ros.execution.replan_stop.halt`).
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
import time
from typing import Any

import numpy as np
from trajga_ros.control.execution_monitor import Execution, Verdict
from trajga_ros.control.replan_curve import check_remainder, ControllerCurve, locate
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import PlanResult
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.ros.execution.execution import Braking, execution_limits, ExecutionFollower
from trajga_ros.ros.execution.replan_stop import (
    arm_state,
    follow_to_rest,
    halt,
    ReplanEvent,
    ReplanListener,
    stop_message,
)
from trajga_ros.ros.requests.inputs import Snapshot
from trajga_ros.ros.requests.job import CancelReason, PlanJob
from trajga_ros.ros.requests.progress import PROGRESS_PERIOD
from trajga_ros.ros.requests.request import read_obstacles, Request
from trajga_ros.ros.requests.typed_messages import execution_feedback, replanning_feedback

#: Seconds between two feedback messages (as the GA's progress: 5 Hz).
FEEDBACK_PERIOD = PROGRESS_PERIOD

#: ``word(call, result, follower, verdict, heard, note) -> (result, executed)``: the typed
#: interface's wording of how a followed execution ended (``note``: what a stop adds).
Wording = Callable[[Request, PlanResult, ExecutionFollower, Verdict, bool, str],
                   tuple[PlanResult, bool]]


class Blocked(Exception):
    """A segment ended in a stop: ``kind`` ``obstacles`` or ``deviation``, the stop, why."""

    def __init__(self, kind: str, stop: Any, event: ReplanEvent, why: str,
                 follower: ExecutionFollower | None = None) -> None:
        super().__init__(why)
        self.kind, self.stop, self.event, self.why = kind, stop, event, why
        self.follower = follower  # the stop's, followed from its publication


class Replanning:
    """
    Execute a goal's plan with replanning (see the module docstring).

    :param interface: the typed interface (its node, request path, command publisher, log).
    :param run: the goal (:class:`~trajga_ros.ros.planner.typed_interface.GoalRun`).
    :param call: the goal's request.
    :param given: the goal's own obstacles (m), shape ``(n, 2)``.
    :param topic: False when the goal ignores the ``obstacles`` topic.
    :param word: words how a followed execution ended.
    """

    def __init__(self, interface: Any, run: Any, call: Request, given: np.ndarray,
                 topic: bool, word: Wording) -> None:
        self._ui, self._path, self._run, self._call = interface, interface.path, run, call
        self._given, self._topic, self._word = given, topic, word
        self._settings = call.settings
        self._log = interface.node.get_logger()
        self._listener = ReplanListener()
        self._note = ''  # what the stop of a cancel or a newer goal adds to the reason
        self.replans = 0

    # --- the goal -----------------------------------------------------------------------------

    def execute(self, result: PlanResult, follower: ExecutionFollower,
                heard: bool) -> tuple[PlanResult, bool]:
        """Follow, stop and replan until the arm arrives or the goal ends."""
        self._path.executions.watch(self._listener)
        self._run.wake = self._listener.wake
        call = self._call
        try:
            while True:
                try:
                    verdict = self._segment(call, result, follower)
                except Blocked as blocked:
                    outcome = self._after_stop(blocked, call, result)
                    if len(outcome) == 2:  # the goal's end: (result, executed)
                        return outcome
                    call, result, follower = outcome
                    heard = True
                    continue
                return self._word(call, result, follower, verdict, heard, self._note)
        finally:
            self._run.wake = None
            self._path.executions.unwatch(self._listener)

    def _segment(self, call: Request, result: PlanResult,
                 follower: ExecutionFollower) -> Verdict:
        """Watch one trajectory until it ends (its verdict) or is stopped (raises Blocked)."""
        settings, run = self._settings, self._run
        curve = ControllerCurve.build(result.trajectory, settings.arm.link_lengths)
        index, next_feedback = 0, 0.0
        self._listener.force(time.monotonic())  # the obstacles may have changed while planning
        try:
            while True:
                if run.goal_handle.is_cancel_requested:
                    run.interrupt(Outcome.CANCELED, 'canceled by the client')
                news = self._listener.wait(FEEDBACK_PERIOD)
                verdict = follower.wait(0.0)
                if follower.stopped is not None:  # a cancel or a newer goal: stop the arm
                    scene = self.scene() or Scene(call.obstacles, settings.clearance)
                    self._note = halt(self._ui, run, call, curve, index, follower, scene)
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

    # --- checking -----------------------------------------------------------------------------

    def scene(self, inputs: Snapshot | None = None) -> Scene | None:
        """Return the obstacles now: the topic's (unless ignored) and the goal's; None if bad."""
        obstacles = self._given
        if self._topic:
            scratch = Request(0, 'replan', self._settings)
            try:
                read_obstacles(scratch, (inputs or self._path.inputs.snapshot()).obstacles)
            except Exception as exc:  # noqa: BLE001 - a bad message is logged and skipped
                self._log.warning(f'replanning: obstacles message not used: {exc}')
                return None
            obstacles = np.concatenate([scratch.obstacles, obstacles])
        return Scene(obstacles, self._settings.clearance)

    def _check(self, curve: ControllerCurve, index: int, received: float,
               follower: ExecutionFollower) -> int:
        """Check the rest of the curve against the latest obstacles; stop when blocked."""
        state, scene = arm_state(self._path.inputs, self._settings), self.scene()
        if state is None or scene is None:
            return index
        index, _ = locate(curve, state[0], index)
        verdict = check_remainder(curve, index, state[0], scene)
        if not verdict.safe:
            where = 'the arm now' if verdict.blocked_at is None else \
                f'the path {verdict.blocked_at:.2f} s into the trajectory'
            self._stop_now('obstacles', curve, index, received,
                           f'a new obstacle is within the clearance of {where}', follower,
                           state, scene)
        return index

    def _stop_now(self, kind: str, curve: ControllerCurve, index: int, received: float,
                  why: str, follower: ExecutionFollower, state: Any = None,
                  scene: Scene | None = None) -> None:
        """Publish the stop at once, follow it; raise Blocked."""
        state = state or arm_state(self._path.inputs, self._settings)
        scene = scene if scene is not None else (self.scene() or Scene(np.zeros((0, 2))))
        if state is None:
            raise Blocked(kind, None, ReplanEvent(kind, received), why + '; no joint state')
        settings = self._settings
        stop, msg = stop_message(self._ui.node, settings, curve, index, state, scene)
        self._path.executions.finish(follower)
        self._ui.command.publish(msg)
        published = time.monotonic()
        stopping = ExecutionFollower(self._call.number, stop.trajectory, published,
                                     execution_limits(settings), settings.joint_names,
                                     settings.joint_signs)
        self._path.executions.sent(self._call.number, 'replanning stop', stopping,
                                   Braking(stop.trajectory, published))
        event = ReplanEvent(kind, received, published, stop.trajectory.q[-1].copy(),
                            stop.trajectory.duration, stop.safe, stop.along)
        self._ui.replan_events.append(event)
        self._log.warning(f'request {self._call.number}: {why}: stop published '
                          f'{1000 * event.reaction_s:.1f} ms after the news, at rest in '
                          f'{event.duration:.2f} s at {np.degrees(event.stop).round(2).tolist()} '
                          f'deg')
        raise Blocked(kind, stop, event, why, stopping)

    # --- stopping and replanning --------------------------------------------------------------

    def _after_stop(self, blocked: Blocked, call: Request, result: PlanResult) -> Any:
        """Replan while the arm stops; return the next segment or the goal's end."""
        settings, run = self._settings, self._run

        def fail(outcome: Outcome, reason: str) -> tuple[PlanResult, bool]:
            return dataclasses.replace(result, outcome=outcome, reason=reason, note=''), False

        if blocked.stop is None:
            return fail(Outcome.CONTROL_FAILED, f'{blocked.why}: the arm could not be stopped')
        if not blocked.stop.safe:
            self._path.executions.finish(blocked.follower)
            what = 'the arm' if blocked.stop.touching else "the arm's stop"
            return fail(Outcome.CONTROL_FAILED, f'{blocked.why}; an obstacle is within the '
                                                f'clearance of {what}: the arm was stopped')
        if self.replans >= settings.max_replans:
            arrived, why = self._follow_stop(call, blocked.follower)
            if not arrived and isinstance(why, tuple):
                return fail(why[0], self._interrupted(why[1]))
            return fail(Outcome.NO_VALID_PATH, f'{blocked.why}; the arm stopped and '
                                               f'max_replans ({settings.max_replans}) replans '
                                               f'were made already')
        self.replans += 1
        # The replan starts at once, from where the stop ends, while the arm brakes.
        new_call, job, refused = self._submit_replan(call, blocked.stop.trajectory.q[-1])
        arrived, why = self._follow_stop(call, blocked.follower)
        if not arrived:
            if job is not None:
                job.cancel(CancelReason.PREEMPTED)
            return fail(why[0], self._interrupted(why[1])) if isinstance(why, tuple) else \
                fail(Outcome.CONTROL_FAILED, f'{blocked.why}; stopping: {why}')
        blocked.event.rest_at = time.monotonic()
        new_result = refused if job is None else self._path.wait(job)
        blocked.event.replan_time_s = new_result.plan_time_s
        blocked.event.replan_timing_s = new_result.timing_time_s
        blocked.event.outcome = new_result.outcome.name
        if run.interruption is not None or new_result.outcome in (Outcome.CANCELED,
                                                                  Outcome.PREEMPTED):
            outcome, why = run.interruption or (new_result.outcome, new_result.reason)
            return fail(outcome, self._interrupted(why, at_rest=True))
        if new_result.outcome is not Outcome.SUCCEEDED:
            return dataclasses.replace(new_result, reason=(
                f'{blocked.why}; the arm stopped, and replanning from there found no way: '
                f'{new_result.reason}')), False
        follower = run.send(lambda: self._path.send(new_call, new_result))
        if follower is None:  # interrupted at the last moment: nothing is sent
            return fail(run.interruption[0], self._interrupted(run.interruption[1], True))
        blocked.event.resent_at = time.monotonic()
        return new_call, new_result, follower

    @staticmethod
    def _interrupted(why: str, at_rest: bool = False) -> str:
        """Word the reason of a goal canceled or preempted while REPLANNING."""
        where = 'is at rest where it stopped' if at_rest else 'plays its stop to rest'
        return (f'{why} while replanning: the arm {where}, the replan is dropped (no new '
                f'trajectory was sent)')

    def _follow_stop(self, call: Request, follower: ExecutionFollower) -> tuple[bool, Any]:
        """Follow the stop until the arm is at rest at its end (REPLANNING feedback)."""
        run = self._run
        return follow_to_rest(run, self._path.executions, follower, lambda: (
            run.goal_handle.publish_feedback(replanning_feedback(
                None, call.config.generations, run.elapsed))))

    def _submit_replan(self, call: Request, rest: np.ndarray
                       ) -> tuple[Request, PlanJob | None, PlanResult | None]:
        """
        Plan from ``rest`` (rad, where the stop ends) to the goal among the latest obstacles.

        :return: the request, and its job (None when it was refused: then its refusal).
        """
        run, settings = self._run, self._settings

        def read(new: Request, inputs: Snapshot) -> None:
            new.ga, new.target = call.ga, call.target
            new.start_joints = np.asarray(rest, dtype=float)
            new.start = settings.arm.forward(new.start_joints)
            new.start_source = 'replanning stop'
            scene = self.scene(inputs)
            new.obstacles = scene.obstacles if scene is not None else call.obstacles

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
