"""
``trajga request --plan-only`` / ``--execute``: a client of the ``plan_trajectory`` action.

It sends one ``trajga_interfaces/action/PlanTrajectory`` goal (``execute`` false or true), shows
the feedback on a terminal (:class:`~trajga_ros.ros.client.action_report.FeedbackLine`), and prints
the result (:mod:`trajga_ros.ros.client.action_report`). Every wait is bounded: the server must
appear within ``--wait`` seconds (default 5), the goal must be answered as fast, the result
must come within ``--timeout``. A serial chain's goal (``--joints``, ``--pose``, ``--scene``,
``--cloud``) is published and filled in by :mod:`trajga_ros.ros.client.scene_publisher` and
:mod:`trajga_ros.ros.client.scene_messages` first. Ctrl-C (SIGINT) cancels the goal and waits up to
:data:`CANCEL_WAIT` seconds for its ``CANCELED`` result (a second Ctrl-C stops waiting); so does
``--timeout``. rclpy's own signal handlers are not installed: they would shut the context down
on SIGINT, and the cancel request could not be sent any more.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
import json
import signal
import sys
import threading
import time
from typing import Any

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Point
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from trajga_interfaces.action import PlanTrajectory
from trajga_ros.io.exit_codes import EXIT_BAD_INPUT, EXIT_NO_PATH
from trajga_ros.ros.client import action_report, scene_messages
from trajga_ros.ros.client.action_report import ActionAnswer, FeedbackLine
from trajga_ros.ros.client.chain_inputs import ChainRequest
from trajga_ros.ros.client.scene_publisher import ScenePublisher, SceneUnavailable
from trajga_ros.ros.messages import conversions

#: The action's name, relative: a namespace or a remapping moves it.
ACTION = 'plan_trajectory'
#: Seconds to wait for the action server (and for the goal's acceptance) by default.
SERVER_WAIT = 5.0
#: Seconds to wait for the result once the goal was canceled.
CANCEL_WAIT = 10.0
#: Seconds the server may be missing from the graph before the client stops waiting for it.
SERVER_LOST = 3.0


class ActionUnavailable(RuntimeError):
    """The action server did not appear, or did not answer the goal, in time."""


class Interrupts:
    """A count of SIGINTs, safe to bump from a signal handler (it only adds one)."""

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, signum: int = signal.SIGINT, frame: Any = None) -> None:
        """Count one interrupt (the signal handler's signature)."""
        self.count += 1


def build_goal(target: Any, start: Any = None, obstacles: Any = None, *,
               frame_id: str = 'base_link', execute: bool = False,
               ignore_obstacles_topic: bool = False, preset: str = '',
               max_planning_time: float = 0.0, replan: bool = False) -> Any:
    """
    Build a ``PlanTrajectory`` goal.

    :param target: end-effector target (x, y), m; None for a chain goal set afterwards
        (:func:`trajga_ros.ros.client.scene_messages.apply_chain_goal`).
    :param start: end-effector start (x, y), m; None: start from the arm's joint_states.
    :param obstacles: point obstacles (n, 2), m, added to the planner's ``obstacles`` topic
        (only these with ``ignore_obstacles_topic``); None: none.
    :param preset: ``paper``, ``default`` or '' (the node's parameter).
    :param max_planning_time: s; 0 = the node's parameter.
    :param replan: with ``execute``: stop and replan while the arm moves when new obstacles
        block the rest of the trajectory (or the arm leaves it).
    """
    goal = PlanTrajectory.Goal()
    if target is not None:
        goal.goal = conversions.pose_stamped(target, frame_id)
    goal.use_current_state = start is None
    if start is not None:
        goal.start = conversions.pose_stamped(start, frame_id)
    for x, y in ([] if obstacles is None else obstacles):
        goal.obstacles.append(Point(x=float(x), y=float(y), z=0.0))
    goal.ignore_obstacles_topic = ignore_obstacles_topic
    goal.execute = execute
    goal.replan = replan
    goal.preset = preset
    goal.max_planning_time = float(max_planning_time)
    return goal


class PlanTrajectoryClient(Node):
    """
    A node with a ``plan_trajectory`` action client, spun from the calling thread.

    :param name: this node's name.
    :param wait: seconds to wait for the server and for the goal's acceptance.
    :param interrupts: counts the SIGINTs: the first cancels the goal, a second stops waiting.
    :param kwargs: passed to :class:`rclpy.node.Node` (``namespace``, ``context``...).
    """

    def __init__(self, name: str = 'trajga_request', *, wait: float = SERVER_WAIT,
                 interrupts: Interrupts | None = None, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.wait = wait
        self.interrupts = interrupts or Interrupts()
        self._spinner = SingleThreadedExecutor(context=self.context)
        self._spinner.add_node(self)
        self._action = ActionClient(self, PlanTrajectory, ACTION)
        self.action_name = self.resolve_topic_name(ACTION)

    def destroy_node(self) -> None:
        """Destroy the action client, the executor and the node."""
        self._action.destroy()
        self._spinner.shutdown()
        super().destroy_node()

    def spin_once(self, timeout_sec: float) -> None:
        """Process this node's callbacks for at most ``timeout_sec`` (from the calling thread)."""
        self._spinner.spin_once(timeout_sec=timeout_sec)

    def _spin_until(self, done: Callable[[], bool], deadline: float) -> bool:
        while not done() and time.monotonic() < deadline:
            self._spinner.spin_once(timeout_sec=0.05)
        return done()

    def wait_for_server(self) -> None:
        """
        Wait up to ``wait`` seconds for the server (less when interrupted).

        :raises ActionUnavailable: when it did not appear.
        """
        deadline = time.monotonic() + self.wait
        while not self._action.server_is_ready():
            if self.interrupts.count:
                raise ActionUnavailable('interrupted before the goal was sent')
            if time.monotonic() > deadline:
                raise ActionUnavailable(
                    f'no plan_trajectory action server at {self.action_name} after '
                    f'{self.wait:g} s: is the planner running (same ROS_DOMAIN_ID, '
                    f'namespace)?')
            time.sleep(0.02)

    def send(self, goal: Any, *, timeout: float,
             on_feedback: Callable[[Any], None] | None = None,
             on_notice: Callable[[str], None] | None = None) -> ActionAnswer:
        """
        Send a goal and wait for its result; cancel it on SIGINT or after ``timeout``.

        :param timeout: seconds to wait for the result after the goal was accepted.
        :param on_feedback: called with each ``PlanTrajectory.Feedback``.
        :param on_notice: called with a line for the user when the goal is canceled (default:
            printed on stderr).
        :raises ActionUnavailable: when the server is missing or does not answer the goal.
        """
        self.wait_for_server()
        callback = None if on_feedback is None else (lambda msg: on_feedback(msg.feedback))
        sent = self._action.send_goal_async(goal, feedback_callback=callback)
        # An interrupt here is acted on once the goal is accepted: it is canceled at once.
        if not self._spin_until(sent.done, time.monotonic() + self.wait):
            raise ActionUnavailable(f'{self.action_name} did not answer the goal within '
                                    f'{self.wait:g} s')
        handle = sent.result()
        if not handle.accepted:
            return ActionAnswer(None, GoalStatus.STATUS_UNKNOWN, goal.execute,
                                error='the planner rejected the goal')
        result = handle.get_result_async()
        deadline = time.monotonic() + timeout
        canceled, give_up, interrupts_at_cancel = '', float('inf'), 0
        missing_since: float | None = None
        while not result.done():
            now = time.monotonic()
            if not canceled and (self.interrupts.count or now > deadline):
                canceled = 'interrupted (Ctrl-C)' if self.interrupts.count \
                    else f'no result within --timeout {timeout:g} s'
                (on_notice or _notice)(f'trajga: {canceled}: canceling the goal, waiting up '
                                       f'to {CANCEL_WAIT:g} s for its result')
                handle.cancel_goal_async()
                give_up, interrupts_at_cancel = now + CANCEL_WAIT, self.interrupts.count
            if now > give_up or (canceled and self.interrupts.count > interrupts_at_cancel):
                return ActionAnswer(None, GoalStatus.STATUS_UNKNOWN, goal.execute, canceled,
                                    error='the goal was canceled but its result did not '
                                    'arrive')
            # A planner that went away (killed) never answers: stop waiting soon after.
            missing_since = None if self._action.server_is_ready() \
                else (missing_since or now)
            if missing_since is not None and now - missing_since > SERVER_LOST:
                return ActionAnswer(None, GoalStatus.STATUS_UNKNOWN, goal.execute, canceled,
                                    error=f'the action server {self.action_name} went away '
                                    f'before the result')
            self._spinner.spin_once(timeout_sec=0.1)
        response = result.result()
        return ActionAnswer(response.result, response.status, goal.execute, canceled)


def prepare_chain_goal(goal: Any, chain: ChainRequest, scene: ScenePublisher) -> None:
    """
    Fill a chain's goal in, after publishing its scene (objects, then the cloud).

    The joint names of a ``--joints`` goal without ``--joint-names`` (and without a scene that
    names them) are read from the arm's ``joint_states``.

    :raises SceneUnavailable: when the planner does not subscribe the scene's topics in time or
        the joint names cannot be read.
    """
    names = chain.joint_names
    if chain.joints is not None and names is None:
        names = scene.joint_names(len(chain.joints))
    scene_messages.apply_chain_goal(goal, chain, names)
    if chain.obstacles is not None:
        scene.publish_objects(scene_messages.collision_objects(
            chain.obstacles, chain.frame_id, chain.scene_name or 'scene'))
    if chain.cloud is not None:
        scene.start_cloud(scene_messages.point_cloud(chain.cloud, chain.frame_id))


def _notice(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def run(args: argparse.Namespace, inputs: dict[str, Any]) -> int:
    """
    Run ``trajga request --plan-only`` or ``--execute``.

    :param args: the parsed arguments (see :func:`trajga_ros.cli.main.build_parser`).
    :param inputs: ``target``, ``start`` (None: the arm's state), ``obstacles`` (None: none)
        and ``chain`` (None, or the chain goal and scene), from
        :func:`trajga_ros.ros.client.client_inputs.request_inputs`.
    :return: the exit status of the outcome
        (:func:`trajga_ros.ros.client.action_report.exit_status`); 2 when the server cannot be
        reached.
    """
    chain: ChainRequest | None = inputs.get('chain')
    frame_id = chain.frame_id if chain is not None else (args.frame_id or 'base_link')
    goal = build_goal(inputs['target'], inputs['start'], inputs['obstacles'],
                      frame_id=frame_id, execute=args.execute,
                      ignore_obstacles_topic=args.ignore_obstacles_topic or args.no_obstacles,
                      preset=args.preset or '', max_planning_time=args.max_planning_time or 0.0,
                      replan=getattr(args, 'replan', False))
    line = FeedbackLine(sys.stdout, sys.stdout.isatty() and not args.json)
    interrupts = Interrupts()
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, interrupts) if main_thread else None
    node = scene = None
    try:
        rclpy.init(args=['trajga_request'], signal_handler_options=SignalHandlerOptions.NO)
        node = PlanTrajectoryClient(wait=args.wait or SERVER_WAIT, interrupts=interrupts,
                                    namespace=args.namespace)
        if chain is not None:
            scene = ScenePublisher(node, node.spin_once, args.wait or SERVER_WAIT)
            prepare_chain_goal(goal, chain, scene)
        answer = node.send(goal, timeout=args.timeout, on_feedback=line.show,
                           on_notice=lambda text: (line.clear(), _notice(text)))
    except (ActionUnavailable, SceneUnavailable) as exc:
        line.clear()
        print(f'trajga: error: {exc}', file=sys.stderr)
        return EXIT_NO_PATH if interrupts.count else EXIT_BAD_INPUT
    finally:
        line.clear()
        if scene is not None:
            scene.close()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    if answer.result is None:
        print(f'trajga: error: {answer.error}', file=sys.stderr)
    data = action_report.answer_json(answer)
    if args.json:
        print(json.dumps(data, allow_nan=False))
    elif answer.result is not None:
        print(action_report.format_answer(data))
    name, _ = action_report.outcome_name(answer)
    # A goal canceled whose result was lost still ends as the cancel does.
    return action_report.exit_status('CANCELED' if answer.canceled and answer.result is None
                                     else name)
