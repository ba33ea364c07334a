"""
The independent checker's robot: Pinocchio kinematics and coal geometry from a URDF.

Nothing here comes from the planner's robot model (:mod:`trajga_ros.robot.chain`): the URDF is
read by Pinocchio (``pin.buildModelsFromUrdf``, meshes through coal as triangle BVHs), the
SRDF's ``<disable_collisions>`` and the URDF's link tree by :mod:`xml.etree`, and the motion
bounds of conservative advancement are computed here from the meshes' vertices and
Pinocchio's joint placements.

Motion bound (Schwarzer, Saha and Latombe 2005; Zhang, Lee and Kim 2007, C2A): on a straight
joint-space segment ``q(s) = q_a + s (q_b - q_a)``, ``s`` in [0, 1], a point ``p`` of a body
below revolute joints ``i`` moves at most ``s * sum_i |dq_i| R_i`` (m), where ``R_i`` bounds
``|p - o_i|``, ``o_i`` a point of joint ``i``'s axis; a prismatic joint contributes ``|dq_i|``.
``R_i`` is the sum of the joint-to-joint offsets from ``i`` down to the body's joint (each
``|t_k|`` plus, for a prismatic joint on the way, its largest ``|q|``) plus the largest distance
of the body's geometry from its joint's origin: constant, independent of the configuration.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import xml.etree.ElementTree as ET

import coal
import numpy as np
import pinocchio as pin
from scipy.spatial import ConvexHull
from trajga_ros.robot.obstacles import Obstacles


@dataclass(frozen=True)
class Body:
    """
    One collision geometry of the robot.

    :param name: the geometry's name (``<link>_<index>``).
    :param link: the URDF link it belongs to.
    :param joint: the index of the (reduced) Pinocchio joint that moves it (0: fixed).
    :param placement: its pose in that joint's frame.
    :param shape: the coal geometry (a mesh BVH or a primitive).
    :param radius: largest distance (m) of its points from the joint frame's origin.
    :param sphere_center: centre (m) of a sphere enclosing it, in the joint's frame.
    :param sphere_radius: that sphere's radius (m).
    :param vertices: the geometry's vertices in the joint frame (m), for containment tests.
    :param triangles: triangle indices of a mesh, None for a primitive.
    :param hull: the mesh's convex hull (coal ``Convex``; the primitive itself for one), whose
        distance is a lower bound of the mesh's.
    """

    name: str
    link: str
    joint: int
    placement: pin.SE3
    shape: object
    radius: float
    sphere_center: np.ndarray
    sphere_radius: float
    vertices: np.ndarray
    triangles: np.ndarray | None
    hull: object


class CheckerModel:
    """
    The robot of a URDF for the independent checker, with the planned joints free.

    :param urdf: the URDF file; mesh paths in it are relative to it.
    :param srdf: the SRDF file (disabled collision pairs), or None.
    :param joint_names: the planned joints, in the order of a joint vector.
    :param fixed_joints: other movable joints held at these values (rad or m); the rest at 0.
    :param base_link: the frame the joint path's scene is given in (must not move).
    :raises ValueError: for an unknown joint or link, a moving ``base_link``, or an
        unsupported joint or geometry.
    """

    def __init__(self, urdf: str | Path, srdf: str | Path | None, joint_names: list[str],
                 fixed_joints: dict[str, float] | None, base_link: str) -> None:
        urdf = Path(urdf)
        full, geometry, _ = pin.buildModelsFromUrdf(str(urdf), str(urdf.parent))
        fixed_joints = dict(fixed_joints or {})
        for name in list(joint_names) + list(fixed_joints):
            if not full.existJointName(name):
                raise ValueError(f'joint {name!r} is not a movable joint of {urdf}')
        reference = pin.neutral(full)
        lock = []
        for index in range(1, full.njoints):
            name = full.names[index]
            if name in joint_names:
                continue
            lock.append(index)
            _set_joint(full, reference, index, fixed_joints.get(name, 0.0))
        self.model, self.geometry = pin.buildReducedModel(full, geometry, lock, reference)
        self.data = self.model.createData()
        self.joint_names = tuple(joint_names)
        self.joints = [int(self.model.getJointId(n)) for n in joint_names]
        self.q_template = pin.neutral(self.model)
        # one entry per joint (no continuous joint): q goes straight into these indices
        self.simple = np.array([self.model.joints[j].idx_q for j in self.joints]) \
            if all(self.model.joints[j].nq == 1 for j in self.joints) else None
        self.prismatic = np.array([_is_prismatic(self.model.joints[j]) for j in self.joints])
        self.limits = np.array([_limits(self.model, int(j)) for j in self.joints])
        if not self.model.existFrame(base_link):
            raise ValueError(f'base_link {base_link!r} is not a link of {urdf}')
        frame = self.model.frames[self.model.getFrameId(base_link)]
        if frame.parentJoint != 0:
            raise ValueError(f'base_link {base_link!r} moves with joint '
                             f'{self.model.names[frame.parentJoint]!r}')
        self.world_from_base = frame.placement
        self.bodies = tuple(_body(self.model, g) for g in self.geometry.geometryObjects)
        self.radii = self._joint_radii()
        self.self_pairs = self._self_pairs(urdf, srdf)

    # --- kinematics ---------------------------------------------------------------------------

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration vector of a joint vector ``q`` (rad or m)."""
        full = self.q_template.copy()
        if self.simple is not None:
            full[self.simple] = q
            return full
        for value, joint in zip(q, self.joints):
            _set_joint(self.model, full, int(joint), float(value))
        return full

    def placements(self, q: np.ndarray) -> list[coal.Transform3s]:
        """Every body's pose in the world (Pinocchio's root frame) at ``q``."""
        pin.forwardKinematics(self.model, self.data, self.configuration(q))
        return [_transform(self.data.oMi[b.joint] * b.placement) for b in self.bodies]

    def body_pose(self, index: int) -> pin.SE3:
        """Pose of body ``index`` after the last :meth:`placements` or :meth:`move`."""
        body = self.bodies[index]
        return self.data.oMi[body.joint] * body.placement

    def move(self, q: np.ndarray) -> None:
        """Forward kinematics at ``q``; read poses with :meth:`body_pose`."""
        pin.forwardKinematics(self.model, self.data, self.configuration(q))

    def joint_origin(self, joint: int) -> np.ndarray:
        """World position (m) of a joint's frame after the last :meth:`move`."""
        return self.data.oMi[joint].translation

    # --- bounds -------------------------------------------------------------------------------

    def _joint_radii(self) -> np.ndarray:
        """``R[b, j]``: motion (m) of body ``b`` per unit rotation (or m) of planned joint j."""
        radii = np.zeros((len(self.bodies), len(self.joints)))
        column = {int(j): c for c, j in enumerate(self.joints)}
        for b, body in enumerate(self.bodies):
            reach = body.radius
            joint = body.joint
            while joint != 0:
                c = column[joint]
                radii[b, c] = 1.0 if self.prismatic[c] else reach
                # |o_j - o_parent| <= |t_j| (+ the largest |q_j| of a prismatic joint j)
                reach += float(np.linalg.norm(self.model.jointPlacements[joint].translation))
                if self.prismatic[c]:
                    reach += float(np.max(np.abs(self.limits[c])))
                joint = self.model.parents[joint]
        return radii

    def ancestors(self, joint: int) -> set[int]:
        """Return the joints (reduced indices) that move ``joint``'s body, itself included."""
        found = set()
        while joint != 0:
            found.add(joint)
            joint = self.model.parents[joint]
        return found

    def _self_pairs(self, urdf: Path, srdf: str | Path | None) -> tuple[tuple[int, int], ...]:
        """Body pairs on links neither adjacent, nor disabled, nor fixed to each other."""
        adjacent = _adjacent_links(urdf)
        disabled = _disabled_pairs(srdf) if srdf is not None else set()
        pairs = []
        for a, first in enumerate(self.bodies):
            for b in range(a + 1, len(self.bodies)):
                second = self.bodies[b]
                link_pair = frozenset((first.link, second.link))
                if (first.joint == second.joint or first.link == second.link
                        or link_pair in adjacent or link_pair in disabled):
                    continue
                pairs.append((a, b))
        return tuple(pairs)


