"""
Scenario files of serial chains from a URDF, validated strictly (docs/cli.md, "Serial arms").

::

    name: panda_box_0001                  # optional, default: the file name without .yaml
    robot:
      urdf: ../robots/panda/panda.urdf    # relative to the scenario file
      srdf: ../robots/panda/panda.srdf    # optional: disabled self-collision pairs
      base_link: panda_link0              # planning frame: obstacles are given in it
      tip_link: panda_hand
      joints: [panda_joint1, ...]         # optional: default every movable joint base -> tip
      fixed_joints: {panda_finger_joint1: 0.04}   # optional: held at these values (rad or m)
    start: {joints: [...]}                # rad or m, one per planned joint
    target: {joints: [...]}               # or {position: [x, y, z], orientation: [qx, qy, qz, qw]}
    obstacles:                            # optional; every kind optional
      points: [[x, y, z]]                 # or [x, y] (planar chains: z = 0)
      spheres: [{center: [x, y, z], radius: r}]
      boxes: [{center: [x, y, z], size: [sx, sy, sz], orientation: [qx, qy, qz, qw]}]
      cylinders: [{center: [x, y, z], radius: r, length: l, orientation: [...]}]  # axis local z
    clearance: 0.0                        # optional, m
    weights: [1, 1, 1, 1, 1, 1, 1]        # optional: T = sum_i w_i sum |dq_i|, w_i >= 0
    interior_points: 3                    # optional: k in 1..16
    timing: {max_joint_velocity: ..., max_joint_acceleration: ...}  # optional, as two-link
    ga: {}                                # optional GAConfig overrides

Errors are :class:`~trajga_ros.io.scenario.ScenarioError` naming the key path, as for the
two-link format; orientations are unit quaternions after normalisation (a zero one is refused).
:func:`load_any_scenario` reads either format: a file with a ``robot:`` key is a chain.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core import validate
from trajga_ros.ga import GAConfig
from trajga_ros.io.scenario import (
    _check_keys,
    _ga_overrides,
    read_scenario_data,
    Scenario,
    scenario_from_dict,
    ScenarioError,
)
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.protocol import PoseGoal

FloatArray = NDArray[np.float64]

_TOP_KEYS = ('name', 'robot', 'start', 'target', 'obstacles', 'clearance', 'weights',
             'interior_points', 'timing', 'ga')
_ROBOT_KEYS = ('urdf', 'srdf', 'base_link', 'tip_link', 'joints', 'fixed_joints')
_TARGET_KEYS = ('joints', 'position', 'orientation')
_OBSTACLE_KEYS = ('points', 'spheres', 'boxes', 'cylinders')
_TIMING_KEYS = ('max_joint_velocity', 'max_joint_acceleration')
_IDENTITY = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class ChainRobotSpec:
    """
    Where a chain comes from: its URDF (and SRDF), frames and planned joints.

    :param urdf: the URDF file (absolute).
    :param srdf: the SRDF file (absolute) or None.
    :param base_link: the planning frame.
    :param tip_link: the end effector.
    :param joints: the planned joints in order, or None for every movable joint on the chain.
    :param fixed_joints: other movable joints held at these values (rad or m).
    """

    urdf: Path
    srdf: Path | None
    base_link: str
    tip_link: str
    joints: tuple[str, ...] | None
    fixed_joints: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ChainScenario:
    """
    A validated chain scenario. Joint values in rad (m for prismatic joints), lengths in m.

    :param name: the scenario's name.
    :param robot: the chain's source.
    :param start: start joints ``(n,)``.
    :param target_joints: target joints ``(n,)``, or None for a pose target.
    :param target_pose: the tip's target in ``base_link``, or None for a joint target.
    :param obstacles: the scene in ``base_link``.
    :param clearance: distance (m) to keep.
    :param weights: ``w_i`` of ``T = sum_i w_i sum |dq_i|``, or None (all 1).
    :param interior_points: ``k``.
    :param max_velocity: per-joint velocity limits (rad/s or m/s) overriding the URDF's, or None.
    :param max_acceleration: per-joint acceleration limits (rad/s^2 or m/s^2), or None.
    :param ga_overrides: validated :class:`GAConfig` overrides.
    :param source: the file it was read from.
    """

    name: str
    robot: ChainRobotSpec
    start: FloatArray
    target_joints: FloatArray | None
    target_pose: PoseGoal | None
    obstacles: Obstacles
    clearance: float = 0.0
    weights: FloatArray | None = None
    interior_points: int = 3
    max_velocity: FloatArray | None = None
    max_acceleration: FloatArray | None = None
    ga_overrides: Mapping[str, Any] = field(default_factory=dict)
    source: str = '<dict>'

    def ga_config(self, base: GAConfig, **overrides: Any) -> GAConfig:
        """
        Combine GA settings: ``base``, then the scenario's ``ga:`` overrides, then ``overrides``.

        :raises ScenarioError: when the scenario's overrides do not combine with ``base``.
        """
        try:
            return base.with_overrides(**{**self.ga_overrides, **overrides})
        except validate.FieldError as exc:
            raise ScenarioError('ga', f'does not combine with the settings: {exc}',
                                self.source) from None


def load_any_scenario(path: str | Path) -> Scenario | ChainScenario:
    """
    Read a scenario file of either format: a mapping with a ``robot:`` key is a chain.

    :raises ScenarioError: as :func:`~trajga_ros.io.scenario.load_scenario` does.
    """
    path = Path(path)
    data = read_scenario_data(path)
    if isinstance(data, Mapping) and 'robot' in data:
        return chain_scenario_from_dict(data, source=str(path), default_name=path.stem,
                                        directory=path.parent)
    return scenario_from_dict(data, source=str(path), default_name=path.stem)


def chain_scenario_from_dict(data: Any, source: str = '<dict>', default_name: str = 'scenario',
                             directory: str | Path = '.') -> ChainScenario:
    """
    Validate a chain scenario given as plain data.

    :param directory: what relative ``robot.urdf`` and ``robot.srdf`` paths are relative to.
    :raises ScenarioError: naming the first bad key.
    """
    try:
        return _build(data, source, default_name, Path(directory))
    except validate.FieldError as exc:
        raise ScenarioError(exc.field, exc.problem, source) from None
    except ScenarioError as exc:
        if exc.source is not None:
            raise
        raise ScenarioError(exc.key, exc.problem, source) from None


def _build(data: Any, source: str, default_name: str, directory: Path) -> ChainScenario:
    _check_keys(data, '', _TOP_KEYS, ('robot', 'start', 'target'))
    robot = _robot(data['robot'], directory)
    n = None if robot.joints is None else len(robot.joints)
    _check_keys(data['start'], 'start', ('joints',), ('joints',))
    start = _joint_vector(data['start']['joints'], 'start.joints', n)
    n = len(start)
    target = data['target']
    _check_keys(target, 'target', _TARGET_KEYS, ())
    target_joints = target_pose = None
    if ('joints' in target) == ('position' in target):
        raise ScenarioError('target', 'needs exactly one of joints or position')
    if 'joints' in target:
        if 'orientation' in target:
            raise ScenarioError('target.orientation', 'goes with position, not joints')
        target_joints = _joint_vector(target['joints'], 'target.joints', n)
    else:
        orientation = (quaternion(target['orientation'], 'target.orientation')
                       if 'orientation' in target else None)
        target_pose = PoseGoal(position=_point(target['position'], 'target.position'),
                               orientation=orientation)
    weights = None
    if 'weights' in data:
        weights = validate.numbers(data['weights'], 'weights', n, low=0.0)
        if not np.any(weights > 0):
            raise ScenarioError('weights', f'needs at least one weight > 0, got {list(weights)}')
    timing = data.get('timing', {})
    _check_keys(timing, 'timing', _TIMING_KEYS, ())
    limits = {key: validate.per_joint(timing[key], f'timing.{key}', n)
              for key in _TIMING_KEYS if key in timing}
    return ChainScenario(
        name=validate.text(data.get('name', default_name), 'name'), robot=robot, start=start,
        target_joints=target_joints, target_pose=target_pose,
        obstacles=obstacles_from_dict(data.get('obstacles', {})),
        clearance=validate.non_negative(data.get('clearance', 0.0), 'clearance'),
        weights=weights,
        interior_points=validate.integer(data.get('interior_points', 3), 'interior_points',
                                         low=1, high=16),
        max_velocity=limits.get('max_joint_velocity'),
        max_acceleration=limits.get('max_joint_acceleration'),
        ga_overrides=_ga_overrides(data.get('ga', {})), source=source)


def _robot(data: Any, directory: Path) -> ChainRobotSpec:
    _check_keys(data, 'robot', _ROBOT_KEYS, ('urdf', 'base_link', 'tip_link'))
    files = {key: _file(data[key], f'robot.{key}', directory)
             for key in ('urdf', 'srdf') if key in data}
    joints = None
    if 'joints' in data:
        items = validate.sequence(data['joints'], 'robot.joints', what='a list of joint names')
        joints = tuple(validate.text(v, f'robot.joints[{i}]') for i, v in enumerate(items))
        if not joints:
            raise ScenarioError('robot.joints', 'needs at least one joint')
        if len(set(joints)) != len(joints):
            raise ScenarioError('robot.joints', f'names a joint twice: {list(joints)}')
    fixed = data.get('fixed_joints', {})
    if not isinstance(fixed, Mapping):
        raise ScenarioError('robot.fixed_joints', f'must be a mapping of joint names to values, '
                                                  f'got {validate.show(fixed)}')
    held = {validate.text(k, 'robot.fixed_joints'): validate.number(v, f'robot.fixed_joints.{k}')
            for k, v in fixed.items()}
    for name in held:
        if joints is not None and name in joints:
            raise ScenarioError(f'robot.fixed_joints.{name}', 'is also a planned joint')
    return ChainRobotSpec(urdf=files['urdf'], srdf=files.get('srdf'),
                          base_link=validate.text(data['base_link'], 'robot.base_link'),
                          tip_link=validate.text(data['tip_link'], 'robot.tip_link'),
                          joints=joints, fixed_joints=held)


def _file(value: Any, key: str, directory: Path) -> Path:
    path = Path(validate.text(value, key))
    path = (path if path.is_absolute() else directory / path).resolve()
    if not path.is_file():
        raise ScenarioError(key, f'no such file: {path}')
    return path


def _joint_vector(value: Any, key: str, n: int | None) -> FloatArray:
    if n is None:
        n = len(validate.sequence(value, key, what='a list of joint values'))
        if n == 0:
            raise ScenarioError(key, 'needs at least one joint value')
    return validate.numbers(value, key, n)


def _point(value: Any, key: str) -> FloatArray:
    """Read a 3-D point; a 2-D one (a planar chain's) gets ``z = 0``."""
    items = validate.sequence(value, key, what='[x, y, z] or [x, y] (m)')
    if len(items) not in (2, 3):
        raise ScenarioError(key, f'must be [x, y, z] or [x, y] (m), got {validate.show(value)}')
    return np.append(validate.numbers(items, key, len(items)), [0.0] * (3 - len(items)))


def quaternion(value: Any, key: str) -> FloatArray:
    """Read a quaternion ``[qx, qy, qz, qw]``, normalised to unit length; zero is refused."""
    q = validate.numbers(value, key, 4, what='[qx, qy, qz, qw] (a quaternion)')
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        raise ScenarioError(key, f'must not be zero, got {list(q)}')
    return q / norm


def rotation_matrix(q: FloatArray) -> FloatArray:
    """Return the rotation matrix of a unit quaternion ``(qx, qy, qz, qw)`` (Hamilton)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def obstacles_from_dict(data: Any, key: str = 'obstacles') -> Obstacles:
    """Validate the ``obstacles:`` mapping into :class:`Obstacles` (m)."""
    _check_keys(data, key, _OBSTACLE_KEYS, ())
    kinds = {kind: validate.sequence(data.get(kind, []), f'{key}.{kind}')
             for kind in _OBSTACLE_KEYS}
    spheres = [_solid(s, f'{key}.spheres[{i}]', ('center', 'radius'))
               for i, s in enumerate(kinds['spheres'])]
    boxes = [_solid(b, f'{key}.boxes[{i}]', ('center', 'size', 'orientation'))
             for i, b in enumerate(kinds['boxes'])]
    cylinders = [_solid(c, f'{key}.cylinders[{i}]', ('center', 'radius', 'length',
                                                      'orientation'))
                 for i, c in enumerate(kinds['cylinders'])]

    def rows(items: list[dict], name: str, width: int) -> FloatArray:
        return np.array([item[name] for item in items], dtype=float).reshape((-1,) + width)

    return Obstacles(
        points=np.array([_point(p, f'{key}.points[{i}]') for i, p in
                         enumerate(kinds['points'])]).reshape(-1, 3),
        sphere_centers=rows(spheres, 'center', (3,)), sphere_radii=rows(spheres, 'radius', ()),
        box_centers=rows(boxes, 'center', (3,)), box_half_sizes=rows(boxes, 'size', (3,)) / 2,
        box_rotations=rows(boxes, 'orientation', (3, 3)),
        cylinder_centers=rows(cylinders, 'center', (3,)),
        cylinder_radii=rows(cylinders, 'radius', ()),
        cylinder_half_lengths=rows(cylinders, 'length', ()) / 2,
        cylinder_rotations=rows(cylinders, 'orientation', (3, 3)))


def _solid(data: Any, key: str, known: tuple[str, ...]) -> dict[str, Any]:
    """One sphere, box or cylinder: its centre, sizes (> 0) and rotation matrix."""
    required = tuple(k for k in known if k != 'orientation')
    _check_keys(data, key, known, required)
    solid: dict[str, Any] = {'center': validate.numbers(data['center'], f'{key}.center', 3)}
    for name in ('radius', 'length'):
        if name in known:
            solid[name] = validate.number(data[name], f'{key}.{name}', low=0.0, open_low=True)
    if 'size' in known:
        solid['size'] = validate.numbers(data['size'], f'{key}.size', 3, low=0.0, open_low=True)
    if 'orientation' in known:
        solid['orientation'] = rotation_matrix(quaternion(data.get('orientation', _IDENTITY),
                                                          f'{key}.orientation'))
    return solid
