"""
The RViz picture of a serial arm's plan: a ``visualization_msgs/MarkerArray`` in 3-D.

What :mod:`~trajga_ros.ros.planner.markers` draws for the two-link arm, for any chain, one
namespace per kind (:data:`NAMESPACES`), after a ``DELETEALL``: the scene's boxes (a reduced
point cloud's among them), cylinders and spheres (each its own marker, red and see-through like
the two-link arm's obstacles), many spheres of one radius (a cloud's cells as spheres,
:meth:`trajga_ros.robot.cloud.ReducedCloud.spheres`: one ``SPHERE_LIST`` per radius, so that
4,000 cells stay one marker), point obstacles (one ``SPHERE_LIST``, diameter twice the
clearance, at least :data:`MIN_POINT_DIAMETER`), the robot's collision covering at the start
(green) and at the goal (blue), the end effector at both ends and its path (cyan) on a success,
and a text with the outcome and, on a failure, its reason (red).

Stamped zero, frame-locked, never expiring: latched markers may be shown long after the plan
(see :mod:`~trajga_ros.ros.planner.markers`). No node and no graph here: unit-tested without one.
"""

from __future__ import annotations

import textwrap
from typing import Any

from geometry_msgs.msg import Point
import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.serialize import summary_line
from trajga_ros.planning import PlanResult
from trajga_ros.robot.chain.kinematics import quaternion
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.ros.planner.markers import COLOURS as PLANAR_COLOURS
from trajga_ros.ros.planner.markers import PATH_WIDTH, POINT_DIAMETER, TEXT_COLUMNS, TEXT_HEIGHT
from visualization_msgs.msg import Marker, MarkerArray

FloatArray = NDArray[np.float64]

#: The namespaces, in the order their markers come after the DELETEALL.
NAMESPACES = ('boxes', 'cylinders', 'spheres', 'cloud', 'points', 'covering_start',
              'covering_goal', 'endpoints', 'path', 'status')
#: Spheres of one radius drawn as one SPHERE_LIST from this many on (a reduced cloud's cells).
SPHERE_LIST_FROM = 16
#: Smallest diameter (m) of a point obstacle's sphere.
MIN_POINT_DIAMETER = 0.02
#: Height (m) of the status text above the highest covering sphere drawn.
TEXT_ABOVE = 0.25

#: RGBA: the two-link arm's colours (obstacles, start, target, path, status), the cloud orange
#: and more see-through, the covering at start and goal like the arm at start and target.
COLOURS = {**PLANAR_COLOURS,
           'cloud': (0.95, 0.45, 0.1, 0.45),
           'covering_start': (0.1, 0.75, 0.2, 0.35),
           'covering_goal': (0.15, 0.35, 0.95, 0.35)}


def _marker(frame_id: str, ns: str, marker_id: int, marker_type: int, colour: str) -> Marker:
    marker = Marker(ns=ns, id=marker_id, type=marker_type, action=Marker.ADD, frame_locked=True)
    marker.header.frame_id = frame_id
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = COLOURS[colour]
    marker.pose.orientation.w = 1.0
    return marker


def _points(xyz: ArrayLike) -> list[Point]:
    return [Point(x=x, y=y, z=z) for x, y, z in np.asarray(xyz, dtype=float).reshape(-1, 3)
            .tolist()]


def _solid(frame_id: str, ns: str, marker_id: int, marker_type: int, center: FloatArray,
           rotation: FloatArray | None, scale: ArrayLike, colour: str) -> Marker:
    marker = _marker(frame_id, ns, marker_id, marker_type, colour)
    [marker.pose.position] = _points(center)
    if rotation is not None:
        o = marker.pose.orientation
        o.x, o.y, o.z, o.w = quaternion(rotation).tolist()
    marker.scale.x, marker.scale.y, marker.scale.z = (float(v) for v in scale)
    return marker


def _sphere_list(frame_id: str, ns: str, marker_id: int, centers: FloatArray, diameter: float,
                 colour: str) -> Marker:
    marker = _marker(frame_id, ns, marker_id, Marker.SPHERE_LIST, colour)
    marker.points = _points(centers)
    marker.scale.x = marker.scale.y = marker.scale.z = float(diameter)
    return marker


