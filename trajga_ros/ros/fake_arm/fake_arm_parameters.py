"""
The fake arm's parameters, and their validation into :class:`FakeArmSettings`.

Besides the joints, the start state and the playback clock, the fake arm can stand in for
robot_state_publisher: ``robot_description`` (URDF XML, ``''`` = none) is published latched on
``robot_description``. Any URDF with a movable joint will do (a two-link arm, a Panda, a UR5:
read by :func:`trajga_ros.robot.chain.urdf.read_urdf`); the joints simulated are then
(:func:`simulated_joints`):

- ``joint_names`` when it is set: exactly those, each a movable joint of the URDF;
- else the URDF's movable joints (revolute, continuous, prismatic) in file order, mimic joints
  left out (they follow another joint: nothing commands them).

Without a URDF they are ``joint_names``, or the paper's ``joint1, joint2`` when it is empty.
``initial_positions`` follows those joints; empty, every joint starts at 0 or at its nearest
URDF limit when 0 is outside them. An explicit start outside a URDF joint's limits is refused.
``base_frame`` and ``tip_link``, when set, must be linked by a chain of the URDF (a check that
the URDF is the planner's). ``joint_names`` and ``initial_positions`` are declared with an
empty default, which rcl cannot write in a parameters file (an empty YAML list has no type):
they are dynamically typed and checked here. Angles in radians (metres for prismatic joints),
times in seconds, rates in hertz. Re-exported by :mod:`trajga_ros.ros.support.parameters`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any
import xml.etree.ElementTree as ElementTree

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
from trajga_ros.core import validate
from trajga_ros.robot.chain.urdf import Description, MOVABLE, read_urdf, URDFError
from trajga_ros.ros.support.parameter_spec import as_list, FloatArray, names, ParameterSpec

#: The joints without robot_description and without joint_names: the paper's arm.
DEFAULT_JOINT_NAMES = ('joint1', 'joint2')


@dataclass(frozen=True)
class EmptyArraySpec(ParameterSpec):
    """
    An array parameter whose default is empty: declared dynamically typed, of ``item_type``.

    rclpy types an empty list as a byte array, which would refuse the strings or doubles a
    parameters file gives; ``type_name`` is the type documented (``string[]``, ``double[]``).
    """

    type_name: str = 'string[]'

    def descriptor(self) -> ParameterDescriptor:
        """Build the descriptor: :meth:`ParameterSpec.descriptor`, dynamically typed."""
        descriptor = super().descriptor()
        descriptor.dynamic_typing = True
        return descriptor


#: The fake arm's parameters, in the order of ``config/fake_arm.yaml``.
FAKE_ARM_PARAMETERS: tuple[ParameterSpec, ...] = (
    EmptyArraySpec('joint_names', [], 'names of the simulated joints; [] = the movable joints '
                   'of robot_description in file order (without one: joint1, joint2)',
                   'distinct non-empty names; with robot_description, movable joints of it',
                   read_only=True, type_name='string[]'),
    EmptyArraySpec('initial_positions', [], 'joint positions (rad, m for prismatic joints) at '
                   'start-up, one per joint; [] = 0, or the nearest URDF limit',
                   'finite, as many as the joints, within the URDF limits', read_only=True,
                   type_name='double[]'),
    ParameterSpec('publish_rate', 50.0, 'rate (Hz) of joint_states',
                  '> 0', floating_point_range=(0.0, 1000.0)),
    ParameterSpec('time_scale', 1.0, 'playback speed: 1.0 real time, 10.0 ten times faster',
                  '> 0', floating_point_range=(0.0, 1000.0)),
    ParameterSpec('start_tolerance', 0.01, 'largest distance (rad) per joint between a new '
                  "trajectory's first point and the current state (MoveIt's allowed start "
                  'tolerance); 0 disables the check', '>= 0', floating_point_range=(0.0, 10.0)),
    ParameterSpec('robot_description', '', 'URDF XML published latched on robot_description '
                  '(as robot_state_publisher does); it gives the joints unless joint_names is '
                  "set; '' publishes nothing", "'' or a URDF with a movable joint",
                  read_only=True),
    ParameterSpec('base_frame', '', "with tip_link: a link of robot_description that must be "
                  "linked to tip_link by a chain (the planner's frame_id); '' = no check",
                  "'' or a link of the URDF", read_only=True),
    ParameterSpec('tip_link', '', "with base_frame: the end-effector link of "
                  "robot_description (the planner's tip_link); '' = no check",
                  "'' or a link of the URDF", read_only=True),
)


@dataclass(frozen=True)
class FakeArmSettings:
    """
    The fake arm's parameters, validated.

    :ivar joint_names: the simulated joints.
    :ivar initial_positions: joint positions (rad or m) at start-up.
    :ivar publish_rate: rate (Hz) of joint_states.
    :ivar time_scale: playback speed (1.0: real time).
    :ivar start_tolerance: largest start deviation (rad) accepted; 0 disables the check.
    :ivar robot_description: the URDF XML to publish, ``''`` for none.
    :ivar description: what the URDF describes, None without one.
    """

    joint_names: tuple[str, ...]
    initial_positions: FloatArray
    publish_rate: float
    time_scale: float
    start_tolerance: float
    robot_description: str = ''
    description: Description | None = None

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'FakeArmSettings':
        """
        Check the fake arm's values (every name of :data:`FAKE_ARM_PARAMETERS`) in turn.

        :raises trajga_ros.core.validate.FieldError: for the first bad one.
        :raises ValueError: ``robot_description ...`` when the URDF is refused, with the
            reason, or when ``joint_names`` or ``initial_positions`` disagree with it.
        """
        given = as_list(values['joint_names'])
        joint_names = names(given, 'joint_names', None) if len(given) else ()
        urdf = values['robot_description']
        if not isinstance(urdf, str):
            raise validate.FieldError('robot_description', 'must be a string (URDF XML)', urdf)
        base_frame = _optional_link(values['base_frame'], 'base_frame')
        tip_link = _optional_link(values['tip_link'], 'tip_link')
        description = None
        if urdf.strip():
            description = _read(urdf)
            _check_chain(description, base_frame, tip_link)
            joint_names = simulated_joints(description, joint_names)
        elif not joint_names:
            joint_names = DEFAULT_JOINT_NAMES
        start = as_list(values['initial_positions'])
        if len(start):
            initial = validate.numbers(start, 'initial_positions', len(joint_names))
        else:
            initial = np.zeros(len(joint_names))
        if description is not None:
            initial = _within_limits(description, joint_names, initial, explicit=len(start) > 0)
        return cls(joint_names, initial,
                   validate.positive(values['publish_rate'], 'publish_rate'),
                   validate.positive(values['time_scale'], 'time_scale'),
                   validate.non_negative(values['start_tolerance'], 'start_tolerance'),
                   urdf if description is not None else '', description)

    def summary(self) -> str:
        """Describe the URDF in a few words, e.g. ``robot 'panda', 7 joints``."""
        if self.description is None:
            return 'no robot_description'
        return f'robot {self.description.name!r}, {len(self.joint_names)} simulated joints'


def movable_joints(description: Description) -> tuple[str, ...]:
    """Return the URDF's movable joints that nothing mimics to, in file order."""
    return tuple(joint.name for joint in description.joints.values()
                 if joint.kind in MOVABLE and joint.mimic is None)


