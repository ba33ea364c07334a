"""
The planner node's ROS parameters: declarations, and their validation into settings.

Each parameter is declared from a :class:`ParameterSpec` (a description, the unit, the range that
rclpy enforces for scalars, :mod:`trajga_ros.ros.support.parameter_spec`); :class:`PlannerSettings`
(like the fake arm's, :mod:`trajga_ros.ros.fake_arm.fake_arm_parameters`) checks every
value with the shared field validators of :mod:`trajga_ros.core.validate`, the rules and
messages of the scenario file (``clearance must be a finite number >= 0, got -0.5``), and build
the core's objects, so that a bad value is refused with a reason naming the parameter, at
start-up as on a change. The names documented in docs/ros.md (Parameters) are kept; the
others follow MoveIt and STOMP where the concept matches. Angles in radians, lengths in metres,
times in seconds. The arm's geometry comes from the parameters, or from a URDF on
``robot_description`` applied on top of them with :meth:`PlannerSettings.with_arm`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
import math
from typing import Any

import numpy as np
from trajga_ros.core import validate
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.io.urdf import ArmDescription
from trajga_ros.planning import PlanningProblem
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import ELBOWS, TwoLinkArm
from trajga_ros.ros.support.parameter_spec import (
    as_list,
    defaults,
    FloatArray,
    frame,
    INT_MAX,
    names,
    ParameterSpec,
    per_joint,
)

__all__ = ['defaults', 'GA_OVERRIDES',
           'GEOMETRY_FROM_PARAMETERS', 'PLANNER_PARAMETERS', 'ParameterSpec', 'PlannerSettings']

#: :attr:`PlannerSettings.geometry_source` of an arm given by the parameters.
GEOMETRY_FROM_PARAMETERS = 'parameters'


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
                  '(no tf lookup); also the frame of the published messages, and where joint 1 '
                  'of a URDF on robot_description hangs from', 'non-empty'),
    ParameterSpec('tip_link', 'tool0', 'end-effector link of the URDF on robot_description: '
                  'the arm is read from frame_id down to it', 'non-empty'),
    ParameterSpec('planning_joints', [''], 'a serial arm on robot_description: the joints '
                  "planned, by name (planned in chain order); [''] (or empty) plans every "
                  'movable joint from frame_id to tip_link; the other movable joints are held at '
                  'their joint_states value, else 0', "distinct names of movable joints on "
                  "the chain, or ['']"),
    ParameterSpec('mu', 0.5, 'weight of joint 1 in the cost T = mu T1 + (1 - mu) T2 (eq. 6)',
                  '0..1 (the ends weigh one joint only)', floating_point_range=(0.0, 1.0)),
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
                  '-1 or >= 0', integer_range=(-1, INT_MAX)),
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
    ParameterSpec('max_joint_state_age', 1.0, "planning from the arm's state is refused "
                  '(START_STATE_STALE) when the latest joint_states is older than this (s); 0 '
                  'disables the check', '>= 0', floating_point_range=(0.0, 3600.0)),
    ParameterSpec('goal_tolerance', 0.01, 'execution: largest distance (rad) of every joint from '
                  'the last point for the arm to have arrived', '> 0',
                  floating_point_range=(0.0, 10.0)),
    ParameterSpec('execution_start_timeout', 2.0, 'execution: the arm must start moving within '
                  'this (s) of the trajectory being sent, else CONTROL_FAILED', '> 0',
                  floating_point_range=(0.0, 3600.0)),
    ParameterSpec('execution_time_margin', 2.0, "execution: time (s) allowed beyond the "
                  "trajectory's duration for the arm to arrive and come to rest, else "
                  'CONTROL_FAILED', '>= 0', floating_point_range=(0.0, 3600.0)),
    ParameterSpec('max_replans', 5, 'replanning (plan_trajectory with execute and replan): '
                  'replans one goal may make at most, after new obstacles block the rest of '
                  'its trajectory or the arm leaves it', '>= 0', integer_range=(0, 1000)),
    ParameterSpec('max_tracking_error', 0.05, 'execution: largest distance (rad, joint space) '
                  'of the moving arm from the path of its trajectory; beyond it the arm is '
                  'stopped and the goal replans (replan) or ends CONTROL_FAILED; 0 disables '
                  'the check', '>= 0', floating_point_range=(0.0, 10.0)),
    ParameterSpec('auto_plan', False, 'plan (and publish) whenever a new target_pose arrives'),
)

#: The GA parameters, each a GAConfig field, and the value that takes the preset's instead.
GA_OVERRIDES: dict[str, object] = {
    'population_size': 0, 'generations': 0, 'bits': 0, 'selection': '',
    'selection_pressure': -1.0, 'tournament_size': 0, 'crossover': '', 'crossover_rate': -1.0,
    'mutation_rate': -1.0, 'elitism': -1, 'stagnation_generations': -1,
}


def planning_joints(value: Any) -> tuple[str, ...]:
    """Check ``planning_joints``: distinct names; ``['']`` or ``[]`` (every joint) is ``()``."""
    items = [item for item in as_list(value) if item != '']
    return () if not items else names(items, 'planning_joints', None)


@dataclass(frozen=True)
class PlannerSettings:
    """
    The planner's parameters, validated and turned into the core's objects.

    :ivar joint_names: the two joint names.
    :ivar arm: the arm model (link lengths, joint limits, elbow branch).
    :ivar clearance: distance (m) links keep from obstacles.
    :ivar frame_id: the planning frame.
    :ivar ga: the GA settings: the preset, the overrides, ``max_planning_time`` and ``seed``.
    :ivar tip_link: the end-effector link of a URDF.
    :ivar max_joint_state_age: s a joint state may be old to plan from (0: no check).
    :ivar goal_tolerance: rad every joint may end from an executed trajectory's last point.
    :ivar execution_start_timeout: s within which the arm must start moving.
    :ivar execution_time_margin: s allowed beyond a trajectory's duration to arrive.
    :ivar max_replans: replans one goal with ``replan`` may make at most.
    :ivar max_tracking_error: rad (joint space) the moving arm may be from its trajectory's
        path (0: no check).
    :ivar joint_signs: per joint, planner angle = sign * the joint's position in joint_states
        (``-1`` for a URDF joint about ``-z``; ``(1, 1)`` from the parameters).
    :ivar planning_joints: a serial arm's planned joints (empty: every movable joint).
    :ivar geometry_source: where joint names, lengths and limits come from: ``'parameters'``
        or ``'robot_description: <summary>'`` (:meth:`with_arm`).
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
    tip_link: str = 'tool0'
    max_joint_state_age: float = 1.0
    goal_tolerance: float = 0.01
    execution_start_timeout: float = 2.0
    execution_time_margin: float = 2.0
    max_replans: int = 5
    max_tracking_error: float = 0.05
    joint_signs: tuple[int, int] = (1, 1)
    geometry_source: str = GEOMETRY_FROM_PARAMETERS
    planning_joints: tuple[str, ...] = ()

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'PlannerSettings':
        """
        Validate parameter values (every name of :data:`PLANNER_PARAMETERS`).

        :raises trajga_ros.core.validate.FieldError: naming the first bad parameter and its
            value (a ValueError).
        """
        joint_names = names(values['joint_names'], 'joint_names', 2)
        lengths = validate.numbers(as_list(values['link_lengths']), 'link_lengths', 2, low=0.0,
                                   open_low=True)
        lower = validate.numbers(as_list(values['joint_limits_lower']), 'joint_limits_lower', 2)
        upper = validate.numbers(as_list(values['joint_limits_upper']), 'joint_limits_upper', 2)
        limits = np.array([validate.ordered_pair(
            [lower[i], upper[i]], f'joint_limits_lower[{i}], joint_limits_upper[{i}]')
            for i in range(2)])
        elbow = validate.choice(values['elbow'], 'elbow', ELBOWS)
        frame_id = frame(values['frame_id'], 'frame_id')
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
                   mu=validate.number(values['mu'], 'mu', low=0.0, high=1.0),
                   interior_points=validate.integer(values['interior_points'],
                                                    'interior_points', low=0),
                   steps=validate.integer(values['steps'], 'steps', low=1),
                   max_velocity=per_joint(values['max_velocity'], 'max_velocity'),
                   max_acceleration=per_joint(values['max_acceleration'], 'max_acceleration'),
                   preset=preset, ga=ga, max_planning_time=max_planning_time,
                   auto_plan=validate.boolean(values['auto_plan'], 'auto_plan'),
                   tip_link=frame(values['tip_link'], 'tip_link'),
                   max_joint_state_age=validate.non_negative(values['max_joint_state_age'],
                                                             'max_joint_state_age'),
                   goal_tolerance=validate.positive(values['goal_tolerance'], 'goal_tolerance'),
                   execution_start_timeout=validate.positive(
                       values['execution_start_timeout'], 'execution_start_timeout'),
                   execution_time_margin=validate.non_negative(
                       values['execution_time_margin'], 'execution_time_margin'),
                   max_replans=validate.integer(values['max_replans'], 'max_replans', low=0),
                   max_tracking_error=validate.non_negative(values['max_tracking_error'],
                                                            'max_tracking_error'),
                   planning_joints=planning_joints(values.get('planning_joints', [''])))

    def with_arm(self, description: ArmDescription) -> 'PlannerSettings':
        """
        Return these settings with the arm of a URDF (see :mod:`trajga_ros.io.urdf`).

        Joint names, link lengths (m), joint limits (rad), velocity limits (rad/s) and joint
        signs come from ``description``; the elbow branch, ``max_acceleration`` and everything
        else stay the parameters'. :attr:`geometry_source` says so.

        :param description: the arm read from ``robot_description``.
        :raises ValueError: when the core refuses a value of the description.
        """
        arm = TwoLinkArm(np.array(description.link_lengths, dtype=float),
                         np.array(description.joint_limits, dtype=float), self.arm.elbow)
        return replace(self, joint_names=tuple(description.joint_names), arm=arm,
                       max_velocity=np.array(description.max_velocity, dtype=float),
                       joint_signs=(int(description.joint_signs[0]),
                                    int(description.joint_signs[1])),
                       geometry_source=f'robot_description: {description.summary()}')

    def describe(self) -> str:
        """Describe the settings in one line, for the node's log."""
        return (f'arm L = {self.arm.link_lengths.tolist()} m, joints {list(self.joint_names)} '
                f'(from {self.geometry_source}), clearance {self.clearance:g} m, frame '
                f'{self.frame_id!r}, preset {self.preset!r}, max_planning_time '
                f'{self.max_planning_time:g} s, auto_plan {self.auto_plan}')

    def problem(self, start: FloatArray, target: FloatArray,
                obstacles: FloatArray, *,
                start_joints: FloatArray | None = None) -> PlanningProblem:
        """
        Build the planning problem of one request.

        :param start: end-effector start (m), shape ``(2,)``.
        :param target: end-effector target (m), shape ``(2,)``.
        :param obstacles: point obstacles (m), shape ``(n, 2)``.
        :param start_joints: the arm's joint angles at the start (rad), when the start is its
            joint state (see :attr:`PlanningProblem.start_joints`).
        :raises ValueError: when the core refuses a value.
        """
        return PlanningProblem(arm=self.arm, scene=Scene(obstacles, self.clearance),
                               start=start, target=target, mu=self.mu,
                               interior_points=self.interior_points, steps=self.steps,
                               max_velocity=self.max_velocity,
                               max_acceleration=self.max_acceleration,
                               start_joints=start_joints)
