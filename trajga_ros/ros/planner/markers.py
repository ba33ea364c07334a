"""
The RViz picture of one plan: a ``visualization_msgs/MarkerArray`` of its problem and result.

What the paper's Fig. 7a and 8 show, in the planning frame at ``z = 0``, one namespace per kind
(:data:`NAMESPACES`): the point obstacles as spheres whose diameter is twice the clearance
(never below :data:`MIN_OBSTACLE_DIAMETER`, so that an obstacle stays visible with a clearance
of 0), the reach circles R1 = L1 + L2 and R3 = |L1 - L2| (R3 only when it is not 0), start and
target, the interior points and the end-effector path of a success, the arm (base, elbow, tip)
at start and at target, and a text with the outcome. The first marker is a ``DELETEALL`` so
that a display keeps nothing of the previous plan (e.g. its path after a failure).

Markers are stamped zero: they are latched and may be shown long after the plan, so a display
takes the latest transform of the frame rather than one at a stamp that has left its tf buffer;
they are frame-locked and never expire. No node and no graph here: unit-tested without one.
"""

from __future__ import annotations

import math
import textwrap

from geometry_msgs.msg import Point
import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.serialize import summary_line
from trajga_ros.planning import PlanningProblem, PlanResult
from visualization_msgs.msg import Marker, MarkerArray

FloatArray = NDArray[np.float64]

#: The namespaces, in the order their markers come after the DELETEALL.
NAMESPACES = ('obstacles', 'reach', 'endpoints', 'interior_points', 'path', 'arm_start',
              'arm_target', 'status')
#: Smallest obstacle sphere (m): a point obstacle with a small or zero clearance stays visible.
MIN_OBSTACLE_DIAMETER = 0.02
#: Diameter (m) of the start, target and interior point spheres.
POINT_DIAMETER = 0.06
#: Line widths (m): the reach circles, the end-effector path, the arm's links.
REACH_WIDTH = 0.006
PATH_WIDTH = 0.015
LINK_WIDTH = 0.04
#: Height (m) of a capital letter of the status text.
TEXT_HEIGHT = 0.08
#: Segments of a reach circle.
CIRCLE_SEGMENTS = 120
#: Characters per line of the status text.
TEXT_COLUMNS = 60

#: RGBA colours: obstacles red and see-through (the clearance is a zone, not a solid), the
#: reach circles grey, start and the arm at start green, target and the arm at target blue,
#: the interior points orange, the path cyan, the status white on success and red otherwise.
COLOURS = {
    'obstacles': (0.85, 0.1, 0.1, 0.6),
    'reach': (0.6, 0.6, 0.6, 0.8),
    'start': (0.1, 0.75, 0.2, 1.0),
    'target': (0.15, 0.35, 0.95, 1.0),
    'interior_points': (1.0, 0.6, 0.0, 1.0),
    'path': (0.0, 0.8, 0.8, 1.0),
    'arm_start': (0.1, 0.75, 0.2, 0.5),
    'arm_target': (0.15, 0.35, 0.95, 0.5),
    'status_ok': (1.0, 1.0, 1.0, 1.0),
    'status_failed': (1.0, 0.3, 0.3, 1.0),
}


def _points(xy: ArrayLike) -> list[Point]:
    # Python floats from tolist(): half the time of converting numpy scalars one by one.
    return [Point(x=x, y=y) for x, y in np.asarray(xy, dtype=float).reshape(-1, 2).tolist()]


def _marker(frame_id: str, ns: str, marker_id: int, marker_type: int, colour: str) -> Marker:
    marker = Marker(ns=ns, id=marker_id, type=marker_type, action=Marker.ADD, frame_locked=True)
    marker.header.frame_id = frame_id
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = COLOURS[colour]
    return marker


def _sphere(frame_id: str, ns: str, marker_id: int, xy: ArrayLike, diameter: float,
            colour: str) -> Marker:
    marker = _marker(frame_id, ns, marker_id, Marker.SPHERE, colour)
    [marker.pose.position] = _points(xy)
    marker.scale.x = marker.scale.y = marker.scale.z = float(diameter)
    return marker


def _line_strip(frame_id: str, ns: str, marker_id: int, xy: ArrayLike, width: float,
                colour: str) -> Marker:
    marker = _marker(frame_id, ns, marker_id, Marker.LINE_STRIP, colour)
    marker.points = _points(xy)
    marker.scale.x = float(width)
    return marker


