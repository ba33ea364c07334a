"""
A scene's obstacles from its parts: collision objects by id, a reduced point cloud, points.

The planner takes one :class:`~trajga_ros.robot.obstacles.Obstacles`; a world arrives in
pieces (objects added and removed by id, the latest cloud, a goal's own objects). Merging
concatenates every kind's rows; it is exact (nothing is simplified or dropped).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from trajga_ros.robot.cloud import ReducedCloud
from trajga_ros.robot.obstacles import Obstacles

#: The fields of :class:`Obstacles` with their row shapes, in declaration order.
_FIELDS = {'points': (3,), 'sphere_centers': (3,), 'sphere_radii': (),
           'box_centers': (3,), 'box_half_sizes': (3,), 'box_rotations': (3, 3),
           'cylinder_centers': (3,), 'cylinder_radii': (), 'cylinder_half_lengths': (),
           'cylinder_rotations': (3, 3)}


def merge_obstacles(parts: Iterable[Obstacles]) -> Obstacles:
    """
    Concatenate obstacle sets (m) into one, every kind in the order of ``parts``.

    :return: a new :class:`Obstacles`; empty for no parts.
    """
    parts = list(parts)
    return Obstacles(**{
        name: np.concatenate([np.reshape(np.asarray(getattr(part, name), dtype=float),
                                         (-1,) + shape) for part in parts]
                             + [np.zeros((0,) + shape)])
        for name, shape in _FIELDS.items()})


def scene_obstacles(objects: Mapping[str, Obstacles], cloud: ReducedCloud | None = None,
                    extra: Iterable[Obstacles] = ()) -> Obstacles:
    """
    Build a scene's obstacles: its objects (in id order), the cloud's boxes, then ``extra``.

    :param objects: each collision object's obstacles (m, planning frame) by id.
    :param cloud: the latest reduced cloud (None: no cloud).
    :param extra: further sets, e.g. the ``obstacles`` topic's points or a goal's objects.
    """
    parts = [objects[key] for key in sorted(objects)]
    if cloud is not None:
        parts.append(cloud.obstacles())
    return merge_obstacles(parts + list(extra))
