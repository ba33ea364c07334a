"""
The fake arm's parameters, and their validation into :class:`FakeArmSettings`.

Besides the joints, the start state and the playback clock, the fake arm can stand in for
robot_state_publisher: ``robot_description`` (URDF XML, ``''`` = none) is published latched on
``robot_description``, and the joint names are then the URDF's. The URDF must be the planar
two-revolute chain of :mod:`trajga_ros.io.urdf` from ``base_frame`` to ``tip_link`` (what the
planner can use); any other is refused at start-up with the reason. ``joint_names`` is then
only checked: left at its default it takes the URDF's names, set to anything else it must name
the URDF's joints, in their order, or the node refuses to start. Angles in radians, times in
seconds, rates in hertz. Re-exported by :mod:`trajga_ros.ros.support.parameters`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from trajga_ros.core import validate
from trajga_ros.io.urdf import ArmDescription, parse_arm, UrdfError
from trajga_ros.ros.support.parameter_spec import as_list, FloatArray, frame, names, ParameterSpec

#: The default of ``joint_names``: the paper's arm, and "not given" when a URDF is.
DEFAULT_JOINT_NAMES = ('joint1', 'joint2')

#: The fake arm's parameters, in the order of ``config/fake_arm.yaml``.
FAKE_ARM_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('joint_names', list(DEFAULT_JOINT_NAMES), 'names of the simulated joints; '
                  "with robot_description, the URDF's (then only checked)",
                  "distinct non-empty names; with robot_description the default or the URDF's",
                  read_only=True),
    ParameterSpec('initial_positions', [0.0, 0.0], 'joint positions (rad) at start-up, one per '
                  'joint', 'finite, as many as joint_names', read_only=True),
    ParameterSpec('publish_rate', 50.0, 'rate (Hz) of joint_states',
                  '> 0', floating_point_range=(0.0, 1000.0)),
    ParameterSpec('time_scale', 1.0, 'playback speed: 1.0 real time, 10.0 ten times faster',
                  '> 0', floating_point_range=(0.0, 1000.0)),
    ParameterSpec('start_tolerance', 0.01, 'largest distance (rad) per joint between a new '
                  "trajectory's first point and the current state (MoveIt's allowed start "
                  'tolerance); 0 disables the check', '>= 0', floating_point_range=(0.0, 10.0)),
    ParameterSpec('robot_description', '', "URDF XML published latched on robot_description "
                  "(as robot_state_publisher does); the joint names are then the URDF's; '' "
                  'publishes nothing', "'' or a planar two-revolute chain from base_frame to "
                  'tip_link', read_only=True),
    ParameterSpec('base_frame', 'base_link', 'link of robot_description that joint 1 hangs '
                  "from (the planner's frame_id)", 'non-empty', read_only=True),
    ParameterSpec('tip_link', 'tool0', 'end-effector link of robot_description (the '
                  "planner's tip_link)", 'non-empty', read_only=True),
)


@dataclass(frozen=True)
class FakeArmSettings:
    """
    The fake arm's parameters, validated.

    :ivar joint_names: the simulated joints (the URDF's when there is one).
    :ivar initial_positions: joint positions (rad) at start-up.
    :ivar publish_rate: rate (Hz) of joint_states.
    :ivar time_scale: playback speed (1.0: real time).
    :ivar start_tolerance: largest start deviation (rad) accepted; 0 disables the check.
    :ivar robot_description: the URDF XML to publish, ``''`` for none.
    :ivar arm: what the URDF describes, None without one.
    """

    joint_names: tuple[str, ...]
    initial_positions: FloatArray
    publish_rate: float
    time_scale: float
    start_tolerance: float
    robot_description: str = ''
    arm: ArmDescription | None = None

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'FakeArmSettings':
        """
        Check the fake arm's values (every name of :data:`FAKE_ARM_PARAMETERS`) in turn.

        :raises trajga_ros.core.validate.FieldError: for the first bad one.
        :raises ValueError: ``robot_description ...`` when the URDF is refused, with the
            reason, or when ``joint_names`` disagrees with it.
        """
        joint_names = names(values['joint_names'], 'joint_names', None)
        urdf = values['robot_description']
        if not isinstance(urdf, str):
            raise validate.FieldError('robot_description', 'must be a string (URDF XML)', urdf)
        base_frame = frame(values['base_frame'], 'base_frame')
        tip_link = frame(values['tip_link'], 'tip_link')
        arm = None
        if urdf.strip():
            arm = _read_urdf(urdf, base_frame, tip_link)
            if joint_names not in (DEFAULT_JOINT_NAMES, arm.joint_names):
                raise ValueError(
                    f'joint_names {list(joint_names)} disagree with the joints of '
                    f'robot_description {list(arm.joint_names)}: leave joint_names out or give '
                    f"the URDF's")
            joint_names = arm.joint_names
        return cls(joint_names,
                   validate.numbers(as_list(values['initial_positions']), 'initial_positions',
                                    len(joint_names)),
                   validate.positive(values['publish_rate'], 'publish_rate'),
                   validate.positive(values['time_scale'], 'time_scale'),
                   validate.non_negative(values['start_tolerance'], 'start_tolerance'),
                   urdf if arm is not None else '', arm)


def _read_urdf(urdf: str, base_frame: str, tip_link: str) -> ArmDescription:
    """Parse the URDF; a refusal names the parameter (the XML itself is too long to show)."""
    try:
        return parse_arm(urdf, base_frame, tip_link)
    except UrdfError as exc:
        raise ValueError(f'robot_description refused: {exc}') from None
