"""
A URDF (and SRDF) read into plain records: links, joints, collision elements.

Only what a collision-checked serial chain needs: every ``<joint>`` (type, parent, child,
``<origin xyz rpy>``, ``<axis>``, ``<limit>``, ``<mimic>``), every link's ``<collision>``
elements (``<mesh filename scale>``, ``<box size>``, ``<cylinder radius length>``,
``<sphere radius>``, each with its ``<origin>``) and the SRDF's ``<disable_collisions>`` pairs.
The parser is :mod:`xml.etree.ElementTree` (the URDF specification,
http://wiki.ros.org/urdf/XML); meshes are read with ``trimesh``. Lengths in metres, angles in
radians. Mesh filenames are resolved relative to the URDF file, as ``file://`` absolute paths,
or as ``package://NAME/...`` through the ament index.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
import xml.etree.ElementTree as ElementTree

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Joint types a planned chain may move along.
MOVABLE = ('revolute', 'continuous', 'prismatic')


class URDFError(ValueError):
    """A URDF, SRDF or chain request that cannot be modelled; the message says why."""


@dataclass(frozen=True)
class Geometry:
    """
    One ``<collision>`` element of a link, in the link's frame.

    :param kind: ``'mesh'``, ``'box'``, ``'cylinder'`` or ``'sphere'``.
    :param origin: 4x4 homogeneous transform from the link frame to the element (m).
    :param size: box: full sizes ``(sx, sy, sz)``; cylinder: ``(radius, length)``; sphere:
        ``(radius,)``; mesh: the scale ``(x, y, z)`` (m).
    :param filename: the mesh file's resolved path (mesh only).
    """

    kind: str
    origin: FloatArray
    size: tuple[float, ...]
    filename: str = ''


@dataclass(frozen=True)
class Joint:
    """
    One ``<joint>``: the transform parent -> child is ``origin @ motion(q)``.

    :param axis: unit axis in the joint frame.
    :param lower: lower position limit (rad or m); ``-inf`` for a continuous joint.
    :param upper: upper position limit; ``+inf`` for a continuous joint.
    :param velocity: velocity limit (rad/s or m/s); ``inf`` when the URDF gives none.
    :param mimic: ``(joint, multiplier, offset)`` or None.
    """

    name: str
    kind: str
    parent: str
    child: str
    origin: FloatArray
    axis: FloatArray
    lower: float = -np.inf
    upper: float = np.inf
    velocity: float = np.inf
    mimic: tuple[str, float, float] | None = None


@dataclass
class Description:
    """A robot description: its links' collision geometry and its joints (by name)."""

    name: str
    links: dict[str, list[Geometry]] = field(default_factory=dict)
    joints: dict[str, Joint] = field(default_factory=dict)

    def parent_joint(self) -> dict[str, Joint]:
        """Map each child link to the joint that carries it."""
        return {joint.child: joint for joint in self.joints.values()}


def rpy_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """Rotation matrix of URDF fixed-axis roll, pitch, yaw (rad): ``Rz Ry Rx``."""
    cr, sr, cp, sp, cy, sy = (np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch),
                              np.cos(yaw), np.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _floats(text: str | None, count: int, what: str, default: str) -> tuple[float, ...]:
    """Parse ``count`` whitespace-separated numbers of attribute ``what``."""
    parts = (default if text is None else text).split()
    try:
        values = tuple(float(part) for part in parts)
    except ValueError:
        raise URDFError(f'{what}: {text!r} is not a list of numbers') from None
    if len(values) != count or not all(np.isfinite(values)):
        raise URDFError(f'{what}: expected {count} finite numbers, got {text!r}')
    return values


def _origin(element: ElementTree.Element | None, what: str) -> FloatArray:
    """Return the 4x4 transform of an ``<origin xyz rpy>`` child (identity when absent)."""
    transform = np.eye(4)
    if element is None:
        return transform
    transform[:3, 3] = _floats(element.get('xyz'), 3, f'{what} origin xyz', '0 0 0')
    transform[:3, :3] = rpy_matrix(*_floats(element.get('rpy'), 3, f'{what} origin rpy',
                                            '0 0 0'))
    return transform


def resolve_mesh(filename: str, directory: str | None) -> str:
    """
    Resolve a URDF mesh filename to a path on this machine.

    :param directory: the URDF file's directory (relative names are resolved against it), or
        None when the URDF came as a string (then relative names are refused).
    :raises URDFError: when ``package://`` cannot be resolved or a relative name has no base.
    """
    if filename.startswith('file://'):
        return filename[len('file://'):]
    if filename.startswith('package://'):
        package, _, rest = filename[len('package://'):].partition('/')
        try:
            from ament_index_python.packages import get_package_share_directory
        except ImportError:
            raise URDFError(f'mesh {filename!r}: package:// needs the ament index '
                            '(ament_index_python), which is not installed') from None
        try:
            return os.path.join(get_package_share_directory(package), rest)
        except Exception as error:  # noqa: BLE001 - PackageNotFoundError and lookup errors
            raise URDFError(f'mesh {filename!r}: package {package!r} is not in the ament '
                            f'index ({error})') from None
    if os.path.isabs(filename):
        return filename
    if directory is None:
        raise URDFError(f'mesh {filename!r} is relative but the URDF was given as a string: '
                        'use an absolute, file:// or package:// name')
    return os.path.normpath(os.path.join(directory, filename))


