"""
The messages ``trajga request`` sends for a chain: goals, collision objects, a point cloud.

No node here, only arrays in and messages out (tested without a graph):

- :func:`collision_objects`: every sphere, box and cylinder of a scene
  (:class:`trajga_ros.robot.obstacles.Obstacles`) as one ``trajga_interfaces/CollisionObject``
  (operation ADD, one primitive at the object's pose; ids ``<scene>/box_0`` and so on, so that
  sending the scene again replaces its objects); shape_msgs/SolidPrimitive's dimensions:
  BOX ``[x, y, z]`` (full sizes), SPHERE ``[radius]``, CYLINDER ``[height, radius]``;
- :func:`point_cloud`: an ``(n, 3)`` array as a ``sensor_msgs/PointCloud2`` with fields x, y, z
  (FLOAT32, little-endian, offsets 0, 4, 8, point_step 12), one row (height 1);
- :func:`apply_chain_goal`: a joint goal (``goal_joints``), or a pose goal with
  ``position_only``, and the scene's points (``obstacles``), into a PlanTrajectory goal.

Rotation matrices become quaternions by Shepperd's method (Shepperd 1978, "Quaternion from
rotation matrix", J. Guidance and Control 1(3)), the inverse of
:func:`trajga_ros.io.chain_scenario.rotation_matrix`.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import Point, Pose
import numpy as np
from numpy.typing import ArrayLike, NDArray
from sensor_msgs.msg import JointState, PointCloud2, PointField
from shape_msgs.msg import SolidPrimitive
from trajga_interfaces.msg import CollisionObject
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.ros.client.chain_inputs import ChainRequest

FloatArray = NDArray[np.float64]

#: The cloud's fields: name, byte offset (FLOAT32 each, little-endian).
CLOUD_FIELDS = (('x', 0), ('y', 4), ('z', 8))
#: Bytes per point of the cloud.
POINT_STEP = 12


def quaternion_from_matrix(rotation: ArrayLike) -> FloatArray:
    """
    Return the unit quaternion ``(qx, qy, qz, qw)`` of a rotation matrix (Shepperd's method).

    The largest of ``4 qw^2 = 1 + trace`` and ``4 qi^2 = 1 + 2 R_ii - trace`` is taken first,
    so no division is by a small number; ``qw >= 0``.
    """
    r = np.asarray(rotation, dtype=float)
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    candidates = [trace, r[0, 0], r[1, 1], r[2, 2]]
    k = int(np.argmax(candidates))
    if k == 0:
        w = 0.5 * np.sqrt(1.0 + trace)
        q = np.array([(r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w),
                      (r[1, 0] - r[0, 1]) / (4 * w), w])
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        qi = 0.5 * np.sqrt(max(1.0 + 2.0 * r[i, i] - trace, 0.0))
        q = np.zeros(4)
        q[i] = qi
        q[j] = (r[j, i] + r[i, j]) / (4 * qi)
        q[m] = (r[m, i] + r[i, m]) / (4 * qi)
        q[3] = (r[m, j] - r[j, m]) / (4 * qi)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0.0 else q


def pose(position: ArrayLike, orientation: ArrayLike = (0.0, 0.0, 0.0, 1.0)) -> Pose:
    """Build a ``geometry_msgs/Pose`` from a position (m) and a quaternion (x, y, z, w)."""
    msg = Pose()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in position)
    (msg.orientation.x, msg.orientation.y, msg.orientation.z,
     msg.orientation.w) = (float(v) for v in orientation)
    return msg


def _object(object_id: str, frame_id: str, kind: int, dimensions: list[float],
            where: Pose) -> CollisionObject:
    msg = CollisionObject()
    msg.header.frame_id = frame_id
    msg.id = object_id
    msg.operation = CollisionObject.ADD
    msg.pose = where
    msg.primitives = [SolidPrimitive(type=kind, dimensions=[float(d) for d in dimensions])]
    msg.primitive_poses = [pose((0.0, 0.0, 0.0))]
    return msg


def collision_objects(obstacles: Obstacles, frame_id: str,
                      prefix: str = 'scene') -> list[CollisionObject]:
    """
    Turn a scene's solids into collision objects (ADD), one per obstacle (m, in ``frame_id``).

    Points are not solids: they go into a goal's ``obstacles`` (:func:`goal_points`).
    """
    objects = []
    for i, (center, radius) in enumerate(zip(obstacles.sphere_centers, obstacles.sphere_radii)):
        objects.append(_object(f'{prefix}/sphere_{i}', frame_id, SolidPrimitive.SPHERE,
                               [radius], pose(center)))
    for i, (center, half, rotation) in enumerate(zip(
            obstacles.box_centers, obstacles.box_half_sizes, obstacles.box_rotations)):
        objects.append(_object(f'{prefix}/box_{i}', frame_id, SolidPrimitive.BOX,
                               list(2.0 * half), pose(center, quaternion_from_matrix(rotation))))
    for i, (center, radius, half, rotation) in enumerate(zip(
            obstacles.cylinder_centers, obstacles.cylinder_radii,
            obstacles.cylinder_half_lengths, obstacles.cylinder_rotations)):
        objects.append(_object(f'{prefix}/cylinder_{i}', frame_id, SolidPrimitive.CYLINDER,
                               [2.0 * half, radius],
                               pose(center, quaternion_from_matrix(rotation))))
    return objects


def goal_points(obstacles: Obstacles) -> list[Point]:
    """Return a scene's point obstacles as ``geometry_msgs/Point`` (m)."""
    return [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in obstacles.points]


def point_cloud(points: ArrayLike, frame_id: str, stamp: Any = None) -> PointCloud2:
    """
    Pack ``(n, 3)`` points (m) into an unorganised ``PointCloud2`` of x, y, z FLOAT32 fields.

    ``is_dense`` is False when a point has a NaN coordinate (a missing return).
    """
    xyz = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3), dtype='<f4')
    msg = PointCloud2()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.height, msg.width = 1, len(xyz)
    msg.fields = [PointField(name=name, offset=offset, datatype=PointField.FLOAT32, count=1)
                  for name, offset in CLOUD_FIELDS]
    msg.is_bigendian = False
    msg.point_step = POINT_STEP
    msg.row_step = POINT_STEP * len(xyz)
    msg.data = xyz.tobytes()
    msg.is_dense = bool(np.isfinite(xyz).all())
    return msg


