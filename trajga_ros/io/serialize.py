"""
The one result serializer: a plan as JSON, as text for people, as the fields of a ROS status.

Every entry point that reports a :class:`trajga_ros.planning.PlanResult` goes through here, so
a plan reads the same from ``trajga plan``, ``trajga plot``, the planner node's ``plan_status``
and its log. Angles are in radians unless a key or a text says degrees; lengths in metres,
times in seconds. No ROS imports: the ROS layer wraps :func:`status_fields` in ``KeyValue``
messages itself.

API:

- :func:`plan_json` ``(result, *, scenario, preset) -> dict``: the object ``trajga plan --json``
  prints (the keys ``docs/cli.md`` lists, see the function); JSON-ready, finite floats
  only (inf and NaN become ``None``).
- :func:`summary_line` ``(result) -> str``: one line, outcome by name:
  ``SUCCEEDED: cost 108.89 deg (1.9004 rad), 0.048 s, 48 generations, trajectory of 161
  points over 5.21 s`` (then ``; <note>`` when there is a note), or ``NO_VALID_PATH: <reason>``.
- :func:`status_fields` ``(result) -> dict[str, str]``: the key/value pairs of a status,
  plain strings in a fixed order: ``outcome`` (the name, e.g. ``SUCCEEDED``), ``reason``,
  ``note``, ``cost_rad``, ``cost_deg`` (``inf`` when there is no path), ``plan_time_s``,
  ``generations``, ``evaluations``, ``seed`` (``''`` when unknown), ``trajectory_points``,
  ``trajectory_duration_s``.
- :func:`plan_report` ``(result, *, scenario, preset) -> str``: the few lines ``trajga plan``
  prints; the first is :func:`outcome_line`.
- :func:`outcome_line` ``(result, *, scenario, preset) -> str``:
  ``<scenario>: <outcome value> (preset <preset>, seed <seed>)``.
- :func:`cost_text` ``(result) -> str``: ``T = 108.89 deg`` for a success, else the reason.
- :func:`finite_or_none` ``(value) -> float | None``: a float for JSON.
"""

from __future__ import annotations

import math
from typing import Any

from trajga_ros.planning import PlanResult


def finite_or_none(value: float) -> float | None:
    """
    Convert a number for JSON, which has no inf or NaN.

    :param value: any real number.
    :return: ``float(value)``, or None when it is not finite.
    """
    return float(value) if math.isfinite(value) else None


def plan_json(result: PlanResult, *, scenario: str, preset: str) -> dict[str, Any]:
    """
    Convert a plan to the JSON object of ``trajga plan --json`` (rad, m, s; docs/cli.md).

    Keys: ``scenario``, ``preset``, ``outcome`` (its value, e.g. ``succeeded``), ``feasible``,
    ``reason`` (empty on success), ``note``, ``cost`` (T, rad), ``cost_deg``, ``joint_path``
    (``[[theta1, theta2], ...]``, rad, start to target), ``ee_path`` (``[[x, y], ...]``, m),
    ``interior_points`` (m), ``trajectory`` (``[{t, positions, velocities, accelerations}]``),
    ``duration_s``, ``generations``, ``evaluations``, ``unique_evaluations``, ``stop_reason``,
    ``plan_time_s``, ``timing_time_s``, ``seed``, ``best_history`` (best T per generation,
    rad, None before any feasible one), ``proven_infeasible`` (true when ``no_valid_path`` is a
    proof that no collision-free path exists, not only that none was found) and
    ``path_source`` (what produced the path: ``ga``, ``seeded_ga``, ``straight_joint_motion``,
    ``joint_space_grid``, ``trivial``, or ``''`` without a path).

    :param result: the plan.
    :param scenario: the name of the scenario planned.
    :param preset: the GA preset used.
    :return: JSON-ready data with finite floats only (inf and NaN become None).
    """
    trajectory = result.trajectory
    points = [] if trajectory is None else [
        {'t': float(t), 'positions': q.tolist(), 'velocities': qd.tolist(),
         'accelerations': qdd.tolist()}
        for t, q, qd, qdd in zip(trajectory.t, trajectory.q, trajectory.qd, trajectory.qdd)]
    return {
        'scenario': scenario,
        'preset': preset,
        'outcome': result.outcome.value,
        'feasible': result.feasible,
        'reason': result.reason,
        'note': result.note,
        'cost': finite_or_none(result.cost),
        'cost_deg': finite_or_none(result.cost_deg),
        'joint_path': result.joint_path.tolist(),
        'ee_path': result.ee_path.tolist(),
        'interior_points': result.interior_points.tolist(),
        'trajectory': points,
        'duration_s': None if trajectory is None else trajectory.duration,
        'generations': result.generations,
        'evaluations': result.evaluations,
        'unique_evaluations': result.unique_evaluations,
        'stop_reason': result.stop_reason,
        'plan_time_s': result.plan_time_s,
        'timing_time_s': result.timing_time_s,
        'seed': result.seed,
        'best_history': [finite_or_none(cost) for cost in result.best_history],
        'proven_infeasible': result.proven_infeasible,
        'path_source': result.path_source,
    }


