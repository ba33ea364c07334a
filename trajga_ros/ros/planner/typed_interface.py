"""
The planner node's typed interface: the ``plan_trajectory`` action, ``compute_trajectory``.

For a serial arm from ``robot_description`` (``chain``) a request is read by
:func:`~trajga_ros.ros.requests.chain_request.read_chain_typed` (joint or ``tip_link`` pose
goals) and its execution followed by :mod:`trajga_ros.ros.execution.chain_execution`.

Both go through the node's one request path (a :class:`~trajga_ros.ros.requests.request.Request`
planned by the worker thread, like ``plan`` and ``plan_latest``) and answer with a
``PlanOutcome`` (code, name, reason) and the plan (docs/ros.md, "How to ask for a plan").

``compute_trajectory`` plans only: nothing is sent to the arm. A goal of ``plan_trajectory``
is accepted, then read: a bad one ends at once (ABORTED with its outcome) and leaves the
running goal alone; a good one preempts the running goal (PREEMPTED, status ABORTED), whether
that one is planning or executing, as in ros2/examples' ``action_server_single_goal``. While it
plans, the feedback (state PLANNING: generation, best cost, feasible, elapsed) comes from the
worker's throttled progress, five a second. Plan only (``execute`` false): the result is the
plan. With ``execute``, this goal's thread (an executor thread, not the worker, which is free
to plan the next request) sends the plan on ``joint_trajectory`` once that has a subscriber
(up to ``execution_start_timeout``: a command sent before the controller is matched is lost),
then follows its execution (:mod:`trajga_ros.ros.execution.execution`), waiting on an event;
feedback EXECUTING with the progress, five a second. The arm arrived: SUCCEEDED, ``executed`` true;
it did not: CONTROL_FAILED with the reason. Another trajectory sent to the arm (by any
request) ends the following: PREEMPTED.

With ``execute`` and ``replan`` the execution is followed by
:class:`~trajga_ros.ros.execution.replan.Replanning` instead: new obstacles that block the rest of
the trajectory, or an arm that leaves it, stop the arm and replan (feedback REPLANNING, the
result's ``replans``, at most ``max_replans``). Without ``replan`` an arm farther than
``max_tracking_error`` from its path ends the goal CONTROL_FAILED.

A cancel stops the GA within a generation (CANCELED, status CANCELED). During the execution
(with or without ``replan``) a cancel or a newer goal stops the arm along the path it executes,
within the acceleration limits (:func:`~trajga_ros.ros.execution.replan_stop.halt`: the replanning
stop, stamped so that the controller takes it up where the arm is), and the goal ends once the stop
is sent. An executed goal from the arm's state while the arm plays such a stop (the goal that
preempted it, which waits for the stop to be sent, or one sent after a cancel) plans from where
the stop ends and sends its plan once the arm rests there. A trajectory sent by another request
replaces the playing one: no stop.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping
import dataclasses
import threading
import traceback
from typing import Any

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.control.execution_monitor import Execution
from trajga_ros.control.replan_curve import ControllerCurve
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import PlanResult
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.ros.execution.chain_execution import follow_chain
from trajga_ros.ros.execution.chain_replan import ChainReplanning
from trajga_ros.ros.execution.execution import execution_limits, ExecutionFollower, GoalRun
from trajga_ros.ros.execution.goal_steps import await_controller, word_execution
from trajga_ros.ros.execution.replan import Replanning
from trajga_ros.ros.execution.replan_stop import follow_to_rest, halt, ReplanEvent, track
from trajga_ros.ros.planner.request_path import RequestPath
from trajga_ros.ros.requests.chain_freshness import plan_in_current_scene
from trajga_ros.ros.requests.chain_request import read_chain_typed, restart_chain
from trajga_ros.ros.requests.inputs import Snapshot
from trajga_ros.ros.requests.job import internal_error
from trajga_ros.ros.requests.progress import Progress, PROGRESS_PERIOD
from trajga_ros.ros.requests.request import Request
from trajga_ros.ros.requests.typed_messages import (
    execution_feedback,
    fill_result,
    outcome_msg,
    planning_feedback,
    points_xy,
    read_typed,
)

#: Seconds between two feedback messages while executing (as the GA's progress: 5 Hz).
FEEDBACK_PERIOD = PROGRESS_PERIOD
#: Stops of replanning goals kept for :attr:`TypedInterface.replan_events`.
REPLAN_EVENTS_KEPT = 200
#: ``start_source`` of a goal that starts where the arm's stop ends (replanning, cancel...).
STOP_START = "the arm's stop"
#: Seconds a newer goal from the arm's state waits for the executing goal's stop to be sent.
HALT_WAIT = 2.0


class TypedInterface:
    """
    Serve ``plan_trajectory`` and ``compute_trajectory`` for a planner node.

    :param node: the planner node.
    :param path: the node's request path.
    :param values: returns the node's parameter values, by name.
    :param group: the callback group: a reentrant one, since goals and calls wait.
    :param chain: the node's serial arm (:class:`~trajga_ros.ros.planner.chain_input.ChainInput`)
        or None: while it is active, requests are read for it.
    """

    def __init__(self, node: Node, path: RequestPath,
                 values: Callable[[], Mapping[str, Any]], group: CallbackGroup,
                 chain: Any = None) -> None:
        self._node = node
        self._chain = chain
        #: Returns the scene inputs' obstacles for chain requests (the lead wires
        #: ``SceneInputs.snapshot`` here); None: the obstacles topic and the goal's only.
        self.scene: Callable[[], Any] | None = None
        self._path = path
        self.node, self.path = node, path
        #: The planner's command publisher (``joint_trajectory``): stops go out on it.
        self.command = next(p for p in node.publishers if p.msg_type is JointTrajectory)
        #: The latest stops of replanning goals (reaction and replan times), oldest first.
        self.replan_events: deque[ReplanEvent] = deque(maxlen=REPLAN_EVENTS_KEPT)
        self._values = values
        self._lock = threading.Lock()
        self._runs: dict[bytes, GoalRun] = {}
        self._current: GoalRun | None = None
        self._server = ActionServer(node, PlanTrajectory, 'plan_trajectory',
                                    execute_callback=self._execute,
                                    goal_callback=lambda goal: GoalResponse.ACCEPT,
                                    cancel_callback=self._cancel, callback_group=group)
        self._service = node.create_service(ComputeTrajectory, 'compute_trajectory',
                                            self._compute, callback_group=group)

    def destroy(self) -> None:
        """Destroy the action server and the service."""
        self._server.destroy()
        self._node.destroy_service(self._service)

    def _reader(self, msg: Any, run: GoalRun | None = None) -> Any:
        values, executions = self._values(), self._path.executions

        def read(call: Request, inputs: Snapshot) -> None:
            chain = self._chain is not None and self._chain.active
            if chain:
                read_chain_typed(call, msg, inputs, values, self._chain.arm_for_request(),
                                 self.scene)
            else:
                read_typed(call, msg, inputs, values)
            with self._lock:
                previous = self._current
            if run is not None and previous is not None and previous.moving \
                    and call.start_source == 'joint_states':
                call.build_problem()  # a bad goal is refused before it stops the arm
                previous.preempt(f'preempted by a newer goal (request {call.number})', HALT_WAIT)
            braking = executions.braking
            if run is not None and braking is not None and call.start_source == 'joint_states':
                run.braking, call.start_source = braking, STOP_START  # start where it rests
                if chain:
                    restart_chain(call, braking.rest)
                else:
                    call.start_joints = braking.rest
                    call.start = call.settings.arm.forward(call.start_joints)
        return read

    def _stamp(self) -> Any:
        return self._node.get_clock().now().to_msg()

    # --- the service ------------------------------------------------------------------------

    def _compute(self, request: ComputeTrajectory.Request,
                 response: ComputeTrajectory.Response) -> ComputeTrajectory.Response:
        """Plan only: return the trajectory without sending it."""
        call, result = self._path.handle('compute_trajectory', self._reader(request),
                                         stamp=request.goal.header.stamp, send=False)
        return fill_result(response, call, result, self._stamp())

    # --- the action -------------------------------------------------------------------------

    def _cancel(self, goal_handle: ServerGoalHandle) -> CancelResponse:
        with self._lock:
            run = self._runs.get(bytes(goal_handle.goal_id.uuid))
        if run is not None:
            run.interrupt(Outcome.CANCELED, 'canceled by the client')
        return CancelResponse.ACCEPT

    def _execute(self, goal_handle: ServerGoalHandle) -> PlanTrajectory.Result:
        goal = goal_handle.request
        run = GoalRun(goal_handle)
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            self._runs[key] = run
        try:
            return self._run(run, goal)
        except Exception as exc:  # noqa: BLE001 - a goal must end with an outcome, whatever
            self._node.get_logger().error(f'plan_trajectory: the goal raised:\n'
                                          f'{traceback.format_exc()}')
            result = internal_error(exc, 'the plan_trajectory goal raised')
            msg = PlanTrajectory.Result(outcome=outcome_msg(result.outcome, result.reason),
                                        cost=result.cost)
            msg.request_id = run.call.number if run.call is not None else 0
            if goal_handle.is_active:
                goal_handle.abort()
            return msg
        finally:
            run.settled()
            with self._lock:
                self._runs.pop(key, None)
                if self._current is run:
                    self._current = None

    def _run(self, run: GoalRun, goal: PlanTrajectory.Goal) -> PlanTrajectory.Result:
        def feedback(progress: Progress) -> None:
            run.goal_handle.publish_feedback(
                planning_feedback(progress, call.config.generations, run.elapsed))

        reader = self._reader(goal, run if goal.execute else None)
        call, refused = self._path.prepare('plan_trajectory', reader,
                                           stamp=goal.goal.header.stamp, send=goal.execute,
                                           follow=goal.execute, on_progress=feedback)
        run.call = call
        if refused is not None:
            return self._finish(run, call, refused)
        with self._lock:
            previous, self._current = self._current, run
        if previous is not None:
            previous.interrupt(Outcome.PREEMPTED, f'preempted by a newer goal (request '
                                                  f'{call.number})')
        run.goal_handle.publish_feedback(planning_feedback(None, call.config.generations,
                                                           run.elapsed))
        if run.goal_handle.is_cancel_requested:
            run.interrupt(Outcome.CANCELED, 'canceled by the client')
        result = self._plan(run, call)

        def plan_again() -> tuple[Request, PlanResult, bool]:
            again, refused = self._path.prepare('plan_trajectory', reader,
                                                stamp=goal.goal.header.stamp, send=True,
                                                follow=True, on_progress=feedback)
            run.call = again
            return (again, refused, True) if refused is not None \
                else (again, self._plan(run, again), False)

        # A serial arm's scene may have changed under the plan: never send a path into it.
        call, result, refused = plan_in_current_scene(
            call, result, goal, plan_again, self._path.inputs.snapshot, self.scene,
            self._node.get_logger().warning)
        if refused:
            return self._finish(run, call, result)
        executed = False
        if result.outcome is Outcome.SUCCEEDED and call.follow:
            result, executed = self._execute_plan(run, call, result, goal)
        return self._finish(run, call, result, executed)

    def _plan(self, run: GoalRun, call: Request) -> PlanResult:
        """Plan ``call`` in the worker for the goal ``run`` and wait for its result."""
        job = self._path.submit(call)
        run.attach(job)
        return self._path.wait(job)

    def _execute_plan(self, run: GoalRun, call: Request, result: PlanResult,
                      goal: PlanTrajectory.Goal) -> tuple[PlanResult, bool]:
        """Send the plan once the arm rests at its start and the controller is there; follow."""
        settings = call.settings
        if run.braking is not None:  # the arm plays a stop: the plan starts where it rests
            follower = ExecutionFollower(call.number, run.braking.trajectory,
                                         run.braking.published, execution_limits(settings),
                                         call.joint_names, call.joint_signs)
            self._path.executions.sent(call.number, 'waiting for the arm to stop', follower,
                                       run.braking)
            rested, why = follow_to_rest(run, self._path.executions, follower, lambda: None)
            if not rested and not isinstance(why, tuple):
                why = f'the arm did not come to rest where its stop ends: {why}'
                return dataclasses.replace(result, outcome=Outcome.CONTROL_FAILED, note='',
                                           reason=why), False
        heard = self._await_controller(run, settings.execution_start_timeout)
        try:
            follower = run.send(lambda: self._path.send(call, result))
        except Exception as exc:  # noqa: BLE001 - a success not sent is not a success
            self._node.get_logger().error(f'request {call.number}: sending the plan raised:\n'
                                          f'{traceback.format_exc()}')
            return internal_error(exc, 'sending the plan raised', result.seed), False
        if follower is None:
            outcome, why = run.interruption
            return dataclasses.replace(result, outcome=outcome, note='',
                                       reason=f'{why} before the plan was sent to the arm'), False
        if call.chain is not None and not goal.replan:
            return follow_chain(self, run, call, result, follower, heard, self._word)
        if goal.replan:
            replanning = ChainReplanning(self, run, call, goal, self._word) \
                if call.chain is not None else \
                Replanning(self, run, call, points_xy(goal.obstacles),
                           not goal.ignore_obstacles_topic, self._word)
            try:
                return replanning.execute(result, follower, heard)
            finally:
                run.replans = replanning.replans
        return self._follow(run, call, result, follower, heard)

    def _await_controller(self, run: GoalRun, timeout: float) -> bool:
        """Wait for a subscriber of ``joint_trajectory`` (:func:`.goal_steps.await_controller`)."""
        return await_controller(self._path.trajectory_subscribers, run, timeout)

    def _follow(self, run: GoalRun, call: Request, result: PlanResult,
                follower: ExecutionFollower, heard: bool) -> tuple[PlanResult, bool]:
        """Follow the execution of the plan sent; return its result and whether it arrived."""
        settings, note, index = call.settings, '', 0
        curve = ControllerCurve.build(result.trajectory, settings.arm.link_lengths)
        try:
            if run.interruption is not None:
                follower.stop(*run.interruption)
            while True:
                if run.goal_handle.is_cancel_requested:
                    run.interrupt(Outcome.CANCELED, 'canceled by the client')
                verdict = follower.wait(FEEDBACK_PERIOD)
                if follower.stopped is not None:  # a cancel or a newer goal: stop the arm
                    note = halt(self, run, call, curve, index, follower,
                                Scene(call.obstacles, settings.clearance))
                    break
                if verdict.state is not Execution.RUNNING:
                    break
                index = track(self._path.inputs, settings, curve, index)
                run.goal_handle.publish_feedback(execution_feedback(
                    result, call.config.generations, verdict.progress, run.elapsed))
        finally:
            run.settled()
            self._path.executions.finish(follower)
        return self._word(call, result, follower, verdict, heard, note)

    def _word(self, call: Request, result: PlanResult, follower: ExecutionFollower,
              verdict: Any, heard: bool, note: str = '') -> tuple[PlanResult, bool]:
        """Word how a followed execution ended (:func:`.execution.word_execution`)."""
        return word_execution(self._node.get_logger(), call, result, follower, verdict, heard,
                              note)

    def _finish(self, run: GoalRun, call: Request, result: PlanResult,
                executed: bool = False) -> PlanTrajectory.Result:
        """End the goal with its result: SUCCEEDED, CANCELED, or ABORTED with the outcome."""
        msg = fill_result(PlanTrajectory.Result(), call, result, self._stamp())
        msg.executed, msg.replans = executed, run.replans
        handle = run.goal_handle
        if result.outcome is Outcome.SUCCEEDED:
            handle.succeed()
        elif result.outcome is Outcome.CANCELED and handle.is_cancel_requested:
            handle.canceled()
        else:
            handle.abort()
        return msg
