"""
The planner node's words for a request: its log line, ``plan_status`` and ``/diagnostics``.

One request gives one line in the log, one ``plan_status`` (diagnostic_msgs/DiagnosticStatus,
named ``<node>: plan``) whose key-value pairs are what a client reads (the outcome, reason and
figures, matched to a GetPlan call by ``request_stamp``), and on ``/diagnostics`` (status
``<node>: planning``) its progress while the GA runs, then the same values with ``state: done``;
between requests the same status is a heartbeat with ``state: idle``. The ``<node>`` of a name
is the node's fully qualified name (``/arm1/trajga_planner``), so that the statuses of two
planners in two namespaces differ on the one ``/diagnostics`` topic. Levels: OK on success (WARN
when the search was cut short: the result has a note), WARN when preempted by a newer request
(nothing is wrong), ERROR otherwise, refusals and internal errors included. The result's own
words (its one-line summary, its fields) are the shared serializer's,
:mod:`trajga_ros.io.serialize`, as in ``trajga plan``; the request's are added here. No node
here: unit-tested without a graph.
"""

from __future__ import annotations

import math
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.serialize import status_fields, summary_line
from trajga_ros.planning import PlanResult
from trajga_ros.ros.requests.progress import Progress
from trajga_ros.ros.requests.request import Request

#: The task of ``plan_status``, after the node's name.
PLAN_TASK = 'plan'
#: The task of the ``/diagnostics`` statuses (progress, outcome, heartbeat).
PLANNING_TASK = 'planning'


def status_name(node: str, task: str) -> str:
    """
    Name a status of a node, diagnostic_updater's way: ``'<node>: <task>'``.

    :param node: the node's fully qualified name, e.g. ``/arm1/trajga_planner``.
    :param task: :data:`PLAN_TASK` or :data:`PLANNING_TASK`.
    """
    return f'{node}: {task}'


def xy_text(xy: Any) -> str:
    """
    Return a position (m) as ``(x, y)`` with three decimals, ``?`` when unknown.

    A serial arm's tip position, ``(x, y, z)``, is written with its three coordinates.
    """
    if xy is None:
        return '?'
    if len(xy) == 3:
        return f'({xy[0]:.3f}, {xy[1]:.3f}, {xy[2]:.3f})'
    return f'({xy[0]:.3f}, {xy[1]:.3f})'


def stamp_text(stamp: Time | None) -> str:
    """Return a stamp as ``sec.nanosec`` (nine digits), the key clients match; '' for none."""
    return '' if stamp is None else f'{stamp.sec}.{stamp.nanosec:09d}'


def status_level(result: PlanResult) -> bytes:
    """
    Return the diagnostic level of a finished request.

    :return: OK for a success, WARN for a success with a note (the search was cut short) and
        for PREEMPTED (a newer request superseded it: nothing is wrong), ERROR otherwise.
    """
    if result.outcome is Outcome.SUCCEEDED:
        return DiagnosticStatus.WARN if result.note else DiagnosticStatus.OK
    if result.outcome is Outcome.PREEMPTED:
        return DiagnosticStatus.WARN
    return DiagnosticStatus.ERROR


def progress_message(progress: Progress, generations: int) -> str:
    """
    Describe a running plan in one line.

    :param generations: the most generations the GA may run.
    :return: e.g. ``planning, generation 37/500, best T 110.2 deg, 0.41 s``.
    """
    best = f'best T {math.degrees(progress.best_cost):.1f} deg' if progress.feasible \
        else 'no feasible path yet'
    return (f'planning, generation {progress.generation}/{generations}, {best}, '
            f'{progress.elapsed_s:.2f} s')


def obstacle_count(request: Request) -> str:
    """Return the number of obstacles of a request, ``?`` when they were not read."""
    if request.chain_obstacles is not None:
        return str(request.chain_obstacles.count)
    return '?' if request.obstacles is None else str(len(request.obstacles))