def _geometry(element: ElementTree.Element, link: str, directory: str | None) -> Geometry:
    """One ``<collision>`` element of ``link``."""
    what = f'link {link!r} collision'
    origin = _origin(element.find('origin'), what)
    shape = element.find('geometry')
    children = [] if shape is None else list(shape)
    if len(children) != 1:
        raise URDFError(f'{what}: <geometry> must hold exactly one shape')
    item = children[0]
    if item.tag == 'mesh':
        name = item.get('filename')
        if not name:
            raise URDFError(f'{what}: <mesh> has no filename')
        scale = _floats(item.get('scale'), 3, f'{what} mesh scale', '1 1 1')
        return Geometry('mesh', origin, scale, resolve_mesh(name, directory))
    if item.tag == 'box':
        size = _floats(item.get('size'), 3, f'{what} box size', '')
    elif item.tag == 'cylinder':
        size = (_floats(item.get('radius'), 1, f'{what} cylinder radius', '')[0],
                _floats(item.get('length'), 1, f'{what} cylinder length', '')[0])
    elif item.tag == 'sphere':
        size = _floats(item.get('radius'), 1, f'{what} sphere radius', '')
    else:
        raise URDFError(f'{what}: unknown geometry <{item.tag}>')
    if min(size) < 0.0:
        raise URDFError(f'{what}: negative size {size}')
    return Geometry(item.tag, origin, size)


def _joint(element: ElementTree.Element) -> Joint:
    """One ``<joint>`` element."""
    name = element.get('name') or ''
    kind = element.get('type') or ''
    what = f'joint {name!r}'
    parent, child = element.find('parent'), element.find('child')
    if not name or parent is None or child is None or not parent.get('link') \
            or not child.get('link'):
        raise URDFError(f'{what}: needs a name, <parent link> and <child link>')
    axis = np.array(_floats(element.find('axis').get('xyz') if element.find('axis') is not None
                            else None, 3, f'{what} axis', '1 0 0'))
    norm = float(np.linalg.norm(axis))
    if kind in MOVABLE and norm < 1e-12:
        raise URDFError(f'{what}: zero axis')
    axis = axis / norm if norm > 0 else axis
    lower, upper, velocity = -np.inf, np.inf, np.inf
    limit = element.find('limit')
    if limit is not None:
        velocity = float(limit.get('velocity', 'inf'))
        if kind != 'continuous':
            lower, upper = float(limit.get('lower', '0')), float(limit.get('upper', '0'))
    if kind in ('revolute', 'prismatic') and limit is None:
        raise URDFError(f'{what}: a {kind} joint needs <limit>')
    mimic = None
    tag = element.find('mimic')
    if tag is not None:
        mimic = (tag.get('joint') or '', float(tag.get('multiplier', '1')),
                 float(tag.get('offset', '0')))
    return Joint(name, kind, parent.get('link'), child.get('link'),
                 _origin(element.find('origin'), what), axis, lower, upper, velocity, mimic)


def _root(source: str, what: str) -> tuple[ElementTree.Element, str | None]:
    """Parse ``source`` (a path or an XML string); return its root and directory."""
    directory = None
    text = source
    if not source.lstrip().startswith('<'):
        if not os.path.isfile(source):
            raise URDFError(f'{what} {source!r}: no such file')
        directory = os.path.dirname(os.path.abspath(source))
        with open(source, encoding='utf-8') as stream:
            text = stream.read()
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise URDFError(f'{what}: not well-formed XML ({error})') from None
    if root.tag != 'robot':
        raise URDFError(f'{what}: the root element is <{root.tag}>, not <robot>')
    return root, directory


def read_urdf(source: str) -> Description:
    """
    Read a URDF from a file path or an XML string.

    :raises URDFError: on malformed XML, a joint without parent or child, a link carried by
        two joints, or a mesh name that cannot be resolved.
    """
    root, directory = _root(source, 'URDF')
    description = Description(root.get('name') or 'robot')
    for link in root.findall('link'):
        name = link.get('name')
        if not name:
            raise URDFError('URDF: a <link> without a name')
        description.links[name] = [_geometry(item, name, directory)
                                   for item in link.findall('collision')]
    children = set()
    for element in root.findall('joint'):
        joint = _joint(element)
        for link in (joint.parent, joint.child):
            if link not in description.links:
                raise URDFError(f'joint {joint.name!r}: unknown link {link!r}')
        if joint.child in children:
            raise URDFError(f'link {joint.child!r} is the child of two joints (a closed loop)')
        children.add(joint.child)
        description.joints[joint.name] = joint
    return description


def read_srdf_disabled(source: str | None) -> set[frozenset[str]]:
    """
    Read the SRDF's ``<disable_collisions link1 link2>`` pairs (a file path or an XML string).

    :return: a set of two-link frozensets; empty for None.
    """
    if source is None:
        return set()
    root, _ = _root(source, 'SRDF')
    pairs = set()
    for element in root.iter('disable_collisions'):
        first, second = element.get('link1'), element.get('link2')
        if first and second:
            pairs.add(frozenset((first, second)))
    return pairs