def obstacle_markers(obstacles: Obstacles, frame_id: str, clearance: float = 0.0) -> list[Marker]:
    """
    Draw a scene's obstacles (m, planning frame): boxes, cylinders, spheres, cloud, points.

    :param clearance: the planner's clearance (m): a point obstacle's sphere has twice it as
        diameter (at least :data:`MIN_POINT_DIAMETER`).
    """
    markers = [_solid(frame_id, 'boxes', i, Marker.CUBE, center, rotation, 2.0 * half,
                      'obstacles')
               for i, (center, half, rotation) in enumerate(zip(
                   obstacles.box_centers, obstacles.box_half_sizes, obstacles.box_rotations))]
    markers += [_solid(frame_id, 'cylinders', i, Marker.CYLINDER, center, rotation,
                       (2.0 * radius, 2.0 * radius, 2.0 * half), 'obstacles')
                for i, (center, radius, half, rotation) in enumerate(zip(
                    obstacles.cylinder_centers, obstacles.cylinder_radii,
                    obstacles.cylinder_half_lengths, obstacles.cylinder_rotations))]
    radii, groups, counts = np.unique(obstacles.sphere_radii, return_inverse=True,
                                      return_counts=True)
    single = counts[groups] < SPHERE_LIST_FROM if len(groups) else np.zeros(0, dtype=bool)
    markers += [_solid(frame_id, 'spheres', i, Marker.SPHERE, center, None, [2.0 * radius] * 3,
                       'obstacles')
                for i, (center, radius) in enumerate(zip(obstacles.sphere_centers[single],
                                                         obstacles.sphere_radii[single]))]
    markers += [_sphere_list(frame_id, 'cloud', i, obstacles.sphere_centers[groups == group],
                             2.0 * radii[group], 'cloud')
                for i, group in enumerate(np.flatnonzero(counts >= SPHERE_LIST_FROM))]
    if len(obstacles.points):
        markers.append(_sphere_list(frame_id, 'points', 0, obstacles.points,
                                    max(2.0 * float(clearance), MIN_POINT_DIAMETER),
                                    'obstacles'))
    return markers


def covering_markers(robot: Any, q: ArrayLike, frame_id: str, ns: str) -> list[Marker]:
    """
    Draw a robot's collision covering at one configuration: a sphere per covering sphere.

    :param robot: has ``covering(q) -> (centres (S, 3) m, radii (S,) m, links (S,))`` like
        :meth:`trajga_ros.robot.chain.robot.ChainRobot.covering`.
    :param ns: ``covering_start`` or ``covering_goal`` (also the colour).
    """
    centers, radii, _ = robot.covering(np.asarray(q, dtype=float))
    return [_solid(frame_id, ns, i, Marker.SPHERE, center, None, [2.0 * radius] * 3, ns)
            for i, (center, radius) in enumerate(zip(centers, radii))]


def status_text(result: PlanResult | None, title: str = '') -> str:
    """Describe the outcome (the reason of a failure), wrapped to :data:`TEXT_COLUMNS`."""
    body = ('\n'.join(textwrap.wrap(summary_line(result), TEXT_COLUMNS)) or result.outcome.name
            if result is not None else 'no plan yet')
    return f'{title}\n{body}' if title else body


def chain_plan_markers(robot: Any, obstacles: Obstacles, frame_id: str, *,
                       result: PlanResult | None = None, q_start: ArrayLike | None = None,
                       q_goal: ArrayLike | None = None, clearance: float = 0.0,
                       title: str = '') -> MarkerArray:
    """
    Build the markers of one chain plan (see the module docstring for what is drawn).

    The covering is drawn at the first and last configuration of a success's joint path, or
    else at ``q_start`` and ``q_goal`` when given (e.g. the arm's state and a joint goal, or the
    inverse kinematics of a pose goal); a configuration with a non-finite entry is left out.

    :param robot: a :class:`~trajga_ros.robot.chain.robot.ChainRobot` (``covering``,
        ``tip_position``).
    :param obstacles: the scene planned among (m, planning frame).
    :param result: the plan's result (None: the scene alone, with the text 'no plan yet').
    :param clearance: the planner's clearance (m), for the point obstacles' size.
    :param title: a line put above the status text, e.g. ``request 3``.
    :return: a DELETEALL, then the markers, each namespace numbering its own from 0.
    """
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    markers = [clear] + obstacle_markers(obstacles, frame_id, clearance)
    succeeded = (result is not None and result.outcome is Outcome.SUCCEEDED
                 and len(result.joint_path) > 0)
    if succeeded:
        q_start, q_goal = result.joint_path[0], result.joint_path[-1]
    ends = {name: np.asarray(q, dtype=float) for name, q in
            (('start', q_start), ('goal', q_goal))
            if q is not None and np.all(np.isfinite(np.asarray(q, dtype=float)))}
    top = 0.0
    for name, q in ends.items():
        covering = covering_markers(robot, q, frame_id, f'covering_{name}')
        markers += covering
        top = max([top] + [m.pose.position.z + m.scale.z / 2 for m in covering])
    markers += [_solid(frame_id, 'endpoints', i, Marker.SPHERE, robot.tip_position(q), None,
                       [POINT_DIAMETER] * 3, 'start' if name == 'start' else 'target')
                for i, (name, q) in enumerate(ends.items())]
    if succeeded and len(result.ee_path) >= 2:  # a LINE_STRIP needs two points
        path = _marker(frame_id, 'path', 0, Marker.LINE_STRIP, 'path')
        path.points = _points(result.ee_path)
        path.scale.x = PATH_WIDTH
        markers.append(path)
    text = _marker(frame_id, 'status', 0, Marker.TEXT_VIEW_FACING,
                   'status_ok' if result is not None and result.outcome is Outcome.SUCCEEDED
                   else 'status_failed')
    text.text = status_text(result, title)
    text.pose.position.z = top + TEXT_ABOVE + TEXT_HEIGHT * text.text.count('\n')
    text.scale.z = TEXT_HEIGHT
    markers.append(text)
    return MarkerArray(markers=markers)