def log_line(request: Request, result: PlanResult) -> str:
    """
    Describe a finished request in one line of the log.

    :return: e.g. ``request 1 (plan): start (1.700, 0.800) from joint_states, target
        (-1.800, 0.200), 1 obstacle(s) -> SUCCEEDED: cost ...``.
    """
    line = (f'request {request.number} ({request.source}): start {xy_text(request.start)} '
            f'from {request.start_source or "?"}, target {xy_text(request.target)}, '
            f'{obstacle_count(request)} obstacle(s) -> {summary_line(result)}')
    if result.outcome is not Outcome.SUCCEEDED:
        line += f' [{result.plan_time_s:.3f} s, {result.generations} generations]'
    return line


def result_values(request: Request, result: PlanResult) -> dict[str, str]:
    """
    Return the key-value pairs of a finished request's ``plan_status`` (rad, deg, s).

    The request's own (``request``, ``source``, ``request_stamp``), the result's as
    :func:`trajga_ros.io.serialize.status_fields` gives them (``outcome``, ``reason``, ``note``,
    ``cost_rad``, ``cost_deg``...), then the inputs read (``start``, ``start_source``,
    ``target``, ``obstacles``).
    """
    return {
        'request': str(request.number),
        'source': request.source,
        'request_stamp': stamp_text(request.stamp),
        **status_fields(result),
        'start': xy_text(request.start),
        'start_source': request.start_source,
        'target': xy_text(request.target),
        'obstacles': obstacle_count(request),
    }


def progress_values(request: Request, progress: Progress) -> dict[str, str]:
    """Return the key-value pairs of a progress status on ``/diagnostics`` (deg, s)."""
    config = request.config
    return {
        'state': 'planning',
        'request': str(request.number),
        'source': request.source,
        'request_stamp': stamp_text(request.stamp),
        'generation': str(progress.generation),
        'max_generations': str(config.generations),
        'best_cost_deg': f'{math.degrees(progress.best_cost):.4f}',
        'feasible': str(progress.feasible).lower(),
        'elapsed_s': f'{progress.elapsed_s:.4f}',
        'max_planning_time_s': f'{config.max_planning_time:g}',
    }


def done_values(status: DiagnosticStatus, result: PlanResult) -> dict[str, str]:
    """Return the key-value pairs of the final ``/diagnostics`` status: ``plan_status``'s."""
    return {'state': 'done', 'feasible': str(result.feasible).lower(),
            **{kv.key: kv.value for kv in status.values}}


def heartbeat_message(last_request: int | None, last_outcome: str) -> str:
    """
    Describe the planner between requests in one line.

    :param last_request: the number of the last request answered, None before the first.
    :param last_outcome: its outcome's name.
    :return: e.g. ``idle, last request 3: SUCCEEDED``, or ``idle, no request yet``.
    """
    if last_request is None:
        return 'idle, no request yet'
    return f'idle, last request {last_request}: {last_outcome}'


def heartbeat_values(last_request: int | None, last_outcome: str,
                     geometry_source: str, arm: str = '') -> dict[str, str]:
    """
    Return the key-value pairs of a heartbeat on ``/diagnostics``.

    :param last_request: the number of the last request answered, None before the first.
    :param last_outcome: its outcome's name (``''`` before the first).
    :param geometry_source: where the arm's geometry comes from (``parameters`` or
        ``robot_description: ...``).
    :param arm: which arm is planned for (the two-link arm, or a serial arm: name, joints,
        tip, and whether its model is still being built); '' leaves the key out.
    """
    values = {'state': 'idle',
              'last_request': '' if last_request is None else str(last_request),
              'last_outcome': last_outcome,
              'geometry_source': geometry_source}
    if arm:
        values['arm'] = arm
    return values


def diagnostic_status(name: str, level: bytes, message: str, values: dict[str, str],
                      hardware_id: str = '') -> DiagnosticStatus:
    """Build a DiagnosticStatus from its key-value pairs."""
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])


def plan_status(node_name: str, request: Request, result: PlanResult) -> DiagnosticStatus:
    """
    Build the ``plan_status`` of a finished request, named ``<node_name>: plan``.

    :param node_name: the node's fully qualified name (see :func:`status_name`).
    """
    return diagnostic_status(status_name(node_name, PLAN_TASK), status_level(result),
                             summary_line(result), result_values(request, result))