def cloud_points(msg: PointCloud2) -> FloatArray:
    """Read back the points (m) of a cloud built by :func:`point_cloud`, shape ``(n, 3)``."""
    return np.frombuffer(bytes(msg.data), dtype='<f4').reshape(-1, 3).astype(float)


def joint_state(names: tuple[str, ...] | list[str], values: ArrayLike) -> JointState:
    """Build the ``JointState`` of a joint goal: names and positions (rad or m)."""
    return JointState(name=list(names), position=[float(v) for v in values])


def apply_chain_goal(goal: Any, request: ChainRequest,
                     joint_names: tuple[str, ...] | None = None) -> Any:
    """
    Put a chain request into a ``PlanTrajectory`` goal (or ``ComputeTrajectory`` request).

    :param joint_names: the names of ``request.joints`` (default: ``request.joint_names``).
    :raises ValueError: for a joint goal without names, or with as many names as values not.
    :return: ``goal``, changed in place.
    """
    if request.joints is not None:
        names = joint_names or request.joint_names
        if not names or len(names) != len(request.joints):
            raise ValueError(f'a joint goal of {len(request.joints)} values needs as many '
                             f'joint names, got {list(names or [])}')
        goal.goal_joints = joint_state(names, request.joints)
    elif request.position is not None:
        orientation = request.orientation if request.orientation is not None \
            else (0.0, 0.0, 0.0, 1.0)
        goal.goal.header.frame_id = request.frame_id
        goal.goal.pose = pose(request.position, orientation)
        goal.position_only = request.position_only
    if request.obstacles is not None:
        goal.obstacles = list(goal.obstacles) + goal_points(request.obstacles)
    return goal
