"""
Scenario files: one planning problem and its GA settings, as YAML, validated strictly.

The format (documented in ``docs/cli.md``, "The scenario format") is this; angles are in
radians, lengths in metres, times in seconds::

    name: paper_one_obstacle        # optional, default: the file name without .yaml
    arm:
      link_lengths: [1.0, 1.0]      # L1, L2 (m), positive
      joint_limits: [[0.0, 3.14159], [0.0, 3.14159]]   # [lower, upper] per joint (rad)
      elbow: down                   # optional: 'down' (theta2 >= 0, default) or 'up'
    start: [1.7, 0.8]               # end-effector start (x, y) (m)
    target: [-1.8, 0.2]             # end-effector target (x, y) (m)
    obstacles: [[-0.2, 1.5]]        # optional, default []: point obstacles (x, y) (m)
    clearance: 0.0                  # optional, default 0: distance (m) links keep from obstacles
    mu: 0.5                         # optional, default 0.5: weight of joint 1 in T, 0 <= mu <= 1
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
message names the key path (``ga.bits: must be an integer in 1..30, got 0``). The rules are those
of :mod:`trajga_ros.core.validate`, which the core's constructors and the ROS parameters apply
too, so a value is refused with the same words everywhere. Duplicate keys are refused too, and
numbers such as ``1e-3`` read as floats (YAML 1.2), not as strings.

Whether the start and target are reachable and collision-free is not checked here: the planner
reports that as an outcome (:func:`trajga_ros.planning.check_endpoint`).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field, fields
import difflib
from pathlib import Path
import re
from typing import Any

from trajga_ros.core import validate
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.planning import PlanningProblem
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import ELBOWS, TwoLinkArm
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

        :param preset: a name in :data:`trajga_ros.ga.PRESETS`.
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
        except validate.FieldError as exc:
            raise ScenarioError('ga', f'does not combine with preset {preset!r}: {exc}',
                                self.source) from None


def load_scenario(path: str | Path) -> Scenario:
    """
    Read and validate a scenario file.

    :param path: the YAML file.
    :return: the scenario.
    :raises ScenarioError: when the file is missing, unreadable, not valid YAML, empty, or
        not a valid scenario.
    """
    path = Path(path)
    return scenario_from_dict(read_scenario_data(path), source=str(path), default_name=path.stem)


def read_scenario_data(path: Path) -> Any:
    """
    Read a scenario file's YAML (strictly: no duplicate keys, YAML 1.2 floats).

    :raises ScenarioError: when the file is missing, unreadable, not valid YAML or empty.
    """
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
    return data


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
    except validate.FieldError as exc:
        raise ScenarioError(exc.field, exc.problem, source) from None
    except ScenarioError as exc:
        if exc.source is not None:
            raise
        raise ScenarioError(exc.key, exc.problem, source) from None


def _build(data: Any, source: str, default_name: str) -> Scenario:
    """Check every value with :mod:`trajga_ros.core.validate` under its key path."""
    if isinstance(data, Mapping) and 'robot' in data:
        raise ScenarioError('robot', 'a chain scenario: read it with '
                                     'trajga_ros.io.chain_scenario.load_any_scenario')
    _check_keys(data, '', _TOP_KEYS, _REQUIRED_KEYS)
    name = validate.text(data.get('name', default_name), 'name')
    arm = data['arm']
    _check_keys(arm, 'arm', _ARM_KEYS, ('link_lengths', 'joint_limits'))
    timing = data.get('timing', {})
    _check_keys(timing, 'timing', _TIMING_KEYS, ())
    search_bounds = data.get('search_bounds')
    if 'search_bounds' in data:
        search_bounds = validate.ordered_pairs(search_bounds, 'search_bounds', 2,
                                               '[[x_min, x_max], [y_min, y_max]] (m)')
    problem = PlanningProblem(
        arm=TwoLinkArm(
            validate.numbers(arm['link_lengths'], 'arm.link_lengths', _DOF, low=0.0,
                             open_low=True),
            validate.ordered_pairs(arm['joint_limits'], 'arm.joint_limits', _DOF,
                                   'a [lower, upper] pair (rad) for each of the 2 joints'),
            elbow=validate.choice(arm.get('elbow', 'down'), 'arm.elbow', ELBOWS)),
        scene=Scene(validate.points(data.get('obstacles', []), 'obstacles'),
                    validate.non_negative(data.get('clearance', 0.0), 'clearance')),
        start=validate.pair(data['start'], 'start'),
        target=validate.pair(data['target'], 'target'),
        mu=validate.number(data.get('mu', 0.5), 'mu', low=0.0, high=1.0),
        interior_points=validate.integer(data.get('interior_points', 2), 'interior_points',
                                         low=0),
        steps=validate.integer(data.get('steps', 40), 'steps', low=1),
        max_velocity=validate.per_joint(
            timing.get('max_joint_velocity', DEFAULT_MAX_JOINT_VELOCITY),
            'timing.max_joint_velocity', _DOF),
        max_acceleration=validate.per_joint(
            timing.get('max_joint_acceleration', DEFAULT_MAX_JOINT_ACCELERATION),
            'timing.max_joint_acceleration', _DOF),
        search_bounds=search_bounds,
    )
    return Scenario(name=name, problem=problem, ga_overrides=_ga_overrides(data.get('ga', {})),
                    source=source)


# --- the GA overrides -------------------------------------------------------------------------

_GA_KEYS = tuple(f.name for f in fields(GAConfig))


def _ga_overrides(data: Any) -> dict[str, Any]:
    """
    Read the ``ga:`` overrides, each checked by :class:`GAConfig` under its key ``ga.<name>``.

    Each setting is checked alone on the paper's settings, so that an error names it;
    ``elitism`` is checked against the ``population_size`` given beside it, if any. A file
    holds finite numbers only: ``max_planning_time: .inf`` is refused here, although the
    engine's default budget is infinite.
    """
    _check_keys(data, 'ga', _GA_KEYS, ())
    overrides = {}
    for name, value in data.items():
        if isinstance(value, float):
            validate.number(value, f'ga.{name}')
        context = {}
        if name == 'elitism' and 'population_size' in data:
            context['population_size'] = data['population_size']
        try:
            overrides[name] = getattr(GAConfig(**{**context, name: value}), name)
        except validate.FieldError as exc:
            raise ScenarioError(f'ga.{exc.field}', exc.problem) from None
    return overrides


# --- keys -------------------------------------------------------------------------------------

def _join(prefix: str, key: Any) -> str:
    return f'{prefix}.{key}' if prefix else str(key)


def _check_keys(data: Any, prefix: str, known: tuple[str, ...],
                required: tuple[str, ...]) -> None:
    if not isinstance(data, Mapping):
        raise ScenarioError(prefix or None, f'must be a mapping of keys to values, '
                                            f'got {validate.show(data)}')
    for key in data:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f' (did you mean {close[0]!r}?)' if close else ''
            raise ScenarioError(_join(prefix, key), f'unknown key{hint}; known keys: '
                                                    f'{", ".join(known)}')
    for key in required:
        if key not in data:
            raise ScenarioError(_join(prefix, key), 'missing required key')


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
                        None, None, f'duplicate key {validate.show(key)}', key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep)


# PyYAML follows YAML 1.1, where a float needs a dot and a signed exponent ('1.0e+3').
_StrictLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$'),
    list('-+.0123456789'))