def _set_joint(model: pin.Model, q: np.ndarray, joint: int, value: float) -> None:
    """Write a joint value into Pinocchio's configuration (continuous joints: cos, sin)."""
    jm = model.joints[joint]
    if jm.nq == 1:
        q[jm.idx_q] = value
    elif jm.nq == 2:
        q[jm.idx_q:jm.idx_q + 2] = (np.cos(value), np.sin(value))
    else:
        raise ValueError(f'joint {model.names[joint]!r} ({jm.shortname()}) is not revolute, '
                         f'continuous or prismatic')


def _limits(model: pin.Model, joint: int) -> tuple[float, float]:
    """``(lower, upper)`` of a joint (rad or m); a continuous joint has none."""
    jm = model.joints[joint]
    if jm.nq != 1:
        return -np.inf, np.inf
    return model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]


def _is_prismatic(joint: object) -> bool:
    kind = joint.shortname()
    return kind.startswith('JointModelP')


def _transform(pose: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(pose.rotation, pose.translation)


def _body(model: pin.Model, obj: pin.GeometryObject) -> Body:
    """Make a body, its radius from its own vertices (or its primitive's extent)."""
    shape = obj.geometry
    triangles = None
    if isinstance(shape, coal.BVHModelBase):
        local = np.asarray(shape.vertices(), dtype=float)
        triangles = np.array([[t[0], t[1], t[2]] for t in
                              (shape.tri_indices(i) for i in range(shape.num_tris))])
    elif isinstance(shape, coal.Box):
        half = np.asarray(shape.halfSide)
        local = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    elif isinstance(shape, coal.Cylinder):
        local = _cylinder_corners(shape.radius, shape.halfLength)
    elif isinstance(shape, coal.Sphere):
        local = _cylinder_corners(shape.radius, shape.radius)  # its bounding box's corners
    elif isinstance(shape, coal.Capsule):
        local = _cylinder_corners(shape.radius, shape.halfLength + shape.radius)
    else:
        raise ValueError(f'geometry {obj.name!r}: unsupported shape {type(shape).__name__}')
    vertices = local @ obj.placement.rotation.T + obj.placement.translation
    center = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    hull = shape if triangles is None else _convex_hull(local)
    return Body(name=obj.name, link=model.frames[obj.parentFrame].name, joint=obj.parentJoint,
                placement=obj.placement, shape=shape,
                radius=float(np.max(np.linalg.norm(vertices, axis=1))),
                sphere_center=center,
                sphere_radius=float(np.max(np.linalg.norm(vertices - center, axis=1))),
                vertices=vertices, triangles=triangles, hull=hull)


def _convex_hull(points: np.ndarray) -> object:
    """Build the convex hull (Qhull through scipy) of a mesh's vertices as a coal ``Convex``."""
    hull = ConvexHull(points)
    index = {int(v): i for i, v in enumerate(hull.vertices)}
    corners, triangles = coal.StdVec_Vec3s(), coal.StdVec_Triangle()
    for v in hull.vertices:
        corners.append(np.asarray(points[v], dtype=float))
    for a, b, c in hull.simplices:
        triangles.append(coal.Triangle(index[int(a)], index[int(b)], index[int(c)]))
    return coal.Convex(corners, triangles)


def _cylinder_corners(radius: float, half_length: float) -> np.ndarray:
    """Corners of the box around a z-axis cylinder: covers it, so distances bound it."""
    return np.array([[x, y, z] for x in (-radius, radius) for y in (-radius, radius)
                     for z in (-half_length, half_length)])


def _adjacent_links(urdf: Path) -> set[frozenset[str]]:
    """Pairs of links joined by one joint of the URDF (any type)."""
    root = ET.parse(urdf).getroot()
    pairs = set()
    for joint in root.iter('joint'):
        parent, child = joint.find('parent'), joint.find('child')
        if parent is not None and child is not None:
            pairs.add(frozenset((parent.get('link'), child.get('link'))))
    return pairs


def _disabled_pairs(srdf: str | Path) -> set[frozenset[str]]:
    """Read the SRDF's ``<disable_collisions link1 link2>`` pairs."""
    root = ET.parse(srdf).getroot()
    return {frozenset((e.get('link1'), e.get('link2'))) for e in root.iter('disable_collisions')}


def obstacle_shapes(model: CheckerModel, obstacles: Obstacles) -> list[tuple[str, object,
                                                                           coal.Transform3s]]:
    """Coal primitives of the obstacles, posed in Pinocchio's world (points: spheres of 0 m)."""
    shapes = []
    to_world = model.world_from_base

    def add(name: str, shape: object, rotation: np.ndarray, center: np.ndarray) -> None:
        pose = to_world * pin.SE3(np.asarray(rotation, float), np.asarray(center, float))
        shapes.append((name, shape, coal.Transform3s(pose.rotation, pose.translation)))

    for i, p in enumerate(obstacles.points):
        add(f'point[{i}]', coal.Sphere(0.0), np.eye(3), p)
    for i, (c, r) in enumerate(zip(obstacles.sphere_centers, obstacles.sphere_radii)):
        add(f'sphere[{i}]', coal.Sphere(float(r)), np.eye(3), c)
    for i, (c, h, rot) in enumerate(zip(obstacles.box_centers, obstacles.box_half_sizes,
                                        obstacles.box_rotations)):
        add(f'box[{i}]', coal.Box(*(2.0 * np.asarray(h, float))), rot, c)
    for i, (c, r, h, rot) in enumerate(zip(obstacles.cylinder_centers, obstacles.cylinder_radii,
                                           obstacles.cylinder_half_lengths,
                                           obstacles.cylinder_rotations)):
        add(f'cylinder[{i}]', coal.Cylinder(float(r), 2.0 * float(h)), rot, c)
    return shapes


def ray_parity(triangles: np.ndarray, point: np.ndarray) -> bool:
    """
    Whether ``point`` is inside a closed triangle mesh ``(t, 3, 3)``: the parity of crossings.

    Three rays in fixed skew directions (Moller and Trumbore 1997's ray-triangle test) vote, so
    a ray through an edge does not decide alone.
    """
    votes = 0
    for direction in _RAYS:
        e1, e2 = triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]
        h = np.cross(direction, e2)
        a = np.einsum('ij,ij->i', e1, h)
        ok = np.abs(a) > 1e-12
        f = np.where(ok, 1.0 / np.where(ok, a, 1.0), 0.0)
        s = point - triangles[:, 0]
        u = f * np.einsum('ij,ij->i', s, h)
        qv = np.cross(s, e1)
        v = f * (qv @ direction)
        t = f * np.einsum('ij,ij->i', e2, qv)
        hits = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        votes += int(np.count_nonzero(hits)) % 2
    return votes >= 2


_RAYS = np.array([[0.5773, 0.5774, 0.5775], [-0.2672, 0.5345, 0.8018],
                  [0.8729, -0.2182, -0.4364]])
