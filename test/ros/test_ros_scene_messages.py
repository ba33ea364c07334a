"""
Scene messages read into the planning frame (trajga_ros.ros.messages.scene), without a graph.

Clouds are built byte by byte from numpy structured arrays with odd offsets, padding in every
point and at the end of every row, organised and not, both byte orders; collision objects with
every primitive and composed poses, against rotations computed here independently (axis-angle).
"""

from __future__ import annotations

import array
import math

from geometry_msgs.msg import Pose
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2, PointField
from shape_msgs.msg import SolidPrimitive
from trajga_interfaces.msg import CollisionObject
from trajga_ros.ros.messages.cloud_cdr import read_point_cloud
from trajga_ros.ros.messages.scene import collision_object_obstacles, point_cloud_points

FRAME = 'base_link'


def cloud_message(xyz: np.ndarray, *, height: int = 1, offsets: tuple[int, int, int] = (0, 4, 8),
                  point_step: int = 16, row_padding: int = 0, big_endian: bool = False,
                  datatype: int = PointField.FLOAT32, names: str = 'xyz',
                  frame: str = FRAME) -> PointCloud2:
    """Build a PointCloud2 of ``xyz`` (n, 3) with the layout asked for."""
    n = len(xyz)
    width = n // height
    code = ('>' if big_endian else '<') + ('f4' if datatype == PointField.FLOAT32 else 'f8')
    row_step = width * point_step + row_padding
    data = np.full(height * row_step, 0xAB, dtype=np.uint8)  # garbage in the padding
    rows = data.reshape(height, row_step)[:, :width * point_step].reshape(height, width,
                                                                          point_step)
    for column, offset in enumerate(offsets):
        size = np.dtype(code).itemsize
        values = xyz[:, column].reshape(height, width).astype(code)
        rows[:, :, offset:offset + size] = values.view(np.uint8).reshape(height, width, size)
    msg = PointCloud2(height=height, width=width, point_step=point_step, row_step=row_step,
                      is_bigendian=big_endian, is_dense=False)
    msg.header.frame_id = frame
    msg.fields = [PointField(name=name, offset=offset, datatype=datatype, count=1)
                  for name, offset in zip(names, offsets)]
    msg.fields.append(PointField(name='intensity', offset=max(offsets) + 4,
                                 datatype=PointField.UINT8, count=1))
    msg.data = array.array('B', data.tobytes())
    return msg


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), height=st.sampled_from([1, 2, 3, 5]),
       width=st.integers(0, 40), layout=st.sampled_from([((0, 4, 8), 12), ((1, 5, 9), 13),
                                                         ((8, 0, 20), 28), ((3, 11, 17), 32)]),
       row_padding=st.sampled_from([0, 1, 7]), big_endian=st.booleans(),
       nan_fraction=st.sampled_from([0.0, 0.3]))
def test_cloud_layouts_are_read_exactly(seed: int, height: int, width: int, layout: tuple,
                                       row_padding: int, big_endian: bool,
                                       nan_fraction: float) -> None:
    rng = np.random.default_rng(seed)
    offsets, point_step = layout
    xyz = rng.uniform(-5.0, 5.0, (height * width, 3)).astype(np.float32)
    xyz[rng.random(len(xyz)) < nan_fraction, rng.integers(0, 3)] = np.nan
    msg = cloud_message(xyz, height=height, offsets=offsets, point_step=point_step,
                        row_padding=row_padding, big_endian=big_endian)
    read = point_cloud_points(msg, FRAME)
    finite = np.all(np.isfinite(xyz), axis=1)
    assert read.points.dtype == np.float64
    np.testing.assert_array_equal(read.points, xyz[finite].astype(np.float64))
    assert read.dropped == int(np.count_nonzero(~finite))


def test_float64_fields_and_an_empty_frame_are_read() -> None:
    xyz = np.array([[0.1, 0.2, 0.3], [1e-3, -2.0, np.inf]])
    msg = cloud_message(xyz, offsets=(0, 8, 16), point_step=24, datatype=PointField.FLOAT64,
                        frame='')
    read = point_cloud_points(msg, FRAME)
    assert read.points.tolist() == [[0.1, 0.2, 0.3]] and read.dropped == 1


