"""
Scenario files: one planning problem and its GA settings, as YAML, validated strictly.

The format is fixed by ``INTERFACES.md``; angles are in radians, lengths in metres, times in
seconds::

    name: paper_one_obstacle        # optional, default: the file name without .yaml
    arm:
      link_lengths: [1.0, 1.0]      # L1, L2 (m), positive
      joint_limits: [[0.0, 3.14159], [0.0, 3.14159]]   # [lower, upper] per joint (rad)
      elbow: down                   # optional: 'down' (theta2 >= 0, default) or 'up'
    start: [1.7, 0.8]               # end-effector start (x, y) (m)
    target: [-1.8, 0.2]             # end-effector target (x, y) (m)
    obstacles: [[-0.2, 1.5]]        # optional, default []: point obstacles (x, y) (m)
    clearance: 0.0                  # optional, default 0: distance (m) links keep from obstacles
    mu: 0.5                         # optional, default 0.5: weight of joint 1 in T, 0 < mu < 1
    interior_points: 2              # optional, default 2: k >= 0
    steps: 40                       # optional, default 40: steps m sampled along a path
    timing:                         # optional: limits of the time parameterisation
      max_joint_velocity: 1.0       # rad/s, a scalar or one value per joint (default 1.0)
      max_joint_acceleration: 2.0   # rad/s^2, a scalar or one value per joint (default 2.0)
    search_bounds: [[-2, 2], [-2, 2]]  # optional: [[x_min, x_max], [y_min, y_max]] (m) of the
                                       # interior points; default: the reachable workspace
    ga: {}                          # optional: overrides of any GAConfig field, e.g.
                                    # {population_size: 24, generations: 20, seed: 7}

``arm``, ``start`` and ``target`` are required; everything else has the default shown. Unknown
keys (at any level), wrong types (``true`` is not a number, ``2.0`` is not an integer), NaN or
infinite values, wrong lengths and out-of-range values raise :class:`ScenarioError`, whose
message names the key path (``ga.bits: must be an integer in 1..30, got 0``). Duplicate keys are
refused too, and numbers such as ``1e-3`` read as floats (YAML 1.2), not as strings.

Whether the start and target are reachable and collision-free is not checked here: the planner
reports that as an outcome (:func:`trajga_ros.planning.planner.check_endpoint`).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field, fields
import difflib
import math
import numbers
from pathlib import Path
import re
import typing
from typing import Any

import numpy as np
from trajga_ros.core.collision import Scene
from trajga_ros.core.kinematics import TwoLinkArm
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.planning import PlanningProblem
import yaml

#: Default joint velocity limit (rad/s) of the time parameterisation.
DEFAULT_MAX_JOINT_VELOCITY = 1.0
#: Default joint acceleration limit (rad/s^2) of the time parameterisation.
DEFAULT_MAX_JOINT_ACCELERATION = 2.0

_TOP_KEYS = ('name', 'arm', 'start', 'target', 'obstacles', 'clearance', 'mu',
             'interior_points', 'steps', 'timing', 'search_bounds', 'ga')
_REQUIRED_KEYS = ('arm', 'start', 'target')
_ARM_KEYS = ('link_lengths', 'joint_limits', 'elbow')
_TIMING_KEYS = ('max_joint_velocity', 'max_joint_acceleration')
_DOF = 2


class ScenarioError(ValueError):
    """
    A scenario that cannot be used, with the key path of the first problem found.

    :param key: the key path, e.g. ``'ga.bits'`` or ``'obstacles[1]'`` (None: the whole file).
    :param problem: what is wrong with it, including the offending value.
    :param source: the file (or ``'<dict>'``) the scenario came from.
    """

    def __init__(self, key: str | None, problem: str, source: str | None = None) -> None:
        self.key = key
        self.problem = problem
        self.source = source
        super().__init__(': '.join(part for part in (source, key, problem) if part))


@dataclass(frozen=True)
class Scenario:
    """
    A validated scenario: the planning problem and the GA overrides it asks for.

    :param name: the scenario's name.
    :param problem: the planning problem (arm, scene, start, target, objective, sampling).
    :param ga_overrides: validated overrides of :class:`GAConfig` fields, applied on a preset.
    :param source: the file (or ``'<dict>'``) it was read from.
    """

    name: str
    problem: PlanningProblem
    ga_overrides: Mapping[str, Any] = field(default_factory=dict)
    source: str = '<dict>'

    def ga_config(self, preset: str = 'default', **overrides: Any) -> GAConfig:
        """
        Combine a preset, then the scenario's ``ga:`` overrides, then ``overrides``.

        :param preset: a name in :data:`trajga_ros.ga.engine.PRESETS`.
        :param overrides: last-word settings, e.g. ``seed`` from the command line.
        :return: the combined settings.
        :raises ValueError: for an unknown preset or setting.
        :raises ScenarioError: when the scenario's overrides do not combine with the preset
            (e.g. ``elitism`` not below ``population_size``).
        """
        if preset not in PRESETS:
            raise ValueError(f'unknown preset {preset!r}; known: {", ".join(sorted(PRESETS))}')
        try:
            return PRESETS[preset].with_overrides(**{**self.ga_overrides, **overrides})
        except ValueError as exc:
            raise ScenarioError('ga', f'does not combine with preset {preset!r}: '
                                      f'{_ga_rule(exc)}', self.source) from None


def load_scenario(path: str | Path) -> Scenario:
    """
    Read and validate a scenario file.

    :param path: the YAML file.
    :return: the scenario.
    :raises ScenarioError: when the file is missing, unreadable, not valid YAML, empty, or
        not a valid scenario.
    """
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ScenarioError(None, f'cannot read the scenario file: {reason}', source) from None
    try:
        # _StrictLoader is a SafeLoader: no arbitrary Python objects.
        data = yaml.load(text, Loader=_StrictLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        what = exc.problem or exc.context or 'invalid YAML'
        raise ScenarioError(None, f'YAML error{where}: {what}', source) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(None, f'YAML error: {exc}', source) from None
    if data is None:
        raise ScenarioError(None, 'the scenario file is empty', source)
    return scenario_from_dict(data, source=source, default_name=path.stem)


def scenario_from_dict(data: Any, source: str = '<dict>',
                       default_name: str = 'scenario') -> Scenario:
    """
    Validate a scenario given as plain data (what the YAML file holds).

    :param data: a mapping with the keys of the module docstring.
    :param source: where the data came from, for error messages.
    :param default_name: the name used when ``data`` has no ``name``.
    :return: the scenario.
    :raises ScenarioError: naming the first bad key.
    """
    try:
        return _build(data, source, default_name)
    except ScenarioError as exc:
        if exc.source is not None:
            raise
        raise ScenarioError(exc.key, exc.problem, source) from None


def _build(data: Any, source: str, default_name: str) -> Scenario:
    _check_keys(data, '', _TOP_KEYS, _REQUIRED_KEYS)
    name = data.get('name', default_name)
    if not isinstance(name, str) or not name.strip():
        raise ScenarioError('name', f'must be a non-empty string, got {_show(name)}')
    arm_data = data['arm']
    _check_keys(arm_data, 'arm', _ARM_KEYS, ('link_lengths', 'joint_limits'))
    lengths = _numbers(arm_data['link_lengths'], 'arm.link_lengths', _DOF, low=0.0,
                       open_low=True)
    limits = _joint_limits(arm_data['joint_limits'], 'arm.joint_limits')
    elbow = _choice(arm_data.get('elbow', 'down'), 'arm.elbow', ('down', 'up'))

    obstacles = _list(data.get('obstacles', []), 'obstacles')
    obstacles = [_pair(item, f'obstacles[{i}]') for i, item in enumerate(obstacles)]
    timing = data.get('timing', {})
    _check_keys(timing, 'timing', _TIMING_KEYS, ())
    search_bounds = _bounds(data['search_bounds'], 'search_bounds') \
        if 'search_bounds' in data else None
    problem = PlanningProblem(
        arm=TwoLinkArm(np.array(lengths), np.array(limits), elbow=elbow),
        scene=Scene(np.array(obstacles).reshape(-1, 2),
                    _number(data.get('clearance', 0.0), 'clearance', low=0.0)),
        start=np.array(_pair(data['start'], 'start')),
        target=np.array(_pair(data['target'], 'target')),
        mu=_number(data.get('mu', 0.5), 'mu', 0.0, 1.0, open_low=True, open_high=True),
        interior_points=_integer(data.get('interior_points', 2), 'interior_points', 0),
        steps=_integer(data.get('steps', 40), 'steps', 1),
        max_velocity=np.array(_joint_values(
            timing.get('max_joint_velocity', DEFAULT_MAX_JOINT_VELOCITY),
            'timing.max_joint_velocity')),
        max_acceleration=np.array(_joint_values(
            timing.get('max_joint_acceleration', DEFAULT_MAX_JOINT_ACCELERATION),
            'timing.max_joint_acceleration')),
        search_bounds=None if search_bounds is None else np.array(search_bounds),
    )
    return Scenario(name=name, problem=problem, ga_overrides=_ga_overrides(data.get('ga', {})),
                    source=source)


# --- the GA overrides -------------------------------------------------------------------------

#: The type of every :class:`GAConfig` field; its ranges are GAConfig's own checks.
_GA_TYPES: dict[str, Any] = typing.get_type_hints(GAConfig)
_GA_KEYS = tuple(f.name for f in fields(GAConfig))
_TYPE_NAMES = {int: 'an integer', float: 'a finite number', bool: 'true or false',
               str: 'a string', type(None): 'null'}


def _ga_overrides(data: Any) -> dict[str, Any]:
    """
    Read the ``ga:`` overrides: strict types here, ranges as :class:`GAConfig` checks them.

    Each setting is checked alone on the paper's settings, so that an error names it;
    ``elitism`` is checked against the ``population_size`` given beside it, if any.
    """
    _check_keys(data, 'ga', _GA_KEYS, ())
    overrides = {name: _typed(value, f'ga.{name}', _GA_TYPES[name])
                 for name, value in data.items()}
    for name, value in overrides.items():
        context = {}
        if name == 'elitism' and 'population_size' in overrides:
            context['population_size'] = overrides['population_size']
        try:
            GAConfig(**context, **{name: value})
        except ValueError as exc:
            rule = _ga_rule(exc).removeprefix(f'{name} ')
            raise ScenarioError(f'ga.{name}', f'{rule}, got {_show(value)}') from None
    return overrides


def _ga_rule(exc: ValueError) -> str:
    """Return the rule GAConfig states, without the dump of every setting it appends."""
    return str(exc).split(' (GA settings:')[0]


def _typed(value: Any, key: str, hint: Any) -> Any:
    """Return ``value`` if it has the annotated type (``int``, ``float``, ``int | None``...)."""
    allowed = typing.get_args(hint) or (hint,)
    if value is None and type(None) in allowed:
        return None
    if int in allowed and isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return int(value)
    if float in allowed and _is_real(value) and math.isfinite(value):
        return float(value)
    if bool in allowed and isinstance(value, bool):
        return value
    if str in allowed and isinstance(value, str):
        return value
    if not set(allowed) <= set(_TYPE_NAMES):
        return value  # a type this reader does not know: GAConfig checks it
    what = ' or '.join(_TYPE_NAMES[kind] for kind in allowed)
    raise ScenarioError(key, f'must be {what}, got {_show(value)}')


# --- readers of single values -----------------------------------------------------------------

def _show(value: Any) -> str:
    """Show a value as the user wrote it (YAML spelling for booleans and null)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if value is None:
        return 'null'
    return repr(value) if isinstance(value, str) else str(value)