def cost_text(result: PlanResult) -> str:
    """
    Give a plan's cost in degrees, or why there is none.

    :return: ``T = 108.89 deg`` for a success, else the reason of the failure.
    """
    return f'T = {result.cost_deg:.2f} deg' if result.feasible else result.reason


def summary_line(result: PlanResult) -> str:
    """
    Describe a plan in one line: the figures of a success, or the reason of a failure.

    :return: e.g. ``SUCCEEDED: cost 108.89 deg (1.9004 rad), 0.048 s, 48 generations,
        trajectory of 161 points over 5.21 s`` or ``NO_VALID_PATH: no collision-free path
        found in ...``.
    """
    name = result.outcome.name
    if not result.feasible:
        return f'{name}: {result.reason}' if result.reason else name
    text = (f'{name}: cost {result.cost_deg:.2f} deg ({result.cost:.4f} rad), '
            f'{result.plan_time_s:.3f} s, {result.generations} generations')
    if result.trajectory is not None:
        text += (f', trajectory of {len(result.trajectory.t)} points over '
                 f'{result.trajectory.duration:.2f} s')
    if result.note:
        text += f'; {result.note}'
    return ' '.join(text.splitlines())


def status_fields(result: PlanResult) -> dict[str, str]:
    """
    List the key/value fields a status message carries about a plan (all plain strings).

    :return: ``outcome`` (name), ``reason``, ``note``, ``cost_rad``, ``cost_deg``,
        ``plan_time_s``, ``generations``, ``evaluations``, ``seed``, ``trajectory_points``,
        ``trajectory_duration_s``, in this order; costs print ``inf`` when there is no path.
    """
    trajectory = result.trajectory
    return {
        'outcome': result.outcome.name,
        'reason': result.reason,
        'note': result.note,
        'cost_rad': f'{result.cost:.6f}',
        'cost_deg': f'{result.cost_deg:.4f}',
        'plan_time_s': f'{result.plan_time_s:.4f}',
        'generations': str(result.generations),
        'evaluations': str(result.evaluations),
        'seed': '' if result.seed is None else str(result.seed),
        'trajectory_points': '0' if trajectory is None else str(len(trajectory.t)),
        'trajectory_duration_s': '0' if trajectory is None else f'{trajectory.duration:.4f}',
    }


def outcome_line(result: PlanResult, *, scenario: str, preset: str) -> str:
    """
    Head a report: ``<scenario>: <outcome value> (preset <preset>, seed <seed>)``.

    :param scenario: the name of the scenario planned.
    :param preset: the GA preset used.
    """
    return f'{scenario}: {result.outcome.value} (preset {preset}, seed {result.seed})'


def plan_report(result: PlanResult, *, scenario: str, preset: str) -> str:
    """
    Describe a plan in the few lines ``trajga plan`` prints (angles in degrees).

    :param result: the plan.
    :param scenario: the name of the scenario planned.
    :param preset: the GA preset used.
    :return: :func:`outcome_line`, then T, the reason or note, the interior points, the search
        and the trajectory, one per line.
    """
    lines = [outcome_line(result, scenario=scenario, preset=preset)]
    if result.feasible:
        lines.append(f'  {cost_text(result)} ({result.cost:.4f} rad)')
    for remark in (result.reason, result.note):
        if remark:
            lines.append(f'  {remark}')
    points = ', '.join(f'({x:.3f}, {y:.3f})' for x, y in result.interior_points)
    which = '' if result.feasible else ' of the best (colliding) candidate'
    lines.append(f'  interior points{which} (m): {points or "none"}')
    lines.append(f'  plan time {result.plan_time_s:.3f} s: {result.generations} generations, '
                 f'{result.evaluations} evaluations ({result.unique_evaluations} unique), '
                 f'stopped by {result.stop_reason or "-"}')
    if result.trajectory is not None:
        lines.append(f'  trajectory: {len(result.trajectory.t)} points, '
                     f'{result.trajectory.duration:.2f} s')
    return '\n'.join(lines)