def simulated_joints(description: Description, joint_names: tuple[str, ...]) -> tuple[str, ...]:
    """
    Choose the simulated joints of a URDF: ``joint_names`` when given, else its movable ones.

    :raises ValueError: when ``joint_names`` names a joint the URDF does not have or cannot
        move, or when the URDF has no movable joint.
    """
    movable = movable_joints(description)
    if not joint_names:
        if not movable:
            raise ValueError(f'robot_description refused: robot {description.name!r} has no '
                             f'movable joint (revolute, continuous or prismatic)')
        return movable
    wrong = [name for name in joint_names if name not in movable]
    if wrong:
        raise ValueError(f'joint_names {list(joint_names)}: {wrong} are not movable joints of '
                         f'robot_description {list(movable)}: leave joint_names empty or name '
                         f'some of these')
    return joint_names


def _within_limits(description: Description, joint_names: tuple[str, ...],
                   initial: FloatArray, explicit: bool) -> FloatArray:
    """Clip a default start into the URDF limits; refuse an explicit start outside them."""
    lower = np.array([description.joints[name].lower for name in joint_names])
    upper = np.array([description.joints[name].upper for name in joint_names])
    if not explicit:
        return np.clip(initial, lower, upper)
    outside = [f'{name} {value:g} outside [{low:g}, {high:g}]' for name, value, low, high
               in zip(joint_names, initial, lower, upper) if not low <= value <= high]
    if outside:
        raise ValueError(f'initial_positions outside the limits of robot_description: '
                         f'{", ".join(outside)}')
    return initial


def _optional_link(value: Any, name: str) -> str:
    """Check a link name, or '' (a leading ``/`` dropped, as tf2 names have none)."""
    if not isinstance(value, str):
        raise validate.FieldError(name, "must be a link name or ''", value)
    if value and not value.strip():
        raise validate.FieldError(name, "must be a link name or ''", value)
    return value.strip().lstrip('/')


def _check_chain(description: Description, base_frame: str, tip_link: str) -> None:
    """Check that ``tip_link`` hangs from ``base_frame`` (both set) or do nothing."""
    if not base_frame and not tip_link:
        return
    if not base_frame or not tip_link:
        raise ValueError('base_frame and tip_link go together: set both or neither')
    parents = description.parent_joint()
    link, seen = tip_link, set()
    while link != base_frame:
        joint = parents.get(link)
        if joint is None or link in seen:
            raise ValueError(f'robot_description refused: no chain from {base_frame!r} to tip '
                             f'link {tip_link!r}')
        seen.add(link)
        link = joint.parent


def _read(urdf: str) -> Description:
    """
    Parse the URDF's links and joints; a refusal names the parameter (not the long XML).

    The ``<collision>`` elements are dropped first: the fake arm needs no geometry, and a mesh
    name it cannot resolve here (a ``package://`` of a package not installed, a relative path)
    must not stop it, as it does not stop robot_state_publisher.
    """
    try:
        root = ElementTree.fromstring(urdf)
    except ElementTree.ParseError:
        root = None  # read_urdf says what is wrong with it
    if root is not None:
        for link in root.iter('link'):
            for collision in link.findall('collision'):
                link.remove(collision)
        urdf = ElementTree.tostring(root, encoding='unicode')
    try:
        return read_urdf(urdf)
    except URDFError as exc:
        raise ValueError(f'robot_description refused: {exc}') from None