def _join(prefix: str, key: Any) -> str:
    return f'{prefix}.{key}' if prefix else str(key)


def _check_keys(data: Any, prefix: str, known: tuple[str, ...],
                required: tuple[str, ...]) -> None:
    if not isinstance(data, Mapping):
        raise ScenarioError(prefix or None, f'must be a mapping of keys to values, '
                                            f'got {_show(data)}')
    for key in data:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f' (did you mean {close[0]!r}?)' if close else ''
            raise ScenarioError(_join(prefix, key), f'unknown key{hint}; known keys: '
                                                    f'{", ".join(known)}')
    for key in required:
        if key not in data:
            raise ScenarioError(_join(prefix, key), 'missing required key')


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _range_text(low: float | None, high: float | None, open_low: bool, open_high: bool) -> str:
    if low is not None and high is not None:
        left, right = '(' if open_low else '[', ')' if open_high else ']'
        return f'a number in {left}{low:g}, {high:g}{right}'
    if low is not None:
        return f'a finite number {">" if open_low else ">="} {low:g}'
    if high is not None:
        return f'a finite number {"<" if open_high else "<="} {high:g}'
    return 'a finite number'


def _number(value: Any, key: str, low: float | None = None, high: float | None = None, *,
            open_low: bool = False, open_high: bool = False) -> float:
    ok = _is_real(value) and math.isfinite(value)
    if ok and low is not None:
        ok = value > low if open_low else value >= low
    if ok and high is not None:
        ok = value < high if open_high else value <= high
    if not ok:
        raise ScenarioError(key, f'must be {_range_text(low, high, open_low, open_high)}, '
                                 f'got {_show(value)}')
    return float(value)


