"""
The arm's geometry from a URDF: a planar chain of two revolute joints, or a reason why not.

The convention (the package's interface contract): from the planning frame a revolute joint
(joint 1) turns about ``(0, 0, +-1)``; its child link carries a second revolute joint (joint 2)
with a parallel axis, whose origin lies in the x-y plane at ``(L1, 0)`` of joint 1's frame; joint
2's child link carries a fixed joint to the tip link at ``(L2, 0)``. Joint names, ``L1``, ``L2``
and both joints' ``<limit lower upper velocity>`` come from the file. The origins may be offset
along z (links stacked above each other) but not rotated: a rotation would move the zero of
the planner's angles (``theta1`` from +x, ``theta2`` from link 1's extension).

An axis ``(0, 0, -1)`` turns the joint clockwise seen from +z: the planner's angle is then
``theta = -q`` for the joint's own position ``q``, kept as :attr:`ArmDescription.joint_signs`.
A ``continuous`` joint has the limits ``[-pi, pi]``. Anything else (a prismatic or a third
movable joint, a tilted axis, a rotated or out-of-plane origin, no path to the tip link) is
refused with :class:`UrdfError` naming the element.

Only the standard library's XML parser is used; nothing here knows of ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import xml.etree.ElementTree as ElementTree

#: Lengths (m) and angles (rad) closer to zero than this count as zero.
TOLERANCE = 1e-6

_MOVABLE = ('revolute', 'continuous', 'prismatic', 'planar', 'floating')


class UrdfError(ValueError):
    """The URDF is not a planar two-revolute chain; the message says which element and why."""


@dataclass(frozen=True)
class ArmDescription:
    """
    What a URDF says about a planar two-link arm, in the planner's conventions.

    :param joint_names: joint 1, joint 2 (as in the URDF, for joint_states and trajectories).
    :param link_lengths: ``(L1, L2)`` (m).
    :param joint_limits: ``((lower, upper), (lower, upper))`` (rad) of the planner's angles.
    :param max_velocity: per-joint velocity limits (rad/s) from the URDF.
    :param joint_signs: ``+1`` or ``-1`` per joint: planner angle = sign * URDF joint position.
    :param base_frame: the link joint 1 hangs from.
    :param tip_link: the end-effector link.
    """

    joint_names: tuple[str, str]
    link_lengths: tuple[float, float]
    joint_limits: tuple[tuple[float, float], tuple[float, float]]
    max_velocity: tuple[float, float]
    joint_signs: tuple[int, int]
    base_frame: str
    tip_link: str

    def summary(self) -> str:
        """One line for logs: names, lengths (m), limits (deg)."""
        limits = ', '.join(f'[{math.degrees(lo):.1f}, {math.degrees(hi):.1f}]'
                           for lo, hi in self.joint_limits)
        return (f'{self.joint_names[0]}, {self.joint_names[1]}: L = {self.link_lengths[0]:g}, '
                f'{self.link_lengths[1]:g} m, limits {limits} deg, tip {self.tip_link!r}')


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    element: ElementTree.Element


def parse_arm(urdf: str, base_frame: str, tip_link: str) -> ArmDescription:
    """
    Read a planar two-revolute chain from ``base_frame`` to ``tip_link`` out of URDF XML.

    :param urdf: the URDF document (as published on ``robot_description``).
    :param base_frame: the planning frame, where joint 1 must hang from.
    :param tip_link: the end-effector link.
    :return: the arm's description.
    :raises UrdfError: when the document is not XML, not a robot, or not such a chain.
    """
    try:
        root = ElementTree.fromstring(urdf)
    except ElementTree.ParseError as exc:
        raise UrdfError(f'robot_description is not valid XML: {exc}') from None
    if root.tag != 'robot':
        raise UrdfError(f'robot_description has <{root.tag}> at the top, not <robot>')
    joints = [_read_joint(element) for element in root.findall('joint')]
    by_child = {joint.child: joint for joint in joints}
    chain = _chain(by_child, base_frame, tip_link)
    movable = [joint for joint in chain if joint.kind != 'fixed']
    if len(movable) != 2 or any(joint.kind not in ('revolute', 'continuous') for joint in movable):
        kinds = ', '.join(f'{joint.name} ({joint.kind})' for joint in movable) or 'none'
        raise UrdfError(f'the chain {base_frame!r} -> {tip_link!r} must have exactly two revolute '
                        f'joints, it has: {kinds}')
    elsewhere = [joint.name for joint in joints if joint.kind in _MOVABLE and joint not in chain]
    if elsewhere:
        raise UrdfError(f"movable joints outside the arm's chain are not supported: "
                        f'{", ".join(elsewhere)}')
    first, second = movable
    if chain[0] is not first:
        raise UrdfError(f'joint {first.name!r} must hang directly from {base_frame!r}, not from '
                        f'{first.parent!r}')
    if chain[-1].kind != 'fixed' or chain[-1].parent != second.child or len(chain) != 3:
        raise UrdfError(f"{tip_link!r} must be attached to {second.name!r}'s child link "
                        f'{second.child!r} by one fixed joint')
    if second.parent != first.child:
        raise UrdfError(f"joint {second.name!r} must hang from {first.name!r}'s child link "
                        f'{first.child!r}')
    for joint in chain:
        _check_origin(joint)
    _check_in_plane(first, along_x=False)
    link_1 = _check_in_plane(second, along_x=True)
    link_2 = _check_in_plane(chain[-1], along_x=True)
    signs = (_axis_sign(first), _axis_sign(second))
    limits = []
    velocities = []
    for joint, sign in zip(movable, signs):
        lower, upper, velocity = _limits(joint)
        limits.append(tuple(sorted((sign * lower, sign * upper))))
        velocities.append(velocity)
    return ArmDescription(joint_names=(first.name, second.name), link_lengths=(link_1, link_2),
                          joint_limits=(limits[0], limits[1]),
                          max_velocity=(velocities[0], velocities[1]), joint_signs=signs,
                          base_frame=base_frame, tip_link=tip_link)


def _read_joint(element: ElementTree.Element) -> _Joint:
    name = element.get('name') or '<unnamed>'
    parent, child = element.find('parent'), element.find('child')
    if parent is None or child is None or not parent.get('link') or not child.get('link'):
        raise UrdfError(f'joint {name!r} needs <parent link=...> and <child link=...>')
    origin = element.find('origin')
    axis = element.find('axis')
    return _Joint(
        name=name, kind=element.get('type', ''), parent=parent.get('link', ''),
        child=child.get('link', ''),
        xyz=_vector(origin, 'xyz', name, (0.0, 0.0, 0.0)),
        rpy=_vector(origin, 'rpy', name, (0.0, 0.0, 0.0)),
        # URDF's default axis is (1, 0, 0): a joint without <axis> is tilted for a planar arm.
        axis=_vector(axis, 'xyz', name, (1.0, 0.0, 0.0)),
        element=element)


def _vector(element: ElementTree.Element | None, key: str, joint: str,
            default: tuple[float, float, float]) -> tuple[float, float, float]:
    if element is None or element.get(key) is None:
        return default
    try:
        values = tuple(float(text) for text in element.get(key, '').split())
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(value) for value in values):
        raise UrdfError(f'joint {joint!r}: {key}="{element.get(key)}" is not three finite '
                        f'numbers')
    return values  # type: ignore[return-value]


def _chain(by_child: dict[str, _Joint], base_frame: str, tip_link: str) -> list[_Joint]:
    """Joints from ``base_frame`` down to ``tip_link``, base first."""
    chain: list[_Joint] = []
    link = tip_link
    while link != base_frame:
        joint = by_child.get(link)
        if joint is None:
            where = (f'no joint has {tip_link!r} as its child' if link == tip_link
                     else f'{link!r} is not connected to {base_frame!r}')
            raise UrdfError(f'no chain from {base_frame!r} to tip link {tip_link!r}: {where}')
        if joint in chain or len(chain) > len(by_child):
            raise UrdfError(f'the joints above {tip_link!r} form a loop')
        chain.append(joint)
        link = joint.parent
    return chain[::-1]


def _check_origin(joint: _Joint) -> None:
    if any(abs(angle) > TOLERANCE for angle in joint.rpy):
        raise UrdfError(f'joint {joint.name!r}: its origin is rotated (rpy {joint.rpy}); the '
                        f'planar convention needs rpy = 0 0 0')


def _check_in_plane(joint: _Joint, along_x: bool) -> float:
    """Return the x offset of ``joint``'s origin; refuse a y offset (and any, unless along_x)."""
    x, y, _ = joint.xyz
    if abs(y) > TOLERANCE or (not along_x and abs(x) > TOLERANCE) or (along_x and x <= TOLERANCE):
        wanted = '(L, 0, z) with L > 0' if along_x else '(0, 0, z)'
        raise UrdfError(f'joint {joint.name!r}: origin xyz {joint.xyz} must be {wanted} in its '
                        f"parent's frame")
    return float(x)


