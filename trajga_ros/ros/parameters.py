"""
The ROS parameters of both nodes: declarations, and their validation into settings.

Each parameter is declared from a :class:`ParameterSpec` (a description, the unit, the range that
rclpy enforces for scalars); :class:`PlannerSettings` and :class:`FakeArmSettings` check every
value with the shared field validators of :mod:`trajga_ros.core.validate`, the rules and
messages of the scenario file (``clearance must be a finite number >= 0, got -0.5``), and build
the core's objects, so that a bad value is refused with a reason naming the parameter, at
start-up as on a change. The names fixed by ``INTERFACES.md`` are used as written there; the
others follow MoveIt and STOMP where the concept matches. Angles in radians, lengths in metres,
times in seconds.
"""

from __future__ import annotations

import array
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from trajga_ros.core import validate
from trajga_ros.core.collision import Scene
from trajga_ros.core.kinematics import ELBOWS, TwoLinkArm
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.planning import PlanningProblem

FloatArray = NDArray[np.float64]

#: Largest value of an int64 parameter.
_INT_MAX = 2 ** 63 - 1


@dataclass(frozen=True)
class ParameterSpec:
    """
    One declared parameter: its name, default (whose type is the parameter's) and description.

    :param name: the parameter name.
    :param default: the default value; its type is the parameter's type.
    :param description: what it means, with its unit.
    :param constraints: the rule in words (``additional_constraints`` of the descriptor).
    :param floating_point_range: ``(from, to)`` enforced by rclpy for a double.
    :param integer_range: ``(from, to)`` enforced by rclpy for an integer.
    :param read_only: True when it can only be set at start-up.
    """

    name: str
    default: Any
    description: str
    constraints: str = ''
    floating_point_range: tuple[float, float] | None = None
    integer_range: tuple[int, int] | None = None
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        """Build the ``ParameterDescriptor`` this parameter is declared with."""
        descriptor = ParameterDescriptor(description=self.description,
                                         additional_constraints=self.constraints,
                                         read_only=self.read_only)
        if self.floating_point_range is not None:
            low, high = self.floating_point_range
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                                  to_value=float(high), step=0.0)]
        if self.integer_range is not None:
            low, high = self.integer_range
            descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high),
                                                     step=0)]
        return descriptor


def _ga_int(name: str, field: str, sentinel: int, low: int, high: int, what: str) -> ParameterSpec:
    return ParameterSpec(name, sentinel, f"GA: {what}; {sentinel} takes the preset's value",
                         f"{sentinel} (the preset's) or a value GAConfig.{field} accepts",
                         integer_range=(low, high))


#: The planner's parameters, in the order of ``config/planner.yaml``.
PLANNER_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('joint_names', ['joint1', 'joint2'],
                  'names of the two joints, base first, as in joint_states and the published '
                  'JointTrajectory', 'two distinct non-empty names'),
    ParameterSpec('link_lengths', [1.0, 1.0], 'link lengths L1, L2 (m)',
                  'two positive finite numbers'),
    ParameterSpec('joint_limits_lower', [0.0, 0.0], 'lower joint limits (rad), per joint',
                  'two finite numbers, each below its upper limit'),
    ParameterSpec('joint_limits_upper', [math.pi, math.pi], 'upper joint limits (rad), per joint',
                  'two finite numbers, each above its lower limit'),
    ParameterSpec('elbow', 'down', 'elbow branch of the inverse kinematics: down (theta2 >= 0) '
                  'or up (theta2 <= 0)', "'down' or 'up'"),
    ParameterSpec('clearance', 0.02, 'distance (m) every link keeps from every obstacle',
                  '>= 0', floating_point_range=(0.0, 10.0)),
    ParameterSpec('frame_id', 'base_link', 'planning frame: poses in another frame are refused '
                  '(no tf lookup); also the frame of the published messages', 'non-empty'),
    ParameterSpec('mu', 0.5, 'weight of joint 1 in the cost T = mu T1 + (1 - mu) T2 (eq. 6)',
                  'strictly between 0 and 1', floating_point_range=(0.0, 1.0)),
    ParameterSpec('interior_points', 2, 'number k of interior points of the Hermite path '
                  'searched by the GA', integer_range=(0, 10)),
    ParameterSpec('steps', 40, 'steps m sampled along a candidate path',
                  integer_range=(1, 10000)),
    ParameterSpec('max_velocity', [1.0, 1.0], 'joint velocity limits (rad/s) of the trajectory',
                  'one positive value for all joints, or one per joint'),
    ParameterSpec('max_acceleration', [2.0, 2.0], 'joint acceleration limits (rad/s^2) of the '
                  'trajectory', 'one positive value for all joints, or one per joint'),
    ParameterSpec('preset', 'default', 'GA preset the GA parameters below override: paper '
                  '(Tian & Collins 2004) or default (tuned)', "'paper' or 'default'"),
    ParameterSpec('seed', -1, 'GA seed; -1 draws a fresh one for every plan',
                  '-1 or >= 0', integer_range=(-1, _INT_MAX)),
    ParameterSpec('max_planning_time', 5.0, 'time budget (s) of one plan, enforced by the GA '
                  'and a watchdog', '> 0', floating_point_range=(0.0, 3600.0)),
    _ga_int('population_size', 'population_size', 0, 0, 100000, 'individuals per generation'),
    _ga_int('generations', 'generations', 0, 0, 100_000_000, 'generations evaluated at most'),
    _ga_int('bits', 'bits', 0, 0, 30, 'bits per gene'),
    ParameterSpec('selection', '', "GA: selection operator, 'roulette' or 'tournament'; empty "
                  "takes the preset's", "'', 'roulette' or 'tournament'"),
    ParameterSpec('selection_pressure', -1.0, "GA: roulette pressure s in exp(-s i / (n - 1)); "
                  "-1 takes the preset's", '-1 or 0..20', floating_point_range=(-1.0, 20.0)),
    _ga_int('tournament_size', 'tournament_size', 0, 0, 1000, 'entrants per tournament'),
    ParameterSpec('crossover', '', "GA: crossover operator, 'single_point' or 'uniform'; empty "
                  "takes the preset's", "'', 'single_point' or 'uniform'"),
    ParameterSpec('crossover_rate', -1.0, "GA: probability that a pair is crossed; -1 takes "
                  "the preset's", '-1 or 0..1', floating_point_range=(-1.0, 1.0)),
    ParameterSpec('mutation_rate', -1.0, "GA: probability that a bit flips; -1 takes the "
                  "preset's", '-1 or 0..1', floating_point_range=(-1.0, 1.0)),
    _ga_int('elitism', 'elitism', -1, -1, 100000, 'best individuals kept unchanged'),
    _ga_int('stagnation_generations', 'stagnation_generations', -1, -1, 100_000_000,
            'stop after this many generations without improvement (0: never)'),
    ParameterSpec('auto_plan', False, 'plan (and publish) whenever a new target_pose arrives'),
)