def _integer(value: Any, key: str, low: int) -> int:
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool) and low <= value
    if not ok:
        raise ScenarioError(key, f'must be an integer >= {low}, got {_show(value)}')
    return int(value)


def _choice(value: Any, key: str, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ScenarioError(key, f'must be one of {", ".join(map(repr, choices))}, '
                                 f'got {_show(value)}')
    return value


def _list(value: Any, key: str, length: int | None = None, what: str = 'a list') -> list[Any]:
    if not isinstance(value, (list, tuple)) or (length is not None and len(value) != length):
        raise ScenarioError(key, f'must be {what}, got {_show(value)}')
    return list(value)


def _numbers(value: Any, key: str, length: int, low: float | None = None, *,
             open_low: bool = False) -> list[float]:
    """Read a list of ``length`` finite numbers, each above ``low``."""
    bound = '' if low is None else f' {">" if open_low else ">="} {low:g}'
    items = _list(value, key, length, f'a list of {length} finite numbers{bound}')
    return [_number(item, f'{key}[{i}]', low, open_low=open_low) for i, item in enumerate(items)]


def _pair(value: Any, key: str) -> list[float]:
    """Read an ``[x, y]`` position (m)."""
    items = _list(value, key, 2, 'an [x, y] pair of finite numbers')
    return [_number(item, f'{key}[{i}]') for i, item in enumerate(items)]


def _ordered_pairs(value: Any, key: str, what: str) -> list[list[float]]:
    """Two ``[lower, upper]`` pairs with lower < upper."""
    items = _list(value, key, 2, what)
    pairs = []
    for i, item in enumerate(items):
        lower, upper = _list(item, f'{key}[{i}]', 2, 'a [lower, upper] pair of finite numbers')
        pair = [_number(lower, f'{key}[{i}][0]'), _number(upper, f'{key}[{i}][1]')]
        if pair[0] >= pair[1]:
            raise ScenarioError(f'{key}[{i}]', f'lower must be less than upper, got {pair}')
        pairs.append(pair)
    return pairs


def _joint_limits(value: Any, key: str) -> list[list[float]]:
    return _ordered_pairs(value, key, 'a [lower, upper] pair (rad) for each of the 2 joints')


def _bounds(value: Any, key: str) -> list[list[float]]:
    return _ordered_pairs(value, key, '[[x_min, x_max], [y_min, y_max]] (m)')


def _joint_values(value: Any, key: str) -> list[float]:
    """Read a positive limit per joint, given as one scalar or one value per joint."""
    if isinstance(value, (list, tuple)):
        return _numbers(value, key, _DOF, 0.0, open_low=True)
    return [_number(value, key, 0.0, open_low=True)] * _DOF


# --- YAML -------------------------------------------------------------------------------------

class _StrictLoader(yaml.SafeLoader):
    """A safe loader that refuses duplicate keys and reads ``1e-3`` as a float (YAML 1.2)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, Hashable):
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f'duplicate key {_show(key)}', key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep)


# PyYAML follows YAML 1.1, where a float needs a dot and a signed exponent ('1.0e+3').
_StrictLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$'),
    list('-+.0123456789'))
