"""Tests of trajga_ros.ros.client.action_report: the words of ``trajga request``'s action mode."""

from __future__ import annotations

import io
import json
import math

from action_msgs.msg import GoalStatus
import pytest
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import PlanOutcome
from trajga_ros.ros.client.action_report import (
    ActionAnswer,
    answer_json,
    describe_feedback,
    exit_status,
    FeedbackLine,
    format_answer,
    outcome_name,
    OUTCOME_NAMES,
)


def result(name: str, reason: str = '', executed: bool = False, cost: float = 0.0,
           with_name: bool = True) -> PlanTrajectory.Result:
    msg = PlanTrajectory.Result(cost=cost, planning_time=0.5, generations=12, request_id=9,
                                executed=executed)
    msg.outcome = PlanOutcome(code=getattr(PlanOutcome, name), name=name if with_name else '',
                              reason=reason)
    return msg


def test_every_outcome_constant_has_its_name() -> None:
    assert OUTCOME_NAMES[PlanOutcome.CANCELED] == 'CANCELED'
    assert OUTCOME_NAMES[PlanOutcome.CONTROL_FAILED] == 'CONTROL_FAILED'
    assert OUTCOME_NAMES[1] == 'SUCCEEDED' and len(OUTCOME_NAMES) == 13


@pytest.mark.parametrize('name, status', [
    ('SUCCEEDED', 0), ('NO_VALID_PATH', 1), ('TIMED_OUT', 1), ('PREEMPTED', 1),
    ('CANCELED', 1), ('CONTROL_FAILED', 1), ('GOAL_IN_COLLISION', 2), ('INVALID_INPUT', 2),
    ('INTERNAL_ERROR', 3), ('UNKNOWN', 1), ('SOMETHING_NEW', 1)])
def test_exit_status_follows_the_outcome(name: str, status: int) -> None:
    assert exit_status(name) == status


def test_a_missing_name_is_read_from_the_code() -> None:
    answer = ActionAnswer(result('NO_VALID_PATH', 'blocked', with_name=False),
                          GoalStatus.STATUS_ABORTED, execute=False)
    assert outcome_name(answer) == ('NO_VALID_PATH', 'blocked')


def test_execute_without_executed_is_control_failed() -> None:
    told = ActionAnswer(result('SUCCEEDED', cost=1.9), GoalStatus.STATUS_SUCCEEDED, execute=True)
    name, reason = outcome_name(told)
    assert name == 'CONTROL_FAILED' and 'executed is false' in reason
    assert not answer_json(told)['success']
    plan_only = ActionAnswer(result('SUCCEEDED', cost=1.9), GoalStatus.STATUS_SUCCEEDED,
                             execute=False)
    assert outcome_name(plan_only) == ('SUCCEEDED', '') and answer_json(plan_only)['success']


def test_no_result_is_reported_as_unknown_with_the_error() -> None:
    answer = ActionAnswer(None, GoalStatus.STATUS_UNKNOWN, execute=True,
                          canceled='interrupted (Ctrl-C)', error='the result did not arrive')
    data = answer_json(answer)
    json.dumps(data, allow_nan=False)
    assert data['name'] == 'UNKNOWN' and data['reason'] == 'the result did not arrive'
    assert data['request_id'] is None and data['code'] == 0 and data['status'] == 'UNKNOWN'
    assert data['canceled_by_client'] == 'interrupted (Ctrl-C)' and not data['success']
    assert format_answer(data).splitlines()[0] == 'UNKNOWN: the result did not arrive'


def test_infinite_or_missing_costs_are_null_in_json() -> None:
    for cost in (math.inf, 0.0, math.nan):
        data = answer_json(ActionAnswer(result('TIMED_OUT', 'budget', cost=cost),
                                        GoalStatus.STATUS_ABORTED, execute=False))
        assert data['cost'] is None and data['cost_deg'] is None
        json.dumps(data, allow_nan=False)
        assert format_answer(data).splitlines()[1] == '  no path, planning 0.500 s, 12 generations'


def test_a_canceled_result_says_who_canceled() -> None:
    data = answer_json(ActionAnswer(result('CANCELED', 'canceled by the client'),
                                    GoalStatus.STATUS_CANCELED, execute=True,
                                    canceled='interrupted (Ctrl-C)'))
    assert data['outcome'] == 'canceled' and data['status'] == 'CANCELED'
    assert format_answer(data).splitlines() == [
        'CANCELED: canceled by the client [request 9]',
        '  no path, planning 0.500 s, 12 generations',
        '  executed: no',
        '  canceled by this client: interrupted (Ctrl-C)']


def test_replans_are_reported() -> None:
    executed = result('SUCCEEDED', executed=True, cost=1.9)
    executed.replans = 2
    data = answer_json(ActionAnswer(executed, GoalStatus.STATUS_SUCCEEDED, execute=True))
    assert data['replans'] == 2
    assert format_answer(data).splitlines()[2] == (
        '  replans: 2 (the arm was stopped and replanned while it moved; the figures are '
        'those of the last plan)')
    data = answer_json(ActionAnswer(result('SUCCEEDED', executed=True, cost=1.9),
                                    GoalStatus.STATUS_SUCCEEDED, execute=True))
    assert data['replans'] == 0 and 'replans' not in format_answer(data)


def feedback(**fields: object) -> PlanTrajectory.Feedback:
    values = {'state': 'PLANNING', 'generation': 37, 'max_generations': 500,
              'best_cost': math.inf, 'feasible': False, 'elapsed': 0.414, 'progress': 0.0}
    values.update(fields)
    return PlanTrajectory.Feedback(**values)


def test_feedback_lines() -> None:
    assert describe_feedback(feedback()) == \
        'PLANNING  generation 37/500  no feasible path yet  0.41 s'
    assert describe_feedback(feedback(best_cost=1.9, feasible=True)) == \
        f'PLANNING  generation 37/500  best T {math.degrees(1.9):.2f} deg  0.41 s'
    assert describe_feedback(feedback(state='EXECUTING', progress=0.456, elapsed=3.2)) == \
        'EXECUTING  progress 46%  3.20 s'
    assert describe_feedback(feedback(state='REPLANNING', best_cost=2.0, feasible=True)
                             ).startswith('REPLANNING  generation 37/500  best T 114.59 deg')


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_feedback_line_is_rewritten_in_place_and_erased() -> None:
    stream = Terminal()
    line = FeedbackLine(stream, enabled=True)
    line.show(feedback(generation=1))
    line.show(feedback(state='EXECUTING', progress=1.0))
    line.clear()
    line.clear()  # a second clear writes nothing
    assert stream.getvalue() == ('\rPLANNING  generation 1/500  no feasible path yet  0.41 s'
                                 '\x1b[K\rEXECUTING  progress 100%  0.41 s\x1b[K\r\x1b[K')
    quiet = io.StringIO()
    off = FeedbackLine(quiet, enabled=False)
    off.show(feedback())
    off.clear()
    assert quiet.getvalue() == ''
