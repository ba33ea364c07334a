"""
Scene messages to the core's arrays: ``CollisionObject`` to obstacles, ``PointCloud2`` to points.

Both are read in the planning frame only: a header frame other than ``''`` (the planning frame)
or the planning frame itself is refused (there is no tf lookup), like the poses of
:mod:`~trajga_ros.ros.requests.request`. A collision object's primitive ``i`` is placed by
``pose`` composed with ``primitive_poses[i]`` (``T = T_pose T_primitive``: rotation
``R_pose R_primitive``, centre ``t_pose + R_pose t_primitive``), quaternions normalised;
BOX has dimensions ``[x, y, z]`` (full sizes), SPHERE ``[radius]``, CYLINDER ``[height,
radius]`` with its axis along the local z (shape_msgs/SolidPrimitive). A cloud's ``x``, ``y``,
``z`` fields (FLOAT32, or FLOAT64) are read in place by a numpy view over ``data`` with the
cloud's ``point_step`` and ``row_step`` (any offsets and padding, organised or not, either byte
order); points with a NaN or infinite coordinate are dropped. Functions raise ``ValueError``
with a reason a user can act on. No node and no graph here: unit-tested without one.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from geometry_msgs.msg import Pose
import numpy as np
from numpy.typing import NDArray
from sensor_msgs.msg import PointCloud2, PointField
from shape_msgs.msg import SolidPrimitive
from trajga_interfaces.msg import CollisionObject
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]

#: Dimensions of each supported primitive, in shape_msgs/SolidPrimitive's order.
DIMENSIONS = {SolidPrimitive.BOX: ('x', 'y', 'z'), SolidPrimitive.SPHERE: ('radius',),
              SolidPrimitive.CYLINDER: ('height', 'radius')}
PRIMITIVE_NAMES = {SolidPrimitive.BOX: 'BOX', SolidPrimitive.SPHERE: 'SPHERE',
                   SolidPrimitive.CYLINDER: 'CYLINDER', SolidPrimitive.CONE: 'CONE',
                   SolidPrimitive.PRISM: 'PRISM'}
#: PointField datatypes a coordinate may have, as numpy types (little-endian spelling).
COORDINATE_TYPES = {PointField.FLOAT32: 'f4', PointField.FLOAT64: 'f8'}


def check_frame(frame_id: str, planning_frame: str, what: str) -> None:
    """
    Accept a header frame that is ``''`` or the planning frame (a leading ``/`` is ignored).

    :param what: the message's name in the error, e.g. ``collision object 'table'``.
    :raises ValueError: for any other frame.
    """
    frame = frame_id.strip().lstrip('/')
    if frame and frame != planning_frame:
        raise ValueError(f'{what} is in frame {frame!r} but the planner plans in '
                         f'{planning_frame!r} (there is no tf lookup: send it in the '
                         f'planning frame)')


def pose_transform(pose: Pose, what: str) -> tuple[FloatArray, FloatArray]:
    """
    Read a pose as a rotation matrix ``(3, 3)`` and a translation ``(3,)`` (m).

    The quaternion ``(x, y, z, w)`` is normalised (Hamilton convention).

    :raises ValueError: for a non-finite field or a zero quaternion.
    """
    p, o = pose.position, pose.orientation
    values = [p.x, p.y, p.z, o.x, o.y, o.z, o.w]
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f'{what} has a non-finite value (NaN or inf): position '
                         f'({p.x}, {p.y}, {p.z}), orientation ({o.x}, {o.y}, {o.z}, {o.w})')
    q = np.array(values[3:])
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        raise ValueError(f'{what} has a zero quaternion (orientation w = 1 is no rotation)')
    x, y, z, w = q / norm
    rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return rotation, np.array(values[:3])


def _sizes(primitive: SolidPrimitive, what: str) -> FloatArray:
    """Read the primitive's dimensions (m), checked against its type."""
    names = DIMENSIONS.get(primitive.type)
    if names is None:
        name = PRIMITIVE_NAMES.get(primitive.type, f'type {primitive.type}')
        raise ValueError(f'{what} is a {name}, which the planner does not support (BOX, '
                         f'SPHERE and CYLINDER are)')
    sizes = np.asarray(primitive.dimensions, dtype=float)
    kind = PRIMITIVE_NAMES[primitive.type]
    if len(sizes) != len(names):
        raise ValueError(f'{what} is a {kind} with {len(sizes)} dimensions, expected '
                         f'{len(names)} ({", ".join(names)})')
    if not np.all(np.isfinite(sizes) & (sizes > 0.0)):
        raise ValueError(f'{what} is a {kind} whose dimensions ({", ".join(names)}) = '
                         f'{sizes.tolist()} m are not all positive numbers')
    return sizes


