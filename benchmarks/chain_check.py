"""
An independent continuous checker of a chain's joint path: Pinocchio + coal on the URDF's meshes.

It shares nothing with the planner's robot model: the geometry is the URDF's own
``<collision>`` elements as coal loads them (meshes as triangle BVHs, primitives exact), the
kinematics is Pinocchio's, the motion bounds are :mod:`benchmarks.chain_check_model`'s.

The path is read as straight segments in joint space and checked by conservative advancement
(Zhang, Lee and Kim 2007): for each pair (a robot body and an obstacle, or two robot bodies on
links neither adjacent, nor disabled in the SRDF, nor fixed to each other), at ``s`` the exact
distance ``d`` is computed; no point of the pair moves more than ``step * B`` for a step
``step`` of ``s`` (``B`` the pair's motion bound over the whole segment), so ``s`` advances by
``(d - clearance) / B`` and every configuration skipped keeps the clearance; segments whose
whole motion bound fits in the spare distance are skipped at once. Far from contact lower
bounds stand in for the exact distance: the bodies' enclosing spheres, then their convex hulls
(a hull holds its mesh, so its distance is never larger).
A distance at most ``clearance + TOLERANCE`` (``TOLERANCE = 1e-6`` m) is a failure: the
checker never passes a path it could not advance along. The clearance is kept from the
obstacles (docs/cli.md: "between the robot's collision geometry and every obstacle"); two
links of the robot must keep ``self_clearance`` (default 0: not touch).

Meshes are surfaces to coal: an obstacle entirely inside a link's mesh has a positive distance.
A path that starts free cannot reach that state without touching the surface, so the start
configuration alone is also tested for containment (an obstacle's centre, or a vertex of
another body, inside a mesh: ray parity with trimesh).
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import time

import coal
import numpy as np
import pinocchio as pin
from trajga_ros.robot.obstacles import Obstacles

from benchmarks.chain_check_model import CheckerModel, obstacle_shapes, ray_parity

#: A pair whose distance is at most ``clearance + TOLERANCE`` (m) fails.
TOLERANCE = 1e-6
#: Above ``clearance + SPHERE_MARGIN`` (m) the enclosing spheres' distance is used.
SPHERE_MARGIN = 0.05
#: Above ``clearance + HULL_MARGIN`` (m) the convex hulls' distance is used (a lower bound).
HULL_MARGIN = 0.005


@dataclass(frozen=True)
class Verdict:
    """
    The checker's answer for one joint path.

    :param ok: True when every configuration on the path keeps the clearance.
    :param reason: why not (empty when ``ok``).
    :param segment: index of the first failing segment (-1 when ``ok``).
    :param s: where on it (0..1) the first failure is.
    :param configuration: the first failing configuration (rad or m), None when ``ok``.
    :param pair: the colliding pair's names (body, obstacle or body), None when ``ok``.
    :param distance: the exact distance (m) of that pair there (nan when ``ok``).
    :param min_distance: least exact distance (m) computed along the path (inf when the lower
        bounds kept every pair farther than ``HULL_MARGIN`` and none was needed).
    :param queries: distance computations made.
    :param seconds: wall time of the check.
    """

    ok: bool
    reason: str = ''
    segment: int = -1
    s: float = 0.0
    configuration: np.ndarray | None = None
    pair: tuple[str, str] | None = None
    distance: float = float('nan')
    min_distance: float = float('inf')
    queries: int = 0
    seconds: float = 0.0


@functools.lru_cache(maxsize=8)
def load_model(urdf: str, srdf: str | None, joint_names: tuple[str, ...],
               fixed_joints: tuple[tuple[str, float], ...], base_link: str) -> CheckerModel:
    """Load (once per argument set) the checker's model of a robot."""
    return CheckerModel(urdf, srdf, list(joint_names), dict(fixed_joints), base_link)


