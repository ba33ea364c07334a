"""
``trajga request``: a small client of the planner node, for machines without the ``ros2`` CLI.

With ``--plan-only`` or ``--execute`` it sends one goal to the ``plan_trajectory`` action
(:mod:`trajga_ros.ros.client.action_client`): typed outcome, feedback, cancel on Ctrl-C. Without
them it sets the obstacles (a latched ``PoseArray``, published once the planner subscribes and
acknowledged before the call), then calls ``plan`` (``nav_msgs/GetPlan``, from ``--start`` or
the arm's current state) or, with ``--latest``, publishes ``start_pose``/``target_pose`` and
calls ``plan_latest`` (``std_srvs/Trigger``). It prints the outcome, with the reason of a
failure, which it reads from ``plan_status`` (a GetPlan response has no message field). When no
status arrives it says so and reports only what the service answered: a path, or none, with
the outcome unknown. Exit status like ``trajga plan`` (:mod:`trajga_ros.io.exit_codes`): 0 on
success, 1 when no collision-free path was found (no valid path, timed out, preempted,
canceled, a controller that did not execute the trajectory) or the outcome is unknown, 2 on bad
input or when the planner cannot be reached, 3 on an internal error of the planner.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.srv import GetPlan
import numpy as np
from numpy.typing import ArrayLike
import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.exit_codes import EXIT_BAD_INPUT, exit_code, EXIT_NO_PATH
from trajga_ros.ros.client.client_inputs import request_inputs
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.support.node_support import LATCHED_QOS

#: Seconds to wait for a request's plan_status once the service has answered.
STATUS_WAIT = 3.0
#: Inputs are reliable and latched: a planner that starts later still gets the obstacles (it
#: subscribes them transient_local too); start and target reach only a running planner.
INPUT_QOS = LATCHED_QOS


class PlannerUnavailable(RuntimeError):
    """The planner's services or subscriptions did not appear in time."""


