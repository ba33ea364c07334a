"""Tests of trajga_ros.io.serialize: a plan as JSON, as one line, as status fields."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.ga import GAResult
from trajga_ros.io import serialize
from trajga_ros.planning import PlanResult

#: A joint path of three waypoints (rad) and its end-effector path (m, not consistent: the
#: serializer copies, it does not compute).
Q = np.array([[0.1, 0.7], [0.9, 0.8], [2.6, 0.9]])
XY = np.array([[1.7, 0.8], [0.5, 1.5], [-1.8, 0.2]])


def success(**changes: object) -> PlanResult:
    """Build a successful plan by hand: T = 2 rad, 7 generations, seed 3."""
    ga = GAResult(best_history=[math.inf, 2.5, 2.0], generations=7, evaluations=70,
                  unique_evaluations=50, stop_reason='generations')
    result = PlanResult(Outcome.SUCCEEDED, cost=2.0, joint_path=Q, ee_path=XY,
                        interior_points=XY[1:2], trajectory=time_parameterise(Q, 1.0, 2.0),
                        plan_time_s=0.25, timing_time_s=0.01, seed=3, ga=ga)
    for name, value in changes.items():
        setattr(result, name, value)
    return result


def failure() -> PlanResult:
    ga = GAResult(best_history=[math.inf] * 5, generations=5, evaluations=50,
                  unique_evaluations=40, stop_reason='generations')
    return PlanResult(Outcome.NO_VALID_PATH, reason='no collision-free path found in 5 '
                      'generations', interior_points=XY[1:2], plan_time_s=0.5, seed=9, ga=ga)


def test_plan_json_of_a_success_is_strict_json_in_si_units() -> None:
    data = serialize.plan_json(success(), scenario='case', preset='paper')
    text = json.dumps(data, allow_nan=False)  # raises on inf or NaN
    assert json.loads(text) == data
    assert (data['scenario'], data['preset'], data['outcome'], data['feasible']) == \
        ('case', 'paper', 'succeeded', True)
    assert data['cost'] == 2.0 and data['cost_deg'] == pytest.approx(math.degrees(2.0))
    assert data['joint_path'] == Q.tolist() and data['ee_path'] == XY.tolist()
    assert data['interior_points'] == [XY[1].tolist()]
    assert [point['positions'] for point in data['trajectory']] == Q.tolist()
    assert data['trajectory'][0]['t'] == 0.0
    assert data['duration_s'] == pytest.approx(data['trajectory'][-1]['t'])
    assert data['best_history'] == [None, 2.5, 2.0]
    assert (data['generations'], data['evaluations'], data['unique_evaluations'],
            data['seed']) == (7, 70, 50, 3)


def test_plan_json_of_a_failure_has_nulls_and_empty_paths() -> None:
    data = serialize.plan_json(failure(), scenario='case', preset='default')
    json.dumps(data, allow_nan=False)
    assert data['feasible'] is False and data['outcome'] == 'no_valid_path'
    assert data['reason'].startswith('no collision-free path')
    assert data['cost'] is None and data['cost_deg'] is None and data['duration_s'] is None
    assert data['joint_path'] == [] and data['trajectory'] == []
    assert data['proven_infeasible'] is False and data['path_source'] == ''


def test_plan_json_says_whether_no_path_is_proven_and_where_a_path_came_from() -> None:
    proven = failure()
    proven.proven_infeasible = True
    assert serialize.plan_json(proven, scenario='c', preset='p')['proven_infeasible'] is True
    data = serialize.plan_json(success(path_source='joint_space_grid'), scenario='c', preset='p')
    assert (data['path_source'], data['proven_infeasible']) == ('joint_space_grid', False)


def test_summary_line_of_a_success_gives_cost_time_and_generations() -> None:
    line = serialize.summary_line(success(note='stopped early'))
    assert line.startswith(f'SUCCEEDED: cost {math.degrees(2.0):.2f} deg (2.0000 rad), '
                           f'0.250 s, 7 generations, trajectory of 3 points over ')
    assert line.endswith('; stopped early')
    assert '\n' not in line


def test_summary_line_of_a_failure_is_its_reason() -> None:
    assert serialize.summary_line(failure()) == \
        'NO_VALID_PATH: no collision-free path found in 5 generations'
    assert serialize.summary_line(PlanResult(Outcome.PREEMPTED)) == 'PREEMPTED'


def test_status_fields_are_strings_in_a_fixed_order() -> None:
    fields = serialize.status_fields(success())
    assert list(fields) == ['outcome', 'reason', 'note', 'cost_rad', 'cost_deg', 'plan_time_s',
                            'generations', 'evaluations', 'seed', 'trajectory_points',
                            'trajectory_duration_s']
    assert all(isinstance(value, str) for value in fields.values())
    assert fields['outcome'] == 'SUCCEEDED' and fields['reason'] == ''
    assert float(fields['cost_rad']) == 2.0
    assert float(fields['cost_deg']) == pytest.approx(math.degrees(2.0), abs=1e-4)
    assert (fields['generations'], fields['seed'], fields['trajectory_points']) == ('7', '3', '3')
    failed = serialize.status_fields(failure())
    assert failed['outcome'] == 'NO_VALID_PATH' and failed['reason'].startswith('no collision')
    assert math.isinf(float(failed['cost_deg'])) and failed['trajectory_points'] == '0'
    assert serialize.status_fields(PlanResult(Outcome.INVALID_INPUT))['seed'] == ''


def test_plan_report_lines() -> None:
    lines = serialize.plan_report(success(), scenario='case', preset='paper').splitlines()
    assert lines[0] == 'case: succeeded (preset paper, seed 3)'
    assert lines[1] == f'  T = {math.degrees(2.0):.2f} deg (2.0000 rad)'
    assert lines[2] == '  interior points (m): (0.500, 1.500)'
    assert lines[3] == ('  plan time 0.250 s: 7 generations, 70 evaluations (50 unique), '
                        'stopped by generations')
    assert lines[4].startswith('  trajectory: 3 points, ')
    failed = serialize.plan_report(failure(), scenario='case', preset='default').splitlines()
    assert failed[0] == 'case: no_valid_path (preset default, seed 9)'
    assert failed[1] == '  no collision-free path found in 5 generations'
    assert 'of the best (colliding) candidate' in failed[2]
    assert len(failed) == 4  # no trajectory line


def test_cost_text_and_finite_or_none() -> None:
    assert serialize.cost_text(success()) == f'T = {math.degrees(2.0):.2f} deg'
    assert serialize.cost_text(failure()) == failure().reason
    assert serialize.finite_or_none(1) == 1.0
    assert serialize.finite_or_none(math.inf) is None
    assert serialize.finite_or_none(math.nan) is None