def check_path(urdf: str, srdf: str | None, joint_names: list[str] | tuple[str, ...],
               fixed_joints: dict[str, float] | None, base_link: str, obstacles: Obstacles,
               joint_path: np.ndarray, clearance: float) -> Verdict:
    """
    Check a joint path continuously against the URDF's collision geometry.

    :param urdf: the URDF file (meshes relative to it).
    :param srdf: the SRDF file or None.
    :param joint_names: the joints of the path's columns.
    :param fixed_joints: other movable joints' values (rad or m).
    :param base_link: the frame ``obstacles`` are given in.
    :param obstacles: the scene (m).
    :param joint_path: ``(m, n)`` configurations, read as straight segments.
    :param clearance: distance (m) to keep.
    :return: the verdict with the first failing configuration, pair and distance.
    """
    model = load_model(str(urdf), None if srdf is None else str(srdf), tuple(joint_names),
                       tuple(sorted((fixed_joints or {}).items())), base_link)
    return Checker(model, obstacles, clearance).check(joint_path)


class Checker:
    """
    Conservative advancement of one scene's pairs along joint paths.

    :param model: the robot.
    :param obstacles: the scene in ``base_link`` (m).
    :param clearance: distance (m) to keep from the obstacles.
    :param self_clearance: distance (m) two links of the robot keep.
    """

    def __init__(self, model: CheckerModel, obstacles: Obstacles, clearance: float,
                 self_clearance: float = 0.0) -> None:
        self.model = model
        self.clearance = float(clearance)
        self.self_clearance = float(self_clearance)
        self.obstacles = obstacle_shapes(model, obstacles)
        self.request = coal.DistanceRequest()
        self.result = coal.DistanceResult()
        self.queries = 0
        self.spheres = [coal.Sphere(b.sphere_radius) for b in model.bodies]
        # pairs: (body, other body or -1 - obstacle index)
        self.pairs = [(b, -1 - o) for b in range(len(model.bodies))
                      for o in range(len(self.obstacles))] + list(model.self_pairs)
        self.ancestors = [model.ancestors(b.joint) for b in model.bodies]
        self.levers = {pair: self.lever(pair) for pair in self.pairs}

    def pair_name(self, pair: tuple[int, int]) -> tuple[str, str]:
        """Name a pair's two members."""
        a, b = pair
        other = self.obstacles[-1 - b][0] if b < 0 else self.model.bodies[b].name
        return self.model.bodies[a].name, other

    def distance(self, pair: tuple[int, int], exact: bool, hull: bool = False) -> float:
        """
        Return the distance (m) of a pair after :meth:`CheckerModel.move`.

        :param exact: the geometry's own (meshes as BVHs); else a lower bound: the convex
            hulls' distance with ``hull``, the enclosing spheres' without.
        """
        a, b = pair
        self.queries += 1
        self.result.clear()
        first = self.model.body_pose(a)
        bodies = self.model.bodies
        if hull:
            other = (self.obstacles[-1 - b][1:] if b < 0
                     else (bodies[b].hull, _pose(self.model.body_pose(b))))
            return coal.distance(bodies[a].hull, _pose(first), other[0], other[1],
                                 self.request, self.result)
        if b < 0:
            _, shape, pose = self.obstacles[-1 - b]
            if not exact:
                center = self._sphere_center(a)
                return coal.distance(self.spheres[a], coal.Transform3s(np.eye(3), center),
                                     shape, pose, self.request, self.result)
            return coal.distance(self.model.bodies[a].shape, _pose(first), shape, pose,
                                 self.request, self.result)
        second = self.model.body_pose(b)
        if not exact:
            gap = np.linalg.norm(self._sphere_center(a) - self._sphere_center(b))
            return gap - self.spheres[a].radius - self.spheres[b].radius
        return coal.distance(self.model.bodies[a].shape, _pose(first),
                             self.model.bodies[b].shape, _pose(second), self.request,
                             self.result)

    def _sphere_center(self, body: int) -> np.ndarray:
        """World centre (m) of a body's enclosing sphere (given in its joint's frame)."""
        spec = self.model.bodies[body]
        return self.model.data.oMi[spec.joint].act(spec.sphere_center)

    def lever(self, pair: tuple[int, int]) -> np.ndarray:
        """
        Return ``L`` (m per rad, or 1 per m) with ``|dq| @ L`` the pair's relative motion bound.

        For an obstacle the body's radii; for two bodies the radii of each over the joints that
        move it and not the other (the joints moving both move them rigidly together).
        """
        a, b = pair
        radii = self.model.radii
        if b < 0:
            return radii[a].copy()
        column = {int(j): c for c, j in enumerate(self.model.joints)}
        lever = np.zeros(len(self.model.joints))
        for one, other in ((a, b), (b, a)):
            for j in self.ancestors[one] - self.ancestors[other]:
                lever[column[j]] += radii[one, column[j]]
        return lever

    def bound(self, pair: tuple[int, int], dq: np.ndarray) -> float:
        """How far (m) the pair's members move relative to each other over a whole segment."""
        return float(np.abs(dq) @ self.levers[pair])

    def keep(self, pair: tuple[int, int]) -> float:
        """Return the distance (m) a pair must keep."""
        return self.clearance if pair[1] < 0 else self.self_clearance

    def pair_distance(self, pair: tuple[int, int]) -> tuple[float, bool]:
        """
        Return a lower bound of a pair's distance (m) and whether it is the exact distance.

        The enclosing spheres' distance when it is over ``keep + SPHERE_MARGIN``; else the
        convex hulls' (GJK) when over ``keep + HULL_MARGIN``; else the exact one (BVH).
        """
        keep = self.keep(pair)
        rough = self.distance(pair, exact=False)
        if rough > keep + SPHERE_MARGIN:
            return rough, False
        hull = self.distance(pair, exact=False, hull=True)
        if hull > keep + HULL_MARGIN:
            return hull, False
        return self.distance(pair, exact=True), True

    def check(self, joint_path: np.ndarray) -> Verdict:
        """Check a path (``(m, n)``); see :func:`check_path`."""
        started = time.perf_counter()
        self.queries = 0
        path = np.atleast_2d(np.asarray(joint_path, dtype=float))
        if path.shape[1] != len(self.model.joints) or not np.all(np.isfinite(path)):
            raise ValueError(f'joint_path must be finite, shape (m, {len(self.model.joints)}), '
                             f'got {path.shape}')
        low, high = self.model.limits[:, 0] - 1e-9, self.model.limits[:, 1] + 1e-9
        outside = np.flatnonzero(np.any((path < low) | (path > high), axis=1))
        if len(outside):
            return self._finish(started, Verdict(
                ok=False, reason='outside the joint limits', segment=max(0, outside[0] - 1),
                s=1.0 if outside[0] else 0.0, configuration=path[outside[0]]))
        contained = self._contained(path[0])
        if contained is not None:
            return self._finish(started, Verdict(
                ok=False, reason='an obstacle or body lies inside a mesh', segment=0,
                configuration=path[0], pair=self.pair_name(contained), distance=0.0))
        deltas = np.diff(path, axis=0)
        first: tuple[int, float, tuple[int, int], float] | None = None
        least = np.inf
        for pair in self.pairs:
            limit = (len(path), 0.0) if first is None else first[:2]
            failed, low_d = self._walk(pair, path, deltas, limit)
            least = min(least, low_d)
            if failed is not None and (first is None or failed[:2] < first[:2]):
                first = (failed[0], failed[1], pair, failed[2])
        if first is None:
            return self._finish(started, Verdict(ok=True, min_distance=least))
        index, s, pair, distance = first
        last = index >= len(deltas)
        return self._finish(started, Verdict(
            ok=False, reason=f'{" and ".join(self.pair_name(pair))} within '
                             f'{self.keep(pair) + TOLERANCE:g} m ({distance:.6g} m)',
            segment=max(0, len(deltas) - 1) if last else index, s=1.0 if last and index else s,
            configuration=path[index] if last else path[index] + s * deltas[index],
            pair=self.pair_name(pair), distance=distance, min_distance=min(least, distance)))

    def _walk(self, pair: tuple[int, int], path: np.ndarray, deltas: np.ndarray,
              limit: tuple[int, float]) -> tuple[tuple[int, float, float] | None, float]:
        """
        Advance one pair along the whole path, up to ``limit`` = (segment, s).

        At a query the pair has ``d - keep`` of spare distance; the segments whose motion
        bound fits in it are skipped whole, and the next one is entered by ``spare / bound``.

        :return: ``((segment, s, distance), least)`` at the pair's first failure, or
            ``(None, least)``; ``least`` is the least exact distance computed (inf if none).
        """
        totals = np.abs(deltas) @ self.levers[pair]
        keep = self.keep(pair)
        index, s, least = 0, 0.0, np.inf
        while True:
            q = path[index] + s * deltas[index] if index < len(deltas) else path[index]
            self.model.move(q)
            d, exact = self.pair_distance(pair)
            if exact:
                least = min(least, d)
            if d - keep <= TOLERANCE:
                return (index, s, d), least
            spare = d - keep
            while index < len(deltas):
                need = totals[index] * (1.0 - s)
                if need < spare:  # the rest of this segment keeps the distance
                    spare -= need
                    index, s = index + 1, 0.0
                    continue
                s += spare / totals[index]
                break
            if index >= len(deltas) or (index, s) >= limit:
                return None, least

    def _contained(self, q: np.ndarray) -> tuple[int, int] | None:
        """Find a pair one of whose members lies inside the other's mesh at ``q`` (or None)."""
        self.model.move(q)
        poses = [self.model.body_pose(i) for i in range(len(self.model.bodies))]

        def inside(body: int, point: np.ndarray) -> bool:
            spec = self.model.bodies[body]
            if spec.triangles is None:
                return False  # a primitive is solid to coal: its distance is negative
            local = (spec.vertices - spec.placement.translation) @ spec.placement.rotation
            return ray_parity(local[spec.triangles], poses[body].actInv(point))

        for pair in self.pairs:
            a, b = pair
            if self.distance(pair, exact=False, hull=True) > 0.0:
                continue  # a hull holds its mesh: nothing outside it is inside the mesh
            if b < 0:
                if inside(a, np.asarray(self.obstacles[-1 - b][2].getTranslation())):
                    return pair
                continue
            for one, other in ((a, b), (b, a)):
                vertex = self.model.bodies[other].vertices[0]  # in its joint's frame
                if inside(one, self.model.data.oMi[self.model.bodies[other].joint].act(vertex)):
                    return pair
        return None

    def _finish(self, started: float, verdict: Verdict) -> Verdict:
        return Verdict(**{**verdict.__dict__, 'queries': self.queries,
                          'seconds': time.perf_counter() - started})

    def min_distance(self, q: np.ndarray) -> tuple[float, tuple[str, str]]:
        """Brute force: the least exact distance (m) over every pair at ``q``, and the pair."""
        self.model.move(np.asarray(q, dtype=float))
        best, which = np.inf, None
        for pair in self.pairs:
            d = self.distance(pair, exact=True)
            if d < best:
                best, which = d, pair
        return best, (self.pair_name(which) if which is not None else ('', ''))

    def min_margin(self, q: np.ndarray) -> float:
        """Brute force: least exact ``distance - kept distance`` (m) over every pair at ``q``."""
        self.model.move(np.asarray(q, dtype=float))
        return min((self.distance(p, exact=True) - self.keep(p) for p in self.pairs),
                   default=np.inf)


def _pose(pose: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(pose.rotation, pose.translation)
