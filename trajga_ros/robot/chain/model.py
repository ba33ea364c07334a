"""
The kinematic model of a serial chain cut out of a URDF: planned joints, segments, link poses.

The chain runs from ``base_link`` (the planning frame) to ``tip_link``. Its planned joints
``0 .. n-1`` (revolute, continuous or prismatic, in chain order) split the robot into segments:
segment ``-1`` is everything rigid with the base, segment ``i`` everything that joint ``i``
moves and no later planned joint does. Every link below ``base_link`` (on the chain, or hanging
off it through fixed joints and joints held at a value, as gripper fingers do) is rigid in one
segment's frame, at a constant transform. Forward kinematics is then the product
``F_i = F_{i-1} @ P_i @ M_i(q_i)`` (``P_i`` the constant transform from segment ``i-1``'s frame
to joint ``i``'s, ``M_i`` the joint's rotation about, or translation along, its axis).

Continuous joints get the limits ``[-2 pi, 2 pi]`` (a whole turn either way; the URDF gives
none). A movable joint that is not planned is held at its ``fixed_joints`` value (0 when it has
none); a value given for a fixed joint is ignored (it cannot move). A mimic joint follows the
joint it mimics when that one is held; mimicking a planned joint is refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot.chain.urdf import Description, Geometry, Joint, MOVABLE, URDFError

FloatArray = NDArray[np.float64]

#: Limits (rad) given to a continuous joint: one whole turn either way.
CONTINUOUS_LIMIT = 2.0 * np.pi


@dataclass(frozen=True)
class LinkPart:
    """
    A link with collision geometry, rigid in one segment's frame.

    :param segment: ``-1`` (the base) or the index of the last planned joint that moves it.
    :param pose: 4x4 transform from the segment's frame to the link's frame (m).
    :param parent: the nearest link above it that has collision geometry ('' for none).
    """

    name: str
    segment: int
    pose: FloatArray
    geometry: tuple[Geometry, ...]
    parent: str


@dataclass(frozen=True)
class ChainModel:
    """
    A serial chain's kinematics and the links it carries (see the module docstring).

    :param joint_names: planned joints in chain order.
    :param prismatic: ``(n,)`` True where a joint translates (m), False where it rotates (rad).
    :param axes: ``(n, 3)`` unit axes, each in its joint's frame.
    :param offsets: ``(n, 4, 4)`` the transforms ``P_i`` (m).
    :param tip: 4x4 transform from the last segment's frame to ``tip_link``.
    :param limits: ``(n, 2)``; :param velocity: ``(n,)`` (inf where the URDF gives none).
    :param links: every link below the base with collision geometry.
    :param disabled: SRDF pairs never checked against each other.
    """

    name: str
    base_link: str
    tip_link: str
    joint_names: tuple[str, ...]
    prismatic: NDArray[np.bool_]
    axes: FloatArray
    offsets: FloatArray
    tip: FloatArray
    limits: FloatArray
    velocity: FloatArray
    links: tuple[LinkPart, ...]
    disabled: frozenset[frozenset[str]]

    @property
    def dof(self) -> int:
        """Number of planned joints."""
        return len(self.joint_names)

    def self_pairs(self) -> list[tuple[int, int]]:
        """
        Index pairs into :attr:`links` checked for self-collision.

        Every pair in different segments (a pair in one segment never moves relative to
        itself), not adjacent (one the other's :attr:`LinkPart.parent`) and not disabled.
        """
        pairs = []
        for i, first in enumerate(self.links):
            for j in range(i + 1, len(self.links)):
                second = self.links[j]
                if first.segment == second.segment or first.parent == second.name \
                        or second.parent == first.name \
                        or frozenset((first.name, second.name)) in self.disabled:
                    continue
                pairs.append((i, j))
        return pairs


def motion(joint: Joint, value: float) -> FloatArray:
    """Return the 4x4 motion ``M(q)`` of a joint at ``value`` (a rotation or translation)."""
    transform = np.eye(4)
    if joint.kind == 'prismatic':
        transform[:3, 3] = joint.axis * value
    elif joint.kind in ('revolute', 'continuous'):
        transform[:3, :3] = rotation(joint.axis, value)
    return transform


def rotation(axis: FloatArray, angle: float) -> FloatArray:
    """Rodrigues' formula: rotation by ``angle`` (rad) about the unit ``axis``."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _chain(description: Description, base_link: str, tip_link: str) -> list[Joint]:
    """List the joints from ``base_link`` down to ``tip_link``, in order."""
    for role, link in (('base_link', base_link), ('tip_link', tip_link)):
        if link not in description.links:
            raise URDFError(f'{role} {link!r} is not a link of the URDF '
                            f'{description.name!r}')
    carried = description.parent_joint()
    chain, link = [], tip_link
    while link != base_link:
        if link not in carried:
            raise URDFError(f'no chain from base_link {base_link!r} to tip_link {tip_link!r}: '
                            f'{tip_link!r} does not hang below {base_link!r}')
        joint = carried[link]
        if joint.kind in ('floating', 'planar'):
            raise URDFError(f'joint {joint.name!r} on the chain is {joint.kind}: only revolute, '
                            'continuous, prismatic and fixed joints can be planned')
        if joint.kind not in MOVABLE + ('fixed',):
            raise URDFError(f'joint {joint.name!r} has unknown type {joint.kind!r}')
        chain.append(joint)
        link = joint.parent
    return chain[::-1]


def _held_values(description: Description, planned: set[str],
                 fixed_joints: dict[str, float]) -> dict[str, float]:
    """Find the value each movable joint that is not planned is held at (mimic included)."""
    for name in fixed_joints:
        if name not in description.joints:
            raise URDFError(f'fixed_joints: unknown joint {name!r}')
        if name in planned:
            raise URDFError(f'fixed_joints: {name!r} is also a planned joint')
    values = {}
    for joint in description.joints.values():
        if joint.name in planned or joint.kind not in MOVABLE:
            continue
        if joint.mimic is not None and joint.name not in fixed_joints:
            source, multiplier, offset = joint.mimic
            if source in planned:
                raise URDFError(f'joint {joint.name!r} mimics the planned joint {source!r}: '
                                'not supported (hold it with fixed_joints, or plan neither)')
            value = multiplier * float(fixed_joints.get(source, 0.0)) + offset
        else:
            value = float(fixed_joints.get(joint.name, 0.0))
        if joint.kind != 'continuous' and not joint.lower - 1e-9 <= value <= joint.upper + 1e-9:
            raise URDFError(f'joint {joint.name!r} is held at {value} outside its limits '
                            f'[{joint.lower}, {joint.upper}]')
        values[joint.name] = value
    return values


def build(description: Description, base_link: str, tip_link: str,
          joints: list[str] | tuple[str, ...] | None = None,
          fixed_joints: dict[str, float] | None = None,
          disabled: set[frozenset[str]] | None = None) -> ChainModel:
    """
    Cut the chain ``base_link -> tip_link`` out of a description.

    :param joints: the planned joints (default: every movable joint of the chain, in order);
        each must lie on the chain; listed in another order, they are reordered (chain order).
    :param fixed_joints: values (rad or m) at which other movable joints are held.
    :raises URDFError: no chain to ``tip_link``, a floating or planar joint on it, an unknown
        link or joint, a planned joint off the chain, a held value outside its limits.
    """
    fixed_joints = dict(fixed_joints or {})
    chain = _chain(description, base_link, tip_link)
    on_chain = [joint.name for joint in chain if joint.kind in MOVABLE]
    wanted = on_chain if joints is None else list(joints)
    for name in wanted:
        if name not in description.joints:
            raise URDFError(f'joints: unknown joint {name!r}')
        if name not in on_chain:
            raise URDFError(f'joints: {name!r} is not a movable joint on the chain from '
                            f'{base_link!r} to {tip_link!r} ({", ".join(on_chain) or "none"})')
    if len(set(wanted)) != len(wanted):
        raise URDFError('joints: a joint is listed twice')
    planned = [name for name in on_chain if name in wanted]
    if not planned:
        raise URDFError(f'no movable joint to plan between {base_link!r} and {tip_link!r}')
    held = _held_values(description, set(planned), fixed_joints)
    index = {name: i for i, name in enumerate(planned)}
    offsets = np.zeros((len(planned), 4, 4))
    links: list[LinkPart] = []
    tip = np.eye(4)
    children: dict[str, list[Joint]] = {}
    for joint in description.joints.values():
        children.setdefault(joint.parent, []).append(joint)
    # Depth-first from the base: (link, segment, pose in the segment's frame, geometric parent).
    stack = [(base_link, -1, np.eye(4), '')]
    while stack:
        link, segment, pose, parent = stack.pop()
        geometry = tuple(description.links[link])
        if geometry:
            links.append(LinkPart(link, segment, pose, geometry, parent))
            parent = link
        if link == tip_link:
            tip = pose
        for joint in children.get(link, []):
            if joint.name in index:
                offsets[index[joint.name]] = pose @ joint.origin
                stack.append((joint.child, index[joint.name], np.eye(4), parent))
            else:
                value = held.get(joint.name, 0.0)
                stack.append((joint.child, segment, pose @ joint.origin @ motion(joint, value),
                              parent))
    picked = [description.joints[name] for name in planned]
    limits = np.array([[-CONTINUOUS_LIMIT, CONTINUOUS_LIMIT] if joint.kind == 'continuous'
                       else [joint.lower, joint.upper] for joint in picked])
    if np.any(limits[:, 0] > limits[:, 1]):
        raise URDFError('a planned joint has lower limit above upper limit')
    links.sort(key=lambda part: (part.segment, part.name))
    return ChainModel(description.name, base_link, tip_link, tuple(planned),
                      np.array([joint.kind == 'prismatic' for joint in picked]),
                      np.array([joint.axis for joint in picked]), offsets, tip, limits,
                      np.array([joint.velocity for joint in picked]), tuple(links),
                      frozenset(disabled or set()))
