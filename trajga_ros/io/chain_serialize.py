"""
A chain's plan as JSON and as text (``trajga plan CHAIN.yaml``; docs/cli.md, "Serial arms").

The JSON object is the two-link arm's (:func:`trajga_ros.io.serialize.plan_json`: ``feasible``,
``reason``, ``cost``, ``cost_deg``, ``joint_path``, ``ee_path``, ``interior_points``,
``trajectory``, ``generations``, ``evaluations``, ``plan_time_s``, ``seed``, ...) with n-vectors
for the joints (rad, or m for a prismatic joint), 3-D ``ee_path`` points of ``tip_link`` (m) in
``base_link``, joint-space ``interior_points`` (the Hermite path's knots), and in addition
``joint_names`` (the planned joints, in the order of every vector), ``outcome_name`` (e.g.
``SUCCEEDED``), ``robot``, ``base_link``, ``tip_link`` and ``weights``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from trajga_ros.io.serialize import cost_text, outcome_line, plan_json
from trajga_ros.planning import PlanResult


def chain_plan_json(result: PlanResult, *, scenario: str, preset: str,
                    joint_names: tuple[str, ...], robot: str, base_link: str, tip_link: str,
                    weights: np.ndarray) -> dict[str, Any]:
    """
    Convert a chain's plan to the JSON object of ``trajga plan --json`` (rad, m, s).

    :param result: the plan.
    :param scenario: the scenario's name.
    :param preset: the GA settings' name.
    :param joint_names: the planned joints.
    :param robot: the robot's name.
    :param base_link: the planning frame of ``ee_path`` and the scene.
    :param tip_link: the link ``ee_path`` follows.
    :param weights: ``w_i`` of ``T``.
    :return: JSON-ready data, finite floats only.
    """
    data = plan_json(result, scenario=scenario, preset=preset)
    data.update(outcome_name=result.outcome.name, joint_names=list(joint_names), robot=robot,
                base_link=base_link, tip_link=tip_link,
                weights=[float(w) for w in np.asarray(weights, dtype=float)])
    return data


def chain_plan_report(result: PlanResult, *, scenario: str, preset: str,
                      joint_names: tuple[str, ...]) -> str:
    """
    Describe a chain's plan in the few lines ``trajga plan`` prints (angles in degrees).

    :return: the outcome line, T, the reason or note, the path's ends and size, the search and
        the trajectory, one per line.
    """
    lines = [outcome_line(result, scenario=scenario, preset=preset)]
    if result.feasible:
        lines.append(f'  {cost_text(result)} ({result.cost:.4f} rad)')
    for remark in (result.reason, result.note):
        if remark:
            lines.append(f'  {remark}')
    if len(result.joint_path):
        path = result.joint_path
        travel = np.sum(np.abs(np.diff(path, axis=0)), axis=0)
        lines.append(f'  joint path: {len(path)} points via {result.path_source or "-"}; '
                     f'travel per joint (deg): ' + ', '.join(
                         f'{name} {math.degrees(v):.1f}' for name, v in zip(joint_names,
                                                                            travel)))
        tip = result.ee_path
        if len(tip):
            lines.append(f'  tip from ({", ".join(f"{v:.3f}" for v in tip[0])}) to '
                         f'({", ".join(f"{v:.3f}" for v in tip[-1])}) m')
    lines.append(f'  plan time {result.plan_time_s:.3f} s: {result.generations} generations, '
                 f'{result.evaluations} evaluations, stopped by {result.stop_reason or "-"}')
    if result.trajectory is not None:
        lines.append(f'  trajectory: {len(result.trajectory.t)} points, '
                     f'{result.trajectory.duration:.2f} s')
    return '\n'.join(lines)