def _axis_sign(joint: _Joint) -> int:
    norm = math.sqrt(sum(value * value for value in joint.axis))
    if norm < TOLERANCE:
        raise UrdfError(f'joint {joint.name!r}: axis {joint.axis} has no direction')
    x, y, z = (value / norm for value in joint.axis)
    if abs(x) > TOLERANCE or abs(y) > TOLERANCE:
        raise UrdfError(f'joint {joint.name!r}: axis {joint.axis} is tilted; a planar arm turns '
                        f'about (0, 0, 1) or (0, 0, -1)')
    return 1 if z > 0 else -1


def _limits(joint: _Joint) -> tuple[float, float, float]:
    """``(lower, upper, velocity)`` of a joint in its own positions (rad, rad/s)."""
    limit = joint.element.find('limit')
    if limit is None:
        raise UrdfError(f'joint {joint.name!r} has no <limit> (velocity is needed, and '
                        f'lower/upper for a revolute joint)')

    def number(key: str, default: float | None) -> float:
        text = limit.get(key)
        if text is None:
            if default is None:
                raise UrdfError(f'joint {joint.name!r}: <limit> has no {key}')
            return default
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise UrdfError(f'joint {joint.name!r}: <limit {key}="{text}"> is not a finite '
                            f'number')
        return value

    if joint.kind == 'continuous':
        lower, upper = -math.pi, math.pi
    else:
        lower, upper = number('lower', 0.0), number('upper', 0.0)
    velocity = number('velocity', None)
    if not lower < upper:
        raise UrdfError(f'joint {joint.name!r}: <limit lower="{lower:g}" upper="{upper:g}"> '
                        f'needs lower < upper')
    if velocity <= 0.0:
        raise UrdfError(f'joint {joint.name!r}: <limit velocity="{velocity:g}"> must be > 0')
    return lower, upper, velocity
