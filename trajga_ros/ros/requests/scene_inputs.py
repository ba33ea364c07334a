"""
The planner's scene topics: ``collision_objects`` by id and the latest ``obstacle_cloud``.

``collision_objects`` (trajga_interfaces/msg/CollisionObject) is subscribed reliable and
volatile, which every publisher matches; a volatile subscription gets no history, though, so
while a transient_local (latched) publisher is on the topic (the graph is looked at every
:data:`LATCHED_CHECK_PERIOD`) a second, transient_local subscription with the same callback
exists too: the objects a scene loader (``trajga request --scene``) latched before the planner
started arrive through it. It is dropped when no latched publisher is left, because while it
exists every volatile publisher's process logs that it requested an incompatible durability
(the reason the ``obstacles`` topic has one subscription only). A latched publisher's messages
arrive through both; each is applied once, recognised by its source timestamp and publication
sequence number, so a late second copy never undoes a newer message.
ADD replaces the object of its id, REMOVE removes it (id ``''``: every object); an object is
read into the planning frame on receipt (:mod:`trajga_ros.ros.messages.scene`).

``obstacle_cloud`` (sensor_msgs/PointCloud2) is subscribed with the sensor-data profile (best
effort, depth 1: only the newest cloud matters), raw: its bytes are read in place
(:mod:`trajga_ros.ros.messages.cloud_cdr`) rather than deserialised. Each cloud is converted
and reduced to the boxes tiling its occupied voxels (:func:`trajga_ros.robot.cloud.reduce_cloud`)
in the callback and replaces the previous one; a cloud that occupies the same cells as the
previous one is not a change (and its boxes are not merged again).

Malformed input is refused with a logged reason and the previous scene is kept. Every change
increments :attr:`SceneInputs.version` and calls ``on_change``; :meth:`SceneInputs.snapshot`
returns the same :class:`~trajga_ros.robot.obstacles.Obstacles` object until the next change
(the robot's packed obstacles are cached by identity).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
import dataclasses
import threading
import time
from typing import Any

import numpy as np
from rclpy.callback_groups import CallbackGroup, MutuallyExclusiveCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import PointCloud2
from trajga_interfaces.msg import CollisionObject
from trajga_ros.robot.cloud import (
    DEFAULT_MAX_BOXES,
    DEFAULT_PADDING,
    DEFAULT_RESOLUTION,
    reduce_cloud,
    ReducedCloud,
)
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.scene import scene_obstacles
from trajga_ros.ros.messages.cloud_cdr import CloudLayout, read_point_cloud
from trajga_ros.ros.messages.scene import apply_collision_object, point_cloud_points

#: collision_objects: reliable, deep enough for a scene's objects latched at once.
OBJECTS_LATCHED_QOS = QoSProfile(depth=256, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
OBJECTS_QOS = QoSProfile(depth=256, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
#: obstacle_cloud: best effort, volatile, depth 1 (the sensor-data profile, newest only).
CLOUD_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
#: How many message keys are remembered to recognise the second copy of a latched message.
SEEN_KEYS = 1024
#: How often (s) the graph is looked at for latched collision_objects publishers.
LATCHED_CHECK_PERIOD = 0.5
#: A refusal repeated with the same reason is logged at most this often (s).
REFUSAL_LOG_PERIOD = 5.0

Region = tuple[Any, float]


class SceneInputs:
    """
    The collision objects by id and the latest reduced cloud, thread-safe.

    :param frame_id: returns the planning frame (the node's ``frame_id`` parameter).
    :param resolution: the cloud's voxel edge (m), :func:`~trajga_ros.robot.cloud.reduce_cloud`.
    :param max_boxes: at most this many boxes for the cloud (the edge is doubled until so).
    :param padding: how far (m) a cloud box reaches beyond its points.
    :param region: returns ``(centre (3,), radius)`` (m) of the ball outside of which cloud
        points are dropped (the arm's reach), or None for none; None: never crop.
    :param logger: where refusals are logged (``warning``, ``debug``); None: nowhere.
    :param on_change: called with the new :attr:`version` and the receive time (s, ``clock``)
        after every change, outside the lock.
    :param clock: the monotonic clock (s).
    """

    def __init__(self, frame_id: Callable[[], str], *,
                 resolution: float = DEFAULT_RESOLUTION,
                 max_boxes: int = DEFAULT_MAX_BOXES, padding: float = DEFAULT_PADDING,
                 region: Callable[[], Region | None] | None = None, logger: Any = None,
                 on_change: Callable[[int, float], None] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        reduce_cloud(np.zeros((0, 3)), resolution, max_boxes=max_boxes,
                     padding=padding)  # validates
        self._frame_id = frame_id
        self.resolution, self.max_boxes = float(resolution), int(max_boxes)
        self.padding = float(padding)
        self._region = region
        self._logger = logger
        self._on_change = on_change
        self._clock = clock
        self._lock = threading.Lock()  # the state, held briefly
        self._update_lock = threading.Lock()  # one update at a time (read, modify, swap)
        self._objects: dict[str, Obstacles] = {}
        self._cloud: ReducedCloud | None = None
        self._version = 0
        self._snapshot: Obstacles | None = Obstacles()
        self._seen: deque[tuple] = deque(maxlen=SEEN_KEYS)
        self._seen_set: set[tuple] = set()
        self._logged: tuple[str, float] = ('', -float('inf'))
        self._node: Node | None = None
        self._group: CallbackGroup | None = None
        self._latched: Any = None
        #: The latest refusal's reason ('' when none yet).
        self.last_refusal = ''

    # --- subscriptions ------------------------------------------------------------------------

    def subscribe(self, node: Node, group: CallbackGroup | None = None) -> None:
        """
        Create the subscriptions (see the module docstring) on ``node``.

        :param group: their callback group (and the graph check's); None: a mutually exclusive
            group of their own, so that a cloud's conversion does not hold other callbacks of
            a multi-threaded executor, while the two copies of a latched message are still
            applied in order.
        """
        group = group if group is not None else MutuallyExclusiveCallbackGroup()
        self._node, self._group = node, group
        node.create_subscription(CollisionObject, 'collision_objects', self._object_message,
                                 OBJECTS_QOS, callback_group=group)
        # Raw: the serialised bytes, read in place (deserialising 9.6 MB costs more than the
        # conversion and reduction together).
        node.create_subscription(PointCloud2, 'obstacle_cloud', self.set_serialized_cloud,
                                 CLOUD_QOS, callback_group=group, raw=True)
        self._check_latched_publishers()
        node.create_timer(LATCHED_CHECK_PERIOD, self._check_latched_publishers,
                          callback_group=group)

    @property
    def latched_subscription(self) -> bool:
        """Tell whether the transient_local subscription exists (a latched publisher does)."""
        return self._latched is not None

    def _check_latched_publishers(self) -> None:
        """Create or drop the transient_local subscription as latched publishers come and go."""
        node = self._node
        latched = any(info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                      for info in node.get_publishers_info_by_topic('collision_objects'))
        if latched and self._latched is None:
            self._latched = node.create_subscription(
                CollisionObject, 'collision_objects', self._object_message, OBJECTS_LATCHED_QOS,
                callback_group=self._group,
                event_callbacks=SubscriptionEventCallbacks(incompatible_qos=self._incompatible))
        elif not latched and self._latched is not None:
            node.destroy_subscription(self._latched)
            self._latched = None

    def _incompatible(self, event: Any) -> None:
        if self._logger is not None:
            self._logger.debug(f'collision_objects: a volatile publisher does not match the '
                               f'transient_local subscription ({event.last_policy_kind}); '
                               f'the volatile one receives it')

    def _object_message(self, msg: CollisionObject, info: dict | None = None) -> None:
        """Apply a collision object unless it is the second copy of one already applied."""
        if info is not None and info.get('publication_sequence_number') is not None:
            key = (info.get('source_timestamp'), info['publication_sequence_number'], msg.id,
                   bytes(msg.operation))
            with self._lock:
                if key in self._seen_set:
                    return
                if len(self._seen) == self._seen.maxlen:
                    self._seen_set.discard(self._seen[0])
                self._seen.append(key)
                self._seen_set.add(key)
        self.apply(msg)

    # --- updates ------------------------------------------------------------------------------

    def apply(self, msg: CollisionObject) -> bool:
        """
        Apply an ADD or REMOVE; a malformed one is refused (logged) and changes nothing.

        :return: whether the scene changed.
        """
        received = self._clock()
        with self._update_lock:
            objects = dict(self._objects)
            try:
                changed = apply_collision_object(objects, msg, self._frame_id())
            except ValueError as exc:
                self._refuse(f'{exc}; the previous scene is kept')
                return False
            version = self._commit(changed, objects=objects)
        return self._notify(version, received)

    def set_serialized_cloud(self, data: bytes) -> bool:
        """
        Store a cloud from its CDR bytes, read in place (:mod:`trajga_ros.ros.messages.cloud_cdr`).

        An encoding that reader does not know is deserialised by rclpy instead.

        :return: whether the scene changed.
        """
        try:
            msg: Any = read_point_cloud(data)
        except ValueError as exc:
            try:
                msg = deserialize_message(data, PointCloud2)
            except RuntimeError as error:  # rclpy's RMWError
                self._refuse(f'obstacle_cloud refused: {exc}; rclpy could not read it either '
                             f'({error}); the previous cloud is kept')
                return False
        return self.set_cloud(msg)

    def set_cloud(self, msg: PointCloud2 | CloudLayout) -> bool:
        """
        Convert, reduce and store a cloud (it replaces the previous one); refuse a bad one.

        :return: whether the scene changed (a cloud with the previous one's cells is none).
        """
        received = self._clock()
        try:
            read = point_cloud_points(msg, self._frame_id())
            region = self._region() if self._region is not None else None
            cloud = reduce_cloud(read.points, self.resolution, max_boxes=self.max_boxes,
                                 padding=self.padding, region=region, previous=self.cloud)
            cloud = dataclasses.replace(cloud, dropped=cloud.dropped + read.dropped)
        except ValueError as exc:
            self._refuse(f'obstacle_cloud refused: {exc}; the previous cloud is kept')
            return False
        with self._update_lock:
            version = self._commit(not cloud.same_as(self._cloud), cloud=cloud)
        return self._notify(version, received)

    def clear(self) -> bool:
        """Forget every object and the cloud (e.g. when the planning frame changed)."""
        with self._update_lock:
            changed = bool(self._objects) or self._cloud is not None
            version = self._commit(changed, objects={}, cloud=None, clear_cloud=True)
        return self._notify(version, self._clock())

    def _commit(self, changed: bool, objects: dict[str, Obstacles] | None = None,
                cloud: ReducedCloud | None = None, clear_cloud: bool = False) -> int | None:
        """Swap in the new state and count the change, atomically; None when unchanged."""
        if not changed:
            return None
        with self._lock:
            if objects is not None:
                self._objects = objects
            if cloud is not None or clear_cloud:
                self._cloud = cloud
            self._version += 1
            self._snapshot = None
            return self._version

    def _notify(self, version: int | None, received: float) -> bool:
        if version is None:
            return False
        if self._on_change is not None:
            self._on_change(version, received)
        return True

    def _refuse(self, reason: str) -> None:
        """Log a refusal; the same reason again only after :data:`REFUSAL_LOG_PERIOD`."""
        now = self._clock()
        self.last_refusal = reason
        if self._logger is None:
            return
        last, when = self._logged
        if reason != last or now - when >= REFUSAL_LOG_PERIOD:
            self._logged = (reason, now)
            self._logger.warning(reason)

    # --- reading ------------------------------------------------------------------------------

    @property
    def version(self) -> int:
        """How many times the scene changed (0: never)."""
        with self._lock:
            return self._version

    @property
    def cloud(self) -> ReducedCloud | None:
        """The latest reduced cloud (None: none received)."""
        with self._lock:
            return self._cloud

    def object_ids(self) -> list[str]:
        """Return the ids of the stored objects, sorted."""
        with self._lock:
            return sorted(self._objects)

    def versioned_snapshot(self) -> tuple[int, Obstacles]:
        """Return the version and the scene's obstacles (objects, then cloud), read together."""
        with self._lock:
            if self._snapshot is None:
                self._snapshot = scene_obstacles(self._objects, self._cloud)
            return self._version, self._snapshot

    def snapshot(self) -> Obstacles:
        """Return the scene's obstacles (m, planning frame): the same object until a change."""
        return self.versioned_snapshot()[1]

    def with_goal(self, goal_objects: Sequence[CollisionObject],
                  ignore_obstacles_topic: bool = False) -> Obstacles:
        """
        Return the obstacles of one request: the topics' scene with a goal's objects applied.

        The goal's objects are applied, in order, to a copy of the topic's objects (ADD adds
        or replaces by id, REMOVE removes for this request only); with
        ``ignore_obstacles_topic`` to an empty scene without the cloud.

        :raises ValueError: naming the goal's first malformed object.
        """
        with self._lock:
            objects = {} if ignore_obstacles_topic else dict(self._objects)
            cloud = None if ignore_obstacles_topic else self._cloud
        planning_frame = self._frame_id()
        for i, msg in enumerate(goal_objects):
            try:
                apply_collision_object(objects, msg, planning_frame)
            except ValueError as exc:
                raise ValueError(f"the goal's collision_objects[{i}]: {exc}") from None
        return scene_obstacles(objects, cloud)
