"""
What ``trajga request --plan-only`` / ``--execute`` prints: the feedback line and the result.

No node here, only messages in and text or JSON-ready data out, so that every word the user
reads is tested without a ROS graph. The feedback is one line rewritten in place on a
terminal: ``PLANNING  generation 37/500  best T 110.23 deg  0.41 s`` while the GA runs,
``EXECUTING  progress 45%  3.20 s`` while the arm moves. The result is the outcome's name
(``trajga_interfaces/msg/PlanOutcome``), its reason, cost, planning time, generations,
``request_id`` and whether the arm executed the trajectory; :func:`answer_json` is the
``--json`` object. With ``execute`` an outcome is a success only when the result says
``executed``: a ``SUCCEEDED`` without it is reported as ``CONTROL_FAILED``.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import shutil
from typing import Any, TextIO

from action_msgs.msg import GoalStatus
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import PlanOutcome
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.exit_codes import exit_code, EXIT_NO_PATH
from trajga_ros.ros.messages import conversions

#: PlanOutcome's constants by code, e.g. ``{-9: 'CANCELED'}``.
OUTCOME_NAMES = {getattr(PlanOutcome, name): name for name in dir(PlanOutcome)
                 if name.isupper() and isinstance(getattr(PlanOutcome, name), int)}
#: GoalStatus's terminal states by value, for the JSON.
STATUS_NAMES = {GoalStatus.STATUS_SUCCEEDED: 'SUCCEEDED', GoalStatus.STATUS_ABORTED: 'ABORTED',
                GoalStatus.STATUS_CANCELED: 'CANCELED', GoalStatus.STATUS_UNKNOWN: 'UNKNOWN'}


@dataclass
class ActionAnswer:
    """
    How one goal ended, as the client saw it.

    :param result: the action's result; None when none arrived.
    :param status: the goal's final ``action_msgs/GoalStatus`` status.
    :param execute: the goal's ``execute`` flag.
    :param canceled: why this client canceled the goal ('' when it did not), e.g.
        ``interrupted (Ctrl-C)``.
    :param error: what went wrong when no result arrived.
    """

    result: Any
    status: int
    execute: bool
    canceled: str = ''
    error: str = ''


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def outcome_name(answer: ActionAnswer) -> tuple[str, str]:
    """
    Return the outcome's name and reason, as the client reports them.

    The name is the result's (else the name of its code, else ``UNKNOWN``); with ``execute``, a
    ``SUCCEEDED`` whose result does not say ``executed`` becomes ``CONTROL_FAILED``.
    """
    if answer.result is None:
        return 'UNKNOWN', answer.error or 'no result received'
    outcome = answer.result.outcome
    name = outcome.name or OUTCOME_NAMES.get(outcome.code, 'UNKNOWN')
    reason = outcome.reason
    if name == 'SUCCEEDED' and answer.execute and not answer.result.executed:
        return 'CONTROL_FAILED', ('the planner reported success but not that the arm reached '
                                  "the trajectory's last point (executed is false)")
    return name, reason


def exit_status(name: str) -> int:
    """Map an outcome's name to the exit status (:func:`trajga_ros.io.exit_codes.exit_code`)."""
    if name in Outcome.__members__:
        return exit_code(Outcome[name])
    return EXIT_NO_PATH  # an outcome this client does not know is no path


def _trajectory(msg: Any) -> list[dict[str, Any]]:
    return [{'t': conversions.seconds_from_duration(point.time_from_start),
             'positions': list(point.positions), 'velocities': list(point.velocities),
             'accelerations': list(point.accelerations)} for point in msg.points]


def answer_json(answer: ActionAnswer) -> dict[str, Any]:
    """
    Describe an answer as JSON-ready data (rad, m, s); the ``--json`` object.

    Keys: ``service`` (``plan_trajectory``), ``execute``, ``outcome`` (lower case, as
    ``trajga plan``'s), ``name`` and ``code`` (PlanOutcome's), ``success``, ``reason``,
    ``status`` (the goal's final state), ``request_id``, ``cost`` (rad) and ``cost_deg`` (None
    when unknown), ``plan_time_s``, ``generations``, ``executed``, ``replans``,
    ``canceled_by_client`` ('' or why), ``joint_names``, ``trajectory`` (list of ``t``,
    ``positions``, ``velocities``, ``accelerations``), ``trajectory_duration_s`` and ``path``
    (the end-effector path: a list of [x, y] for the planar arm, of [x, y, z] when a pose of
    it leaves the plane z = 0, as a serial arm's does).
    """
    name, reason = outcome_name(answer)
    result = answer.result
    if result is None:
        result = PlanTrajectory.Result()
    cost = _finite(result.cost) if result.cost > 0.0 else None
    trajectory = _trajectory(result.trajectory)
    return {
        'service': 'plan_trajectory',
        'execute': answer.execute,
        'outcome': Outcome[name].value if name in Outcome.__members__ else name.lower(),
        'name': name,
        'code': int(result.outcome.code) if answer.result is not None else 0,
        'success': name == 'SUCCEEDED',
        'reason': reason,
        'status': STATUS_NAMES.get(answer.status, str(answer.status)),
        'request_id': int(result.request_id) if answer.result is not None else None,
        'cost': cost,
        'cost_deg': math.degrees(cost) if cost is not None else None,
        'plan_time_s': _finite(result.planning_time),
        'generations': int(result.generations),
        'executed': bool(result.executed),
        'replans': int(result.replans),
        'canceled_by_client': answer.canceled,
        'joint_names': list(result.trajectory.joint_names),
        'trajectory': trajectory,
        'trajectory_duration_s': trajectory[-1]['t'] if trajectory else None,
        'path': path_points(result.path),
    }


