"""
What ``trajga demo --robot ROBOT`` starts for a serial arm: files and parameters, without ROS.

For a chain scenario (:class:`~trajga_ros.io.chain_scenario.ChainScenario`, by default a
MotionBenchMaker scene of the robot, :data:`DEMO_SCENARIOS`):

- :func:`urdf_text`: the URDF with every relative mesh name made absolute (``file://``): a URDF
  on ``robot_description`` has no directory to be relative to;
- :func:`fake_arm_values`: the fake arm's parameters: that URDF, the planned and the held joints
  at the scenario's start (rad, m for prismatic joints);
- :func:`planner_overrides`: the planner's ``-p`` values: the scenario's frame, tip and joints,
  and its clearance plus :data:`CLEARANCE_MARGIN`, so that the executed motion, sampled on
  ``joint_states`` and read as straight segments by the checker, keeps the scenario's;
- :func:`record`: the executed ``joint_states`` as the JSON ``python -m
  benchmarks.chain_check_cli SCENARIO RECORD.json`` checks (``joint_names``, ``joint_path``).
"""

from __future__ import annotations

from pathlib import Path
import re
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from trajga_ros.io.chain_scenario import ChainScenario
from trajga_ros.io.paths import config_path

#: The robots of the demo and their default scenario (MotionBenchMaker's box scene).
DEMO_SCENARIOS = {'panda': ('scenarios', 'arms', 'panda', 'box', '0001.yaml'),
                  'ur5': ('scenarios', 'arms', 'ur5', 'box', '0001.yaml')}
#: Metres the planner keeps beyond the scenario's clearance (the checker keeps the latter).
CLEARANCE_MARGIN = 0.005
#: Seconds the planner may search (the demo's budget; the node's default is shorter).
PLANNING_TIME = 10.0

_MESH = re.compile(r'filename="(?!/|file://|package://)([^"]+)"')


def default_scenario(robot: str) -> Path:
    """
    Return the default scenario file of a demo robot.

    :raises ValueError: for a robot that has none.
    """
    if robot not in DEMO_SCENARIOS:
        raise ValueError(f'no demo scenario for robot {robot!r} (known: '
                         f'{", ".join(sorted(DEMO_SCENARIOS))})')
    return config_path(*DEMO_SCENARIOS[robot])


def urdf_text(path: str | Path) -> str:
    """Read a URDF file; its relative mesh names become ``file://`` absolute paths."""
    path = Path(path)
    directory = path.resolve().parent
    return _MESH.sub(lambda m: f'filename="file://{(directory / m.group(1)).resolve()}"',
                     path.read_text(encoding='utf-8'))


def planned_joints(scenario: ChainScenario) -> tuple[str, ...]:
    """
    Return the scenario's planned joints by name.

    :raises ValueError: when the scenario leaves them to the chain (the demo names them).
    """
    if scenario.robot.joints is None:
        raise ValueError(f'scenario {scenario.name}: the demo needs robot.joints (the planned '
                         f'joints, in order)')
    return tuple(scenario.robot.joints)


def fake_arm_values(scenario: ChainScenario, time_scale: float) -> dict[str, Any]:
    """Return the fake arm's parameters: the URDF, the planned and held joints at the start."""
    names = planned_joints(scenario) + tuple(scenario.robot.fixed_joints)
    start = [float(v) for v in scenario.start] + [float(v) for v in
                                                   scenario.robot.fixed_joints.values()]
    return {'robot_description': urdf_text(scenario.robot.urdf), 'joint_names': list(names),
            'initial_positions': start, 'time_scale': float(time_scale)}


def planner_overrides(scenario: ChainScenario, seed: int | None = None) -> list[str]:
    """Return the planner's ``-p name:=value`` arguments for the scenario's arm."""
    values = [f'frame_id:={scenario.robot.base_link}', f'tip_link:={scenario.robot.tip_link}',
              f'planning_joints:=[{", ".join(planned_joints(scenario))}]',
              f'clearance:={scenario.clearance + CLEARANCE_MARGIN!r}',
              f'max_planning_time:={PLANNING_TIME!r}']
    if seed is not None:
        values.append(f'seed:={int(seed)}')
    return [word for value in values for word in ('-p', value)]


def record(scenario: ChainScenario, source: str, joint_names: list[str],
           states: list[tuple[list[str], ArrayLike]]) -> dict[str, Any]:
    """
    Describe an execution for the independent checker: the planned joints' columns of it.

    :param source: the scenario file.
    :param joint_names: the trajectory's joints (the planned ones).
    :param states: ``(names, positions)`` of every executed ``joint_states`` sample, in order.
    :raises ValueError: when a sample lacks one of ``joint_names``.
    """
    path = []
    for names, positions in states:
        where = {name: i for i, name in enumerate(names)}
        missing = [name for name in joint_names if name not in where]
        if missing:
            raise ValueError(f'a joint_states sample lacks {missing}')
        values = np.asarray(positions, dtype=float)
        path.append([float(values[where[name]]) for name in joint_names])
    return {'scenario': source, 'name': scenario.name, 'joint_names': list(joint_names),
            'joint_path': path}