def collision_object_obstacles(msg: CollisionObject, planning_frame: str) -> Obstacles:
    """
    Read an ADD collision object's primitives as obstacles in the planning frame (m).

    :raises ValueError: for another frame, no primitives, a primitive count other than the
        pose count, an unsupported type (CONE, PRISM, ...), wrong, non-positive or NaN
        dimensions, or a non-finite pose or zero quaternion.
    """
    what = f'collision object {msg.id!r}'
    check_frame(msg.header.frame_id, planning_frame, what)
    if len(msg.primitives) != len(msg.primitive_poses):
        raise ValueError(f'{what} has {len(msg.primitives)} primitives but '
                         f'{len(msg.primitive_poses)} primitive_poses (one per primitive)')
    if not msg.primitives:
        raise ValueError(f'{what} has no primitives to add')
    object_rotation, object_origin = pose_transform(msg.pose, f'{what} pose')
    solids: dict[int, list[tuple[FloatArray, FloatArray, FloatArray]]] = {
        kind: [] for kind in DIMENSIONS}
    for i, (primitive, pose) in enumerate(zip(msg.primitives, msg.primitive_poses)):
        part = f'{what} primitive {i}'
        sizes = _sizes(primitive, part)
        rotation, origin = pose_transform(pose, f'{part} pose')
        solids[primitive.type].append((object_origin + object_rotation @ origin,
                                       object_rotation @ rotation, sizes))

    def stack(kind: int, item: int, shape: tuple[int, ...]) -> FloatArray:
        return np.array([solid[item] for solid in solids[kind]],
                        dtype=float).reshape((-1,) + shape)

    boxes, spheres, cylinders = (stack(kind, 2, (len(DIMENSIONS[kind]),))
                                 for kind in (SolidPrimitive.BOX, SolidPrimitive.SPHERE,
                                              SolidPrimitive.CYLINDER))
    return Obstacles(
        sphere_centers=stack(SolidPrimitive.SPHERE, 0, (3,)), sphere_radii=spheres[:, 0],
        box_centers=stack(SolidPrimitive.BOX, 0, (3,)), box_half_sizes=boxes / 2.0,
        box_rotations=stack(SolidPrimitive.BOX, 1, (3, 3)),
        cylinder_centers=stack(SolidPrimitive.CYLINDER, 0, (3,)),
        cylinder_radii=cylinders[:, 1], cylinder_half_lengths=cylinders[:, 0] / 2.0,
        cylinder_rotations=stack(SolidPrimitive.CYLINDER, 1, (3, 3)))


def same_obstacles(a: Obstacles, b: Obstacles) -> bool:
    """Tell whether two obstacle sets have equal arrays."""
    return all(np.array_equal(getattr(a, name), getattr(b, name))
               for name in a.__dataclass_fields__)


def apply_collision_object(objects: dict[str, Obstacles], msg: CollisionObject,
                           planning_frame: str) -> bool:
    """
    Apply one ADD or REMOVE to ``objects`` (by id, in place).

    :return: whether ``objects`` changed (an ADD equal to the stored object, a REMOVE of an
        unknown id are no change).
    :raises ValueError: for a malformed ADD or an unknown operation; ``objects`` is untouched.
    """
    operation = msg.operation
    if operation == CollisionObject.REMOVE:
        if msg.id == '':
            changed = bool(objects)
            objects.clear()
            return changed
        return objects.pop(msg.id, None) is not None
    if operation != CollisionObject.ADD:
        raise ValueError(f'collision object {msg.id!r} has operation {operation!r}: ADD (0) '
                         f'and REMOVE (1) are supported')
    if msg.id == '':
        raise ValueError('a collision object to ADD needs a non-empty id')
    obstacles = collision_object_obstacles(msg, planning_frame)
    previous = objects.get(msg.id)
    objects[msg.id] = obstacles
    return previous is None or not same_obstacles(previous, obstacles)