@pytest.mark.parametrize('change, message', [
    ({'names': 'xyw'}, r"no field\(s\) \['z'\]"),
    ({'frame': 'camera_link'}, "frame 'camera_link'"),
])
def test_bad_clouds_are_refused_with_a_reason(change: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        point_cloud_points(cloud_message(np.zeros((4, 3)), **change), FRAME)


def test_a_cloud_with_integer_coordinates_or_a_bad_layout_is_refused() -> None:
    msg = cloud_message(np.zeros((4, 3)))
    msg.fields[1].datatype = PointField.INT32
    with pytest.raises(ValueError, match="field 'y' has datatype 5"):
        point_cloud_points(msg, FRAME)
    msg = cloud_message(np.zeros((4, 3)))
    msg.data = msg.data[:-1]
    with pytest.raises(ValueError, match='bytes of data'):
        point_cloud_points(msg, FRAME)
    msg = cloud_message(np.zeros((4, 3)))
    msg.fields[2].offset = 14
    with pytest.raises(ValueError, match="field 'z' at offset 14 does not fit in point_step 16"):
        point_cloud_points(msg, FRAME)
    msg = cloud_message(np.zeros((4, 3)))
    msg.row_step = 10
    with pytest.raises(ValueError, match='row_step'):
        point_cloud_points(msg, FRAME)


# --- collision objects ------------------------------------------------------------------------

def pose(position: tuple[float, float, float] = (0.0, 0.0, 0.0),
         axis: tuple[float, float, float] = (0.0, 0.0, 1.0), angle: float = 0.0,
         scale: float = 1.0) -> Pose:
    """Build a pose turned by ``angle`` (rad) about ``axis``; ``scale`` un-normalises it."""
    msg = Pose()
    msg.position.x, msg.position.y, msg.position.z = position
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    s = math.sin(angle / 2) * scale
    msg.orientation.x, msg.orientation.y, msg.orientation.z = (a * s).tolist()
    msg.orientation.w = math.cos(angle / 2) * scale
    return msg


def rodrigues(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def primitive(kind: int, dims: list[float]) -> SolidPrimitive:
    return SolidPrimitive(type=kind, dimensions=dims)


def collision_object(primitives: list[SolidPrimitive], poses: list[Pose],
                     object_pose: Pose | None = None, frame: str = FRAME,
                     object_id: str = 'table') -> CollisionObject:
    msg = CollisionObject(id=object_id, primitives=primitives, primitive_poses=poses,
                          operation=CollisionObject.ADD)
    msg.header.frame_id = frame
    if object_pose is not None:
        msg.pose = object_pose
    return msg


def test_primitives_are_placed_by_the_object_pose_then_their_own() -> None:
    object_pose = pose((1.0, 2.0, 0.5), (0, 0, 1), math.pi / 2, scale=3.0)  # not unit
    msg = collision_object(
        [primitive(SolidPrimitive.BOX, [0.2, 0.4, 0.6]),
         primitive(SolidPrimitive.SPHERE, [0.1]),
         primitive(SolidPrimitive.CYLINDER, [0.8, 0.05]),
         primitive(SolidPrimitive.BOX, [1.0, 1.0, 1.0])],
        [pose((0.5, 0.0, 0.0), (1, 0, 0), math.pi / 2), pose((0.0, 1.0, 0.0)),
         pose((0.0, 0.0, 0.3), (0, 1, 0), 0.4, scale=0.5), pose()],
        object_pose)
    obstacles = collision_object_obstacles(msg, FRAME)
    r_object = rodrigues((0, 0, 1), math.pi / 2)
    # x of the object's frame is the planning frame's y.
    np.testing.assert_allclose(obstacles.box_centers, [[1.0, 2.5, 0.5], [1.0, 2.0, 0.5]],
                               atol=1e-12)
    np.testing.assert_allclose(obstacles.box_half_sizes, [[0.1, 0.2, 0.3], [0.5, 0.5, 0.5]])
    np.testing.assert_allclose(obstacles.box_rotations[0],
                               r_object @ rodrigues((1, 0, 0), math.pi / 2), atol=1e-12)
    np.testing.assert_allclose(obstacles.sphere_centers, [[0.0, 2.0, 0.5]], atol=1e-12)
    np.testing.assert_allclose(obstacles.sphere_radii, [0.1])
    np.testing.assert_allclose(obstacles.cylinder_centers, [[1.0, 2.0, 0.8]], atol=1e-12)
    np.testing.assert_allclose(obstacles.cylinder_radii, [0.05])
    np.testing.assert_allclose(obstacles.cylinder_half_lengths, [0.4])
    np.testing.assert_allclose(obstacles.cylinder_rotations[0],
                               r_object @ rodrigues((0, 1, 0), 0.4), atol=1e-12)
    assert obstacles.points.shape == (0, 3)


def nan_pose() -> Pose:
    msg = pose()
    msg.position.y = float('nan')
    return msg


@pytest.mark.parametrize('build, message', [
    (lambda: collision_object([primitive(SolidPrimitive.BOX, [1.0, 1.0])], [pose()]),
     r'BOX with 2 dimensions, expected 3 \(x, y, z\)'),
    (lambda: collision_object([primitive(SolidPrimitive.SPHERE, [0.0])], [pose()]),
     'not all positive'),
    (lambda: collision_object([primitive(SolidPrimitive.CYLINDER, [1.0, float('nan')])],
                              [pose()]), 'not all positive'),
    (lambda: collision_object([primitive(SolidPrimitive.CONE, [1.0, 0.2])], [pose()]),
     'CONE, which the planner does not support'),
    (lambda: collision_object([primitive(SolidPrimitive.SPHERE, [0.1])], []),
     '1 primitives but 0 primitive_poses'),
    (lambda: collision_object([], []), 'no primitives'),
    (lambda: collision_object([primitive(SolidPrimitive.SPHERE, [0.1])], [pose()],
                              frame='world'), "frame 'world'"),
    (lambda: collision_object([primitive(SolidPrimitive.SPHERE, [0.1])], [nan_pose()]),
     'primitive 0 pose has a non-finite value'),
    (lambda: collision_object([primitive(SolidPrimitive.SPHERE, [0.1])], [pose()],
                              object_pose=pose(scale=0.0)), 'pose has a zero quaternion'),
])
def test_malformed_objects_are_refused_with_a_reason(build, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        collision_object_obstacles(build(), FRAME)


def test_a_leading_slash_frame_is_the_planning_frame() -> None:
    msg = collision_object([primitive(SolidPrimitive.SPHERE, [0.1])], [pose()],
                           frame='/base_link')
    assert collision_object_obstacles(msg, FRAME).count == 1


# --- clouds read from their CDR bytes ---------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), frame=st.sampled_from(['', 'b', 'base_link', 'abcdefg']),
       height=st.sampled_from([1, 3]), width=st.integers(0, 9),
       layout=st.sampled_from([((0, 4, 8), 12), ((1, 5, 9), 13), ((3, 11, 17), 32)]),
       big_endian=st.booleans(), dense=st.booleans())
def test_the_cdr_reader_matches_rclpys_deserialisation(seed: int, frame: str, height: int,
                                                       width: int, layout: tuple,
                                                       big_endian: bool, dense: bool) -> None:
    rng = np.random.default_rng(seed)
    offsets, point_step = layout
    xyz = rng.uniform(-5.0, 5.0, (height * width, 3)).astype(np.float32)
    msg = cloud_message(xyz, height=height, offsets=offsets, point_step=point_step,
                        row_padding=seed % 3, big_endian=big_endian, frame=frame or FRAME)
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.is_dense = dense
    layout_read = read_point_cloud(serialize_message(msg))
    expected = deserialize_message(serialize_message(msg), PointCloud2)
    assert layout_read.header.frame_id == expected.header.frame_id
    for name in ('height', 'width', 'is_bigendian', 'point_step', 'row_step', 'is_dense'):
        assert getattr(layout_read, name) == getattr(expected, name), name
    assert [(f.name, f.offset, f.datatype, f.count) for f in layout_read.fields] == \
        [(f.name, f.offset, f.datatype, f.count) for f in expected.fields]
    assert bytes(layout_read.data) == bytes(expected.data)
    planning_frame = frame or FRAME
    np.testing.assert_array_equal(point_cloud_points(layout_read, planning_frame).points,
                                  point_cloud_points(expected, planning_frame).points)


def test_the_cdr_reader_refuses_what_it_cannot_read() -> None:
    data = serialize_message(cloud_message(np.zeros((4, 3))))
    with pytest.raises(ValueError, match='encapsulation'):
        read_point_cloud(b'\x00\x07\x00\x00' + data[4:])
    with pytest.raises(ValueError, match='ends at byte'):
        read_point_cloud(data[:-20])
