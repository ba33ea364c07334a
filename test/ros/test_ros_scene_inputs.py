"""
The planner's scene topics (trajga_ros.ros.requests.scene_inputs): by id, the latest cloud.

Most of it without a graph (messages handed to :class:`SceneInputs` directly); then a small
graph: objects latched before the subscriptions exist, a volatile publisher, the second copy of
a latched message applied once, a cloud over the sensor-data QoS.
"""

from __future__ import annotations

import array
import threading

from geometry_msgs.msg import Pose
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import PointCloud2, PointField
from shape_msgs.msg import SolidPrimitive
from support.ros_graph import RosGraph
from support.waiting import wait_for
from trajga_interfaces.msg import CollisionObject
from trajga_ros.ros.requests.scene_inputs import CLOUD_QOS, SceneInputs

FRAME = 'base_link'


class Log:
    """A logger double that keeps what it is given."""

    def __init__(self) -> None:
        self.warnings: list[str] = []

    def warning(self, text: str) -> None:
        self.warnings.append(text)

    def debug(self, text: str) -> None:
        pass


def sphere(object_id: str, x: float = 0.5, radius: float = 0.1,
           operation: bytes = CollisionObject.ADD, frame: str = FRAME) -> CollisionObject:
    pose = Pose()
    pose.position.x = x
    msg = CollisionObject(id=object_id, operation=operation, primitive_poses=[pose],
                          primitives=[SolidPrimitive(type=SolidPrimitive.SPHERE,
                                                     dimensions=[radius])])
    msg.header.frame_id = frame
    return msg


def remove(object_id: str) -> CollisionObject:
    return CollisionObject(id=object_id, operation=CollisionObject.REMOVE)


def cloud(xyz: np.ndarray, frame: str = FRAME, names: str = 'xyz') -> PointCloud2:
    data = np.asarray(xyz, dtype='<f4')
    msg = PointCloud2(height=1, width=len(data), point_step=12, row_step=12 * len(data))
    msg.header.frame_id = frame
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate(names)]
    msg.data = array.array('B', data.tobytes())
    return msg


@pytest.fixture
def scene() -> tuple[SceneInputs, Log, list[int]]:
    log, changes = Log(), []
    inputs = SceneInputs(lambda: FRAME, resolution=0.1, logger=log,
                         on_change=lambda version, received: changes.append(version))
    return inputs, log, changes


def test_add_replaces_by_id_and_remove_removes(scene) -> None:
    inputs, log, changes = scene
    assert inputs.snapshot().count == 0 and inputs.version == 0
    assert inputs.apply(sphere('a', 0.5)) and inputs.apply(sphere('b', 1.0))
    assert inputs.apply(sphere('a', 0.7))
    assert inputs.object_ids() == ['a', 'b']
    assert sorted(inputs.snapshot().sphere_centers[:, 0].tolist()) == [0.7, 1.0]
    assert not inputs.apply(sphere('a', 0.7))  # the same again: no change
    assert inputs.apply(remove('b')) and not inputs.apply(remove('b'))
    assert inputs.object_ids() == ['a']
    assert inputs.apply(sphere('c')) and inputs.apply(remove(''))
    assert inputs.object_ids() == [] and inputs.snapshot().count == 0
    assert changes == [1, 2, 3, 4, 5, 6] == list(range(1, inputs.version + 1))
    assert log.warnings == []


def test_a_malformed_object_is_refused_and_the_scene_kept(scene) -> None:
    inputs, log, changes = scene
    inputs.apply(sphere('a', 0.5))
    before = inputs.snapshot()
    for bad in (sphere('a', radius=-1.0), sphere('a', frame='world'), sphere(''),
                sphere('a', operation=b'\x03')):
        assert not inputs.apply(bad)
    assert inputs.snapshot() is before and changes == [1]
    assert len(log.warnings) == 4
    assert 'not all positive' in log.warnings[0] and "frame 'world'" in log.warnings[1]
    assert all(text.endswith('the previous scene is kept') for text in log.warnings)


def test_the_snapshot_is_one_object_until_a_change(scene) -> None:
    inputs, _, _ = scene
    inputs.apply(sphere('a'))
    first = inputs.snapshot()
    assert inputs.snapshot() is first
    assert inputs.versioned_snapshot() == (1, first)
    inputs.apply(sphere('b'))
    assert inputs.snapshot() is not first and inputs.snapshot().count == 2