@dataclass(frozen=True)
class CloudPoints:
    """
    A cloud's finite points in the planning frame.

    :ivar points: ``(n, 3)`` (m), float64 (a transposed view of ``(3, n)`` rows: each
        coordinate contiguous); :ivar dropped: points with a NaN or infinite coordinate.
    """

    points: FloatArray
    dropped: int


def _coordinate_dtype(msg: PointCloud2) -> np.dtype:
    """Build the structured dtype of one point: x, y, z at their offsets, itemsize point_step."""
    fields = {field.name: field for field in msg.fields}
    missing = [name for name in 'xyz' if name not in fields]
    if missing:
        raise ValueError(f'the point cloud has no field(s) {missing} (it has '
                         f'{sorted(fields)}): x, y and z are needed')
    order = '>' if msg.is_bigendian else '<'
    formats = []
    for name in 'xyz':
        field = fields[name]
        code = COORDINATE_TYPES.get(field.datatype)
        if code is None or field.count > 1:
            raise ValueError(f'the point cloud field {name!r} has datatype {field.datatype} '
                             f'and count {field.count}: one FLOAT32 (7) or FLOAT64 (8) is '
                             f'needed')
        if field.offset + int(code[1]) > msg.point_step:
            raise ValueError(f'the point cloud field {name!r} at offset {field.offset} does '
                             f'not fit in point_step {msg.point_step}')
        formats.append(order + code)
    return np.dtype({'names': ['x', 'y', 'z'], 'formats': formats,
                     'offsets': [fields[name].offset for name in 'xyz'],
                     'itemsize': msg.point_step})


def point_cloud_points(msg: PointCloud2, planning_frame: str) -> CloudPoints:
    """
    Read a ``PointCloud2``'s finite x, y, z (m) in the planning frame, row by row.

    :raises ValueError: for another frame, missing or non-float x/y/z fields, a field beyond
        ``point_step``, a ``row_step`` shorter than a row, or ``data`` shorter than the layout.
    """
    check_frame(msg.header.frame_id, planning_frame, 'the point cloud')
    dtype = _coordinate_dtype(msg)
    height, width = int(msg.height), int(msg.width)
    if height * width == 0:
        return CloudPoints(np.zeros((0, 3)), 0)
    if msg.row_step < width * msg.point_step:
        raise ValueError(f'the point cloud has row_step {msg.row_step} but {width} points '
                         f'of point_step {msg.point_step} per row')
    data = np.frombuffer(msg.data, dtype=np.uint8)
    needed = (height - 1) * msg.row_step + width * msg.point_step
    if len(data) < needed:
        raise ValueError(f'the point cloud has {len(data)} bytes of data but its layout '
                         f'({height} x {width}, point_step {msg.point_step}, row_step '
                         f'{msg.row_step}) needs {needed}')
    # A view with the cloud's own strides: no copy until the columns are gathered below.
    view = np.ndarray((height, width), dtype=dtype, buffer=data,
                      strides=(msg.row_step, msg.point_step))
    # One strided read per coordinate into contiguous rows; the points are their transpose.
    rows = np.empty((3, height, width))
    for row, name in zip(rows, 'xyz'):
        row[...] = view[name]
    rows = rows.reshape(3, height * width)
    finite = np.isfinite(rows[0]) & np.isfinite(rows[1]) & np.isfinite(rows[2])
    kept = int(np.count_nonzero(finite))
    if kept < height * width:
        # Row by row: a 2-D boolean index is four times slower.
        finite_rows = np.empty((3, kept))
        for row, out in zip(rows, finite_rows):
            np.compress(finite, row, out=out)
        rows = finite_rows
    points = rows.T
    return CloudPoints(points, height * width - kept)