#: The fake arm's parameters.
FAKE_ARM_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('joint_names', ['joint1', 'joint2'], 'names of the simulated joints',
                  'distinct non-empty names', read_only=True),
    ParameterSpec('initial_positions', [0.0, 0.0], 'joint positions (rad) at start-up, one per '
                  'joint', 'finite, as many as joint_names', read_only=True),
    ParameterSpec('publish_rate', 50.0, 'rate (Hz) of joint_states',
                  '> 0', floating_point_range=(0.0, 1000.0)),
    ParameterSpec('time_scale', 1.0, 'playback speed: 1.0 real time, 10.0 ten times faster',
                  '> 0', floating_point_range=(0.0, 1000.0)),
    ParameterSpec('start_tolerance', 0.01, 'largest distance (rad) per joint between a new '
                  "trajectory's first point and the current state (MoveIt's allowed start "
                  'tolerance); 0 disables the check', '>= 0', floating_point_range=(0.0, 10.0)),
)

#: The GA parameters, each a GAConfig field, and the value that takes the preset's instead.
GA_OVERRIDES: dict[str, object] = {
    'population_size': 0, 'generations': 0, 'bits': 0, 'selection': '',
    'selection_pressure': -1.0, 'tournament_size': 0, 'crossover': '', 'crossover_rate': -1.0,
    'mutation_rate': -1.0, 'elitism': -1, 'stagnation_generations': -1,
}


def defaults(specs: Sequence[ParameterSpec]) -> dict[str, Any]:
    """Return the default value of every parameter, by name."""
    return {spec.name: spec.default for spec in specs}


def _list(value: Any) -> Any:
    """Return an array parameter (rclpy gives ``array.array`` for numbers) as a list."""
    return list(value) if isinstance(value, (array.array, list, tuple)) else value


def _names(value: Any, name: str, count: int | None) -> tuple[str, ...]:
    """Check ``count`` (any number, at least one, when None) distinct non-empty names."""
    what = f'a list of {count} names' if count is not None else 'a non-empty list of names'
    items = validate.sequence(_list(value), name, count, what)
    if not items:
        raise validate.FieldError(name, f'must be {what}', items)
    names = tuple(validate.text(item, f'{name}[{i}]') for i, item in enumerate(items))
    if len(set(names)) != len(names):
        raise validate.FieldError(name, 'must be distinct names', items)
    return names


def _per_joint(value: Any, name: str) -> FloatArray:
    """Check a positive limit given once for both joints or once per joint."""
    items = _list(value)
    return validate.per_joint(items[0] if len(items) == 1 else items, name, 2)