class PlannerClient(Node):
    """
    Talk to a ``trajga_planner`` node: publish its inputs, call its services.

    :param name: this node's name.
    :param wait: seconds to wait for the planner's subscriptions and services.
    :param status_wait: seconds to wait for a request's plan_status after the answer.
    :param kwargs: passed to :class:`rclpy.node.Node` (``namespace``, ``context``...).
    """

    def __init__(self, name: str = 'trajga_request', *, wait: float = 10.0,
                 status_wait: float = STATUS_WAIT, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.wait = wait
        self.status_wait = status_wait
        self._spinner = SingleThreadedExecutor(context=self.context)
        self._spinner.add_node(self)
        self.statuses: list[DiagnosticStatus] = []
        self.create_subscription(DiagnosticStatus, 'plan_status', self.statuses.append,
                                 INPUT_QOS)
        self._publishers_by_topic: dict[str, Any] = {}
        self._plan = self.create_client(GetPlan, 'plan')
        self._latest = self.create_client(Trigger, 'plan_latest')

    def spin_once(self, timeout_sec: float) -> None:
        """Process this node's callbacks for at most ``timeout_sec`` (from the main thread)."""
        self._spinner.spin_once(timeout_sec=timeout_sec)

    def publish_input(self, topic: str, msg: PoseArray | PoseStamped) -> None:
        """
        Publish a latched input once the planner subscribes, and wait for its acknowledgement.

        :raises PlannerUnavailable: when nobody subscribes ``topic`` in time.
        """
        if topic not in self._publishers_by_topic:
            self._publishers_by_topic[topic] = self.create_publisher(type(msg), topic,
                                                                     INPUT_QOS)
        publisher = self._publishers_by_topic[topic]
        deadline = time.monotonic() + self.wait
        while publisher.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise PlannerUnavailable(f'nobody subscribes {publisher.topic_name} after '
                                         f'{self.wait:g} s: is the planner running (same '
                                         f'ROS_DOMAIN_ID, namespace)?')
            time.sleep(0.02)
        publisher.publish(msg)
        publisher.wait_for_all_acked(Duration(seconds=self.wait))

    def _call(self, client: Any, request: Any, timeout: float) -> Any:
        name = self.resolve_service_name(client.srv_name)
        if not client.wait_for_service(timeout_sec=self.wait):
            raise PlannerUnavailable(f'no service {name} after {self.wait:g} s: is the planner '
                                     f'running (same ROS_DOMAIN_ID, namespace)?')
        future = client.call_async(request)
        self._spinner.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            raise PlannerUnavailable(f'no answer from {name} within {timeout:g} s')
        return future.result()

    def _status(self, match: dict[str, str]) -> dict[str, str]:
        """Wait for the plan_status whose values contain ``match``; {} if none comes."""
        deadline = time.monotonic() + self.status_wait
        while True:
            for status in reversed(self.statuses):
                values = {kv.key: kv.value for kv in status.values}
                if all(values.get(k) == v for k, v in match.items()):
                    return values
            if time.monotonic() > deadline:
                return {}
            self.spin_once(0.05)

    def plan(self, goal: ArrayLike, start: ArrayLike | None = None,
             frame_id: str = 'base_link', timeout: float = 120.0) -> dict[str, Any]:
        """
        Call ``plan`` (GetPlan): from ``start`` (None: the arm's current state) to ``goal``.

        :return: the result (see :func:`result_json`).
        """
        request = GetPlan.Request()
        stamp = self.get_clock().now().to_msg()
        # The stamp identifies this request's plan_status.
        request.goal = conversions.pose_stamped(goal, frame_id, stamp)
        if start is not None:
            request.start = conversions.pose_stamped(start, frame_id)
        response = self._call(self._plan, request, timeout)
        points = conversions.path_to_points(response.plan)
        values = self._status({'request_stamp': f'{stamp.sec}.{stamp.nanosec:09d}'})
        if values:
            return result_json('plan', values, points)
        # Without a status only the answer is known: a path (or none), not the outcome.
        answer = f'a path of {len(points)} poses' if len(points) else 'no path'
        return result_json('plan', {'reason': f'no plan_status received within '
                                              f'{self.status_wait:g} s; the service answered '
                                              f'with {answer}'}, points, status=False)

    def plan_latest(self, timeout: float = 120.0) -> dict[str, Any]:
        """Call ``plan_latest`` (Trigger); return the result (see :func:`result_json`)."""
        response = self._call(self._latest, Trigger.Request(), timeout)
        message = response.message
        number = message.rsplit('[request ', 1)[-1].rstrip(']') if '[request ' in message \
            else ''
        values = self._status({'request': number}) if number else {}
        if values:
            result = result_json('plan_latest', values, np.zeros((0, 2)))
        else:
            # The answer's message is the node's one-line summary: its outcome is known, its
            # figures are not.
            outcome, _, reason = message.rsplit(' [request ', 1)[0].partition(': ')
            result = result_json('plan_latest', {
                'outcome': outcome, 'request': number,
                'reason': '' if response.success else reason}, np.zeros((0, 2)), status=False)
        result['message'] = message
        return result


def _number(values: dict[str, str], key: str) -> float | None:
    try:
        value = float(values[key])
    except (KeyError, ValueError):
        return None
    return value if math.isfinite(value) else None


def result_json(service: str, values: dict[str, str], points: np.ndarray,
                status: bool = True) -> dict[str, Any]:
    """
    Describe a planner answer as JSON-ready data (rad, m, s).

    :param values: the plan_status values of the request (without a status: what the service
        answered); a missing outcome is ``unknown``, missing figures are None.
    :param points: the end-effector path (m), shape ``(n, 2)`` (empty for plan_latest).
    :param status: False when no plan_status was received (``status_received`` in the JSON).
    """
    name = values.get('outcome', '')
    outcome = Outcome[name] if name in Outcome.__members__ else None
    generations = values.get('generations', '')
    return {
        'service': service,
        'outcome': outcome.value if outcome else 'unknown',
        'success': outcome is Outcome.SUCCEEDED,
        'status_received': status,
        'reason': values.get('reason', ''),
        'note': values.get('note', ''),
        'request': values.get('request', ''),
        'cost': _number(values, 'cost_rad'),
        'cost_deg': _number(values, 'cost_deg'),
        'plan_time_s': _number(values, 'plan_time_s'),
        'generations': int(generations) if generations.isdigit() else None,
        'seed': values.get('seed') or None,
        'obstacles': values.get('obstacles', ''),
        'start': values.get('start', ''),
        'start_source': values.get('start_source', ''),
        'target': values.get('target', ''),
        'trajectory_duration_s': _number(values, 'trajectory_duration_s'),
        'path': np.asarray(points).tolist(),
    }


def exit_status(result: dict[str, Any]) -> int:
    """Return the exit status of a result, as ``trajga plan``'s; 1 for an unknown outcome."""
    try:
        return exit_code(Outcome(result['outcome']))
    except ValueError:
        return EXIT_NO_PATH


def format_result(result: dict[str, Any]) -> str:
    """Describe a result in a few human-readable lines (angles in degrees), figures if known."""
    if result['success'] and result['cost_deg'] is not None:
        lines = [f'{result["outcome"]}: T = {result["cost_deg"]:.2f} deg '
                 f'({result["cost"]:.4f} rad), planned in {result["plan_time_s"]:.3f} s, '
                 f'{result["generations"]} generations (seed {result["seed"]})']
        if result['trajectory_duration_s'] is not None:
            lines.append(f'  trajectory of {result["trajectory_duration_s"]:.2f} s published '
                         f'on joint_trajectory')
    elif result['success']:
        lines = [f'{result["outcome"]}: no plan_status received, the figures are unknown']
    else:
        lines = [f'{result["outcome"]}: {result["reason"]}' if result['reason']
                 else result['outcome']]
    if result['success'] and result['note']:
        lines.append(f'  {result["note"]}')
    if result['target'] not in ('', '?'):
        lines.append(f'  start {result["start"]} ({result["start_source"]}), target '
                     f'{result["target"]}, {result["obstacles"]} obstacle(s)')
    if result['path']:
        lines.append(f'  end-effector path of {len(result["path"])} poses')
    return '\n'.join(lines)


def run(args: argparse.Namespace) -> int:
    """
    Run ``trajga request`` with parsed arguments (see :func:`trajga_ros.cli.main.build_parser`).

    :return: the exit status.
    """
    try:
        inputs = request_inputs(args)
    except ValueError as exc:  # ScenarioError is a ValueError
        print(f'trajga: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.plan_only or args.execute:
        from trajga_ros.ros.client import action_client  # the typed interface's package only here
        return action_client.run(args, inputs)
    rclpy.init(args=['trajga_request'])
    node = None
    try:
        node = PlannerClient(wait=args.wait or 10.0, namespace=args.namespace)
        frame = args.frame_id or 'base_link'
        if inputs['obstacles'] is not None:
            node.publish_input('obstacles',
                               conversions.points_to_pose_array(inputs['obstacles'], frame))
        if args.latest:
            for topic in ('start', 'target'):
                if inputs[topic] is not None:
                    node.publish_input(f'{topic}_pose',
                                       conversions.pose_stamped(inputs[topic], frame))
            result = node.plan_latest(args.timeout)
        else:
            result = node.plan(inputs['target'], inputs['start'], frame, args.timeout)
    except PlannerUnavailable as exc:
        print(f'trajga: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return EXIT_NO_PATH
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if args.json:
        print(json.dumps(result, allow_nan=False))
    else:
        print(format_result(result))
    return exit_status(result)