def test_the_latest_cloud_replaces_the_previous_one(scene) -> None:
    inputs, log, changes = scene
    inputs.apply(sphere('a', 5.0))
    assert inputs.set_cloud(cloud([[0.01, 0.01, 0.01], [np.nan, 0.0, 0.0]]))
    assert inputs.cloud.count == 1 and inputs.cloud.dropped == 1
    # Another point in the same cell and within the box (the point's 1 cm padding): no change;
    # one in the same cell beyond the box: a change.
    assert not inputs.set_cloud(cloud([[0.015, 0.012, 0.018]]))
    assert inputs.set_cloud(cloud([[0.02, 0.03, 0.04]]))
    assert inputs.set_cloud(cloud([[0.51, 0.01, 0.01], [0.52, 0.11, 0.01]]))
    snapshot = inputs.snapshot()
    assert snapshot.sphere_centers[:, 0].tolist() == [5.0]  # the object
    # The cloud's two cells, one above the other along y, are one box: about its points
    # (grown by the padding, 1 cm), within its cells (0.5 .. 0.6, 0 .. 0.2, 0 .. 0.1).
    np.testing.assert_allclose(snapshot.box_centers, [[0.515, 0.06, 0.01]])
    np.testing.assert_allclose(snapshot.box_half_sizes, [[0.015, 0.06, 0.01]], atol=1e-8)
    # A bad cloud keeps the previous one.
    assert not inputs.set_cloud(cloud([[0.0, 0.0, 0.0]], names='xyw'))
    assert not inputs.set_cloud(cloud([[0.0, 0.0, 0.0]], frame='camera'))
    assert inputs.snapshot() is snapshot and changes == [1, 2, 3, 4]
    assert 'obstacle_cloud refused' in log.warnings[0] and "['z']" in log.warnings[0]


def test_a_serialised_cloud_is_read_in_place_and_garbage_refused(scene) -> None:
    inputs, log, changes = scene
    data = serialize_message(cloud([[0.01, 0.01, 0.01], [0.31, 0.01, 0.01]]))
    assert inputs.set_serialized_cloud(data) and inputs.cloud.kept == 2
    assert not inputs.set_serialized_cloud(b'\x00\x07\x00\x00' + data[4:20])
    assert inputs.cloud.kept == 2 and changes == [1]
    assert 'could not read it either' in log.warnings[-1]


def test_a_repeated_refusal_is_logged_once_per_period() -> None:
    now = [0.0]
    log = Log()
    inputs = SceneInputs(lambda: FRAME, logger=log, clock=lambda: now[0])
    for _ in range(10):
        inputs.set_cloud(cloud([[0.0, 0.0, 0.0]], frame='camera'))
    now[0] = 6.0
    inputs.set_cloud(cloud([[0.0, 0.0, 0.0]], frame='camera'))
    assert len(log.warnings) == 2 and "frame 'camera'" in inputs.last_refusal


def test_goal_objects_are_added_or_replace_the_topics(scene) -> None:
    inputs, _, _ = scene
    inputs.apply(sphere('table', 0.5))
    inputs.set_cloud(cloud([[2.01, 0.0, 0.0]]))
    added = inputs.with_goal([sphere('cup', 1.0), sphere('table', 0.6)])
    assert sorted(added.sphere_centers[:, 0].tolist()) == [0.6, 1.0]
    assert added.box_centers[:, 0].tolist() == pytest.approx([2.01])  # the cloud
    assert inputs.object_ids() == ['table']  # the topics' scene is untouched
    alone = inputs.with_goal([sphere('cup', 1.0)], ignore_obstacles_topic=True)
    assert alone.sphere_centers[:, 0].tolist() == [1.0]
    assert inputs.with_goal([remove('table')]).count == 1  # the cloud's box
    with pytest.raises(ValueError, match=r'collision_objects\[1\].*CONE'):
        bad = sphere('cone')
        bad.primitives[0].type = SolidPrimitive.CONE
        inputs.with_goal([sphere('cup'), bad])


def test_the_second_copy_of_a_message_is_not_applied_again(scene) -> None:
    # Both subscriptions hand over a latched publisher's messages: v1, v2 from one, then the
    # other's late v1, which must not undo v2.
    inputs, _, changes = scene
    first = {'source_timestamp': 100, 'publication_sequence_number': 1}
    second = {'source_timestamp': 200, 'publication_sequence_number': 2}
    inputs._object_message(sphere('table', 0.5), first)
    inputs._object_message(sphere('table', 0.9), second)
    inputs._object_message(sphere('table', 0.5), first)
    assert inputs.snapshot().sphere_centers[:, 0].tolist() == [0.9] and changes == [1, 2]
    # Without the publisher's numbers (an rmw that has none) every message is applied.
    inputs._object_message(sphere('table', 0.5), {'publication_sequence_number': None})
    assert inputs.snapshot().sphere_centers[:, 0].tolist() == [0.5]


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match='resolution'):
        SceneInputs(lambda: FRAME, resolution=0.0)


# --- on a graph -------------------------------------------------------------------------------

LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_latched_and_volatile_publishers_reach_the_scene(ros_graph: RosGraph) -> None:
    publisher_node = ros_graph.add(Node('scene_publisher', context=ros_graph.context))
    latched = publisher_node.create_publisher(CollisionObject, 'collision_objects', LATCHED)
    # Published before the planner's subscriptions exist: only the latched copy can arrive.
    latched.publish(sphere('table', 0.5))
    latched.publish(sphere('shelf', 1.0))
    changes: list[int] = []
    lock = threading.Lock()

    def changed(version: int, received: float) -> None:
        with lock:
            changes.append(version)

    inputs = SceneInputs(lambda: FRAME, resolution=0.1, logger=Log(), on_change=changed)
    planner = ros_graph.add(Node('scene_planner', context=ros_graph.context))
    inputs.subscribe(planner)
    assert wait_for(lambda: inputs.object_ids() == ['shelf', 'table'])

    volatile = publisher_node.create_publisher(CollisionObject, 'collision_objects', 10)
    cloud_publisher = publisher_node.create_publisher(PointCloud2, 'obstacle_cloud', CLOUD_QOS)
    assert wait_for(lambda: volatile.get_subscription_count() >= 1
                    and cloud_publisher.get_subscription_count() >= 1)
    volatile.publish(sphere('cup', 2.0))
    assert wait_for(lambda: 'cup' in inputs.object_ids())
    # A latched replacement and removal arrive twice (both subscriptions match): applied once,
    # in order.
    latched.publish(sphere('table', 0.8))
    latched.publish(remove('shelf'))
    assert wait_for(lambda: inputs.object_ids() == ['cup', 'table'])
    x = sorted(inputs.snapshot().sphere_centers[:, 0].tolist())
    assert x == [0.8, 2.0]
    assert wait_for(lambda: cloud_publisher.publish(cloud([[3.01, 0.0, 0.0]]))
                    or inputs.cloud is not None, period=0.05)
    assert inputs.cloud.count == 1
    with lock:
        # table, shelf, cup, table again, shelf removed, the cloud: every change counted once.
        assert changes == list(range(1, 7)) and inputs.version == 6


def test_a_300k_point_cloud_arrives_over_the_sensor_qos(ros_graph: RosGraph) -> None:
    # 9.6 MB per message at 10 Hz, best effort: the transport's fragments must all arrive.
    rng = np.random.default_rng(2)
    n = 300_000
    wall = np.stack([np.full(n, 0.62), rng.uniform(-1.01, 0.99, n), rng.uniform(0.01, 1.49, n)],
                    axis=1) + rng.normal(0.0, 0.003, (n, 3)) * [1, 0, 0]
    records = np.zeros(n, dtype={'names': ['x', 'y', 'z'], 'formats': ['<f4'] * 3,
                                 'offsets': [0, 4, 8], 'itemsize': 32})
    for column, name in enumerate('xyz'):
        records[name] = wall[:, column]
    msg = PointCloud2(height=1, width=n, point_step=32, row_step=32 * n)
    msg.header.frame_id = FRAME
    msg.fields = [PointField(name=name, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, name in enumerate('xyz')]
    msg.data = array.array('B', records.tobytes())
    inputs = SceneInputs(lambda: FRAME, logger=Log())
    inputs.subscribe(ros_graph.add(Node('cloud_planner', context=ros_graph.context)))
    publisher = ros_graph.add(Node('camera', context=ros_graph.context)).create_publisher(
        PointCloud2, 'obstacle_cloud', CLOUD_QOS)
    assert wait_for(lambda: publisher.get_subscription_count() >= 1)
    assert wait_for(lambda: publisher.publish(msg) or inputs.cloud is not None, period=0.1)
    reduced = inputs.cloud
    assert reduced.kept == n and reduced.count <= 4
    assert inputs.snapshot().box_centers.shape == (reduced.count, 3)


def test_the_transient_local_subscription_exists_only_with_a_latched_publisher(
        ros_graph: RosGraph) -> None:
    inputs = SceneInputs(lambda: FRAME, logger=Log())
    planner = ros_graph.add(Node('latch_planner', context=ros_graph.context))
    inputs.subscribe(planner)
    publishers = ros_graph.add(Node('latch_publishers', context=ros_graph.context))
    volatile = publishers.create_publisher(CollisionObject, 'collision_objects', 10)
    assert wait_for(lambda: volatile.get_subscription_count() >= 1)
    # A volatile publisher alone meets no transient_local subscription (no QoS warning).
    durabilities = {info.qos_profile.durability
                    for info in publishers.get_subscriptions_info_by_topic('collision_objects')}
    assert durabilities == {DurabilityPolicy.VOLATILE} and not inputs.latched_subscription
    latched = publishers.create_publisher(CollisionObject, 'collision_objects', LATCHED)
    latched.publish(sphere('table'))
    assert wait_for(lambda: inputs.object_ids() == ['table'])
    assert wait_for(lambda: inputs.latched_subscription)  # the graph is looked at periodically
    publishers.destroy_publisher(latched)
    assert wait_for(lambda: not inputs.latched_subscription)
    volatile.publish(sphere('cup'))
    assert wait_for(lambda: inputs.object_ids() == ['cup', 'table'])