@dataclass(frozen=True)
class PlannerSettings:
    """
    The planner's parameters, validated and turned into the core's objects.

    :ivar joint_names: the two joint names.
    :ivar arm: the arm model (link lengths, joint limits, elbow branch).
    :ivar clearance: distance (m) links keep from obstacles.
    :ivar frame_id: the planning frame.
    :ivar ga: the GA settings: the preset, the overrides, ``max_planning_time`` and ``seed``.
    """

    joint_names: tuple[str, ...]
    arm: TwoLinkArm
    clearance: float
    frame_id: str
    mu: float
    interior_points: int
    steps: int
    max_velocity: FloatArray
    max_acceleration: FloatArray
    preset: str
    ga: GAConfig
    max_planning_time: float
    auto_plan: bool

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'PlannerSettings':
        """
        Validate parameter values (every name of :data:`PLANNER_PARAMETERS`).

        :raises trajga_ros.core.validate.FieldError: naming the first bad parameter and its
            value (a ValueError).
        """
        joint_names = _names(values['joint_names'], 'joint_names', 2)
        lengths = validate.numbers(_list(values['link_lengths']), 'link_lengths', 2, low=0.0,
                                   open_low=True)
        lower = validate.numbers(_list(values['joint_limits_lower']), 'joint_limits_lower', 2)
        upper = validate.numbers(_list(values['joint_limits_upper']), 'joint_limits_upper', 2)
        limits = np.array([validate.ordered_pair(
            [lower[i], upper[i]], f'joint_limits_lower[{i}], joint_limits_upper[{i}]')
            for i in range(2)])
        elbow = validate.choice(values['elbow'], 'elbow', ELBOWS)
        frame_id = validate.text(values['frame_id'], 'frame_id').strip().lstrip('/')
        if not frame_id:
            raise validate.FieldError('frame_id', 'must name a frame', values['frame_id'])
        preset = validate.choice(values['preset'], 'preset', sorted(PRESETS))
        max_planning_time = validate.positive(values['max_planning_time'], 'max_planning_time')
        seed = validate.integer(values['seed'], 'seed', low=-1)
        overrides = {name: values[name] for name, sentinel in GA_OVERRIDES.items()
                     if values[name] != sentinel}
        try:
            ga = PRESETS[preset].with_overrides(max_planning_time=max_planning_time,
                                                seed=None if seed == -1 else seed, **overrides)
        except validate.FieldError as exc:
            if exc.field in overrides:
                raise
            # The preset's own value, refused beside a parameter given (elitism and
            # population_size): say whose value it is.
            raise validate.FieldError(exc.field, f'{exc.rule} (the value of preset {preset!r})',
                                      exc.value) from None
        return cls(joint_names=joint_names, arm=TwoLinkArm(lengths, limits, elbow),
                   clearance=validate.non_negative(values['clearance'], 'clearance'),
                   frame_id=frame_id,
                   mu=validate.number(values['mu'], 'mu', low=0.0, high=1.0, open_low=True,
                                      open_high=True),
                   interior_points=validate.integer(values['interior_points'],
                                                    'interior_points', low=0),
                   steps=validate.integer(values['steps'], 'steps', low=1),
                   max_velocity=_per_joint(values['max_velocity'], 'max_velocity'),
                   max_acceleration=_per_joint(values['max_acceleration'], 'max_acceleration'),
                   preset=preset, ga=ga, max_planning_time=max_planning_time,
                   auto_plan=validate.boolean(values['auto_plan'], 'auto_plan'))

    def describe(self) -> str:
        """Describe the settings in one line, for the node's log."""
        return (f'arm L = {self.arm.link_lengths.tolist()} m, joints {list(self.joint_names)}, '
                f'clearance {self.clearance:g} m, frame {self.frame_id!r}, preset '
                f'{self.preset!r}, max_planning_time {self.max_planning_time:g} s, auto_plan '
                f'{self.auto_plan}')

    def problem(self, start: FloatArray, target: FloatArray,
                obstacles: FloatArray) -> PlanningProblem:
        """
        Build the planning problem of one request.

        :param start: end-effector start (m), shape ``(2,)``.
        :param target: end-effector target (m), shape ``(2,)``.
        :param obstacles: point obstacles (m), shape ``(n, 2)``.
        :raises ValueError: when the core refuses a value.
        """
        return PlanningProblem(arm=self.arm, scene=Scene(obstacles, self.clearance),
                               start=start, target=target, mu=self.mu,
                               interior_points=self.interior_points, steps=self.steps,
                               max_velocity=self.max_velocity,
                               max_acceleration=self.max_acceleration)


@dataclass(frozen=True)
class FakeArmSettings:
    """
    The fake arm's parameters, validated.

    :ivar joint_names: the simulated joints.
    :ivar initial_positions: joint positions (rad) at start-up.
    :ivar publish_rate: rate (Hz) of joint_states.
    :ivar time_scale: playback speed (1.0: real time).
    :ivar start_tolerance: largest start deviation (rad) accepted; 0 disables the check.
    """

    joint_names: tuple[str, ...]
    initial_positions: FloatArray
    publish_rate: float
    time_scale: float
    start_tolerance: float

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'FakeArmSettings':
        """
        Check the fake arm's values (every name of :data:`FAKE_ARM_PARAMETERS`) in turn.

        :raises trajga_ros.core.validate.FieldError: for the first bad one.
        """
        joint_names = _names(values['joint_names'], 'joint_names', None)
        return cls(joint_names,
                   validate.numbers(_list(values['initial_positions']), 'initial_positions',
                                    len(joint_names)),
                   validate.positive(values['publish_rate'], 'publish_rate'),
                   validate.positive(values['time_scale'], 'time_scale'),
                   validate.non_negative(values['start_tolerance'], 'start_tolerance'))