def path_points(msg: Any) -> list[list[float]]:
    """
    Read a ``nav_msgs/Path``'s positions (m): ``[x, y]``, or ``[x, y, z]`` off the plane z = 0.

    :raises ValueError: when a pose has a non-finite field (as
        :func:`trajga_ros.ros.messages.conversions.path_to_points`).
    """
    planar = conversions.path_to_points(msg)
    heights = [float(pose.pose.position.z) for pose in msg.poses]
    if not any(heights):
        return planar.tolist()
    return [[float(x), float(y), z] for (x, y), z in zip(planar, heights)]


def format_answer(data: dict[str, Any]) -> str:
    """Describe :func:`answer_json`'s data in a few lines (angles in degrees)."""
    request = f' [request {data["request_id"]}]' if data['request_id'] is not None else ''
    head = f'{data["name"]}: {data["reason"]}' if data['reason'] else data['name']
    lines = [head + request]
    if data['cost'] is not None:
        figures = f'T = {data["cost_deg"]:.2f} deg ({data["cost"]:.4f} rad)'
    else:
        figures = 'no path'
    if data['plan_time_s'] is not None:
        figures += f', planning {data["plan_time_s"]:.3f} s'
    lines.append(f'  {figures}, {data["generations"]} generations')
    if data['replans']:
        lines.append(f'  replans: {data["replans"]} (the arm was stopped and replanned while it '
                     f'moved; the figures are those of the last plan)')
    duration = data['trajectory_duration_s']
    if data['executed']:
        lines.append(f'  executed: yes, the arm reached the last point of the {duration:.2f} s '
                     f'trajectory' if duration is not None else '  executed: yes')
    elif not data['execute']:
        sent = f'a {duration:.2f} s trajectory of {len(data["trajectory"])} points, ' \
            if duration is not None else ''
        lines.append(f'  executed: no (plan only: {sent}nothing sent to the arm)')
    else:
        lines.append('  executed: no')
    if data['canceled_by_client']:
        lines.append(f'  canceled by this client: {data["canceled_by_client"]}')
    return '\n'.join(lines)


def describe_feedback(feedback: Any) -> str:
    """
    Describe one feedback message in one line.

    :param feedback: a ``PlanTrajectory.Feedback``.
    :return: e.g. ``PLANNING  generation 37/500  best T 110.23 deg  0.41 s`` or
        ``EXECUTING  progress 45%  3.20 s``.
    """
    state = feedback.state or '?'
    elapsed = f'{feedback.elapsed:.2f} s'
    if state == 'EXECUTING':
        return f'{state}  progress {100.0 * feedback.progress:.0f}%  {elapsed}'
    best = (f'best T {math.degrees(feedback.best_cost):.2f} deg'
            if feedback.feasible and math.isfinite(feedback.best_cost)
            else 'no feasible path yet')
    return f'{state}  generation {feedback.generation}/{feedback.max_generations}  {best}  ' \
        f'{elapsed}'


class FeedbackLine:
    """
    One line on a terminal, rewritten with each feedback; nothing at all when disabled.

    :param stream: where to write (stdout).
    :param enabled: False when the stream is not a terminal or the output is JSON.
    """

    def __init__(self, stream: TextIO, enabled: bool) -> None:
        self.stream = stream
        self.enabled = enabled
        self.shown = False

    def show(self, feedback: Any) -> None:
        """Replace the line with the description of ``feedback`` (cut to the terminal width)."""
        if not self.enabled:
            return
        width = shutil.get_terminal_size((80, 24)).columns - 1
        self.stream.write('\r' + describe_feedback(feedback)[:max(width, 10)] + '\x1b[K')
        self.stream.flush()
        self.shown = True

    def clear(self) -> None:
        """Erase the line, so that what follows starts on a clean one."""
        if self.shown:
            self.stream.write('\r\x1b[K')
            self.stream.flush()
            self.shown = False