def circle(radius: float, segments: int = CIRCLE_SEGMENTS) -> FloatArray:
    """
    Sample a closed circle about the base.

    :param radius: radius (m).
    :param segments: number of segments.
    :return: ``segments + 1`` points (m), shape ``(segments + 1, 2)``, the last equal to the first.
    """
    angle = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    points = radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    points[-1] = points[0]
    return points


def obstacle_diameter(clearance: float) -> float:
    """Return the diameter (m) of an obstacle's sphere: ``2 * clearance``, at least the minimum."""
    return max(2.0 * float(clearance), MIN_OBSTACLE_DIAMETER)


def status_text(result: PlanResult) -> str:
    """
    Describe the result for the status marker, wrapped to lines of :data:`TEXT_COLUMNS`.

    :return: :func:`trajga_ros.io.serialize.summary_line`, e.g. ``SUCCEEDED: cost 108.89 deg
        (1.9004 rad), ...`` or ``NO_VALID_PATH: <reason>``, wrapped.
    """
    return '\n'.join(textwrap.wrap(summary_line(result), TEXT_COLUMNS)) or result.outcome.name


def plan_markers(problem: PlanningProblem, result: PlanResult, frame_id: str,
                 title: str = '') -> MarkerArray:
    """
    Build the markers of one plan (see the module docstring for what is drawn).

    The arm is drawn at the first and last configuration of the joint path of a success, and
    otherwise at the inverse kinematics of start and target (the elbow branch the planner uses);
    an end whose inverse kinematics is undefined (out of reach) is left out. The interior points
    and the path are drawn for a success only.

    :param problem: the problem planned (arm, obstacles with their clearance, start, target).
    :param result: its result.
    :param frame_id: the planning frame, written to every marker's header.
    :param title: a line put above the status text, e.g. ``request 3``.
    :return: a DELETEALL, then the markers, each namespace numbering its own from 0.
    """
    arm, scene = problem.arm, problem.scene
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    markers = [clear]

    diameter = obstacle_diameter(scene.clearance)
    markers += [_sphere(frame_id, 'obstacles', i, xy, diameter, 'obstacles')
                for i, xy in enumerate(scene.obstacles)]

    radii = [arm.outer_radius] + ([arm.inner_radius] if arm.inner_radius > 1e-9 else [])
    markers += [_line_strip(frame_id, 'reach', i, circle(radius), REACH_WIDTH, 'reach')
                for i, radius in enumerate(radii)]

    markers += [_sphere(frame_id, 'endpoints', 0, problem.start, POINT_DIAMETER, 'start'),
                _sphere(frame_id, 'endpoints', 1, problem.target, POINT_DIAMETER, 'target')]

    succeeded = result.outcome is Outcome.SUCCEEDED and len(result.joint_path) > 0
    if succeeded:
        markers += [_sphere(frame_id, 'interior_points', i, xy, POINT_DIAMETER,
                            'interior_points')
                    for i, xy in enumerate(np.asarray(result.interior_points).reshape(-1, 2))]
        if len(result.ee_path) >= 2:  # a LINE_STRIP needs two points
            markers.append(_line_strip(frame_id, 'path', 0, result.ee_path, PATH_WIDTH, 'path'))
        ends = {'arm_start': result.joint_path[0], 'arm_target': result.joint_path[-1]}
    else:
        ends = {'arm_start': arm.inverse(problem.start), 'arm_target': arm.inverse(problem.target)}
    for ns, q in ends.items():
        if np.all(np.isfinite(q)):
            markers.append(_line_strip(frame_id, ns, 0, arm.joint_positions(q), LINK_WIDTH, ns))

    text = _marker(frame_id, 'status', 0, Marker.TEXT_VIEW_FACING,
                   'status_ok' if result.outcome is Outcome.SUCCEEDED else 'status_failed')
    text.text = f'{title}\n{status_text(result)}' if title else status_text(result)
    # Above the outer reach circle, where no part of the arm can be.
    text.pose.position.y = arm.outer_radius + 0.1 + TEXT_HEIGHT * text.text.count('\n')
    text.scale.z = TEXT_HEIGHT
    markers.append(text)
    return MarkerArray(markers=markers)
