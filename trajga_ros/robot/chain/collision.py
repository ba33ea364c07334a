"""
The chain's collision model: covering spheres per link, self pairs, levers of the joints.

Spheres sit in their segments' frames (:mod:`.model`). A configuration's checked distances are
one vector: each sphere's least distance to the obstacles (``S`` entries), then each self pair
of links' least sphere-sphere distance (``P`` entries); the clearance is its minimum.

**Levers** (the motion bound of the certificate, :mod:`.certificate`): over a straight segment
``q_a -> q_b`` a point ``x`` rigid in segment ``s`` moves with speed
``|sum_i dq_i a_i x (x - o_i)| <= sum_{i <= s} |dq_i| R_i(x)``, where for a revolute joint
``R_i(x)`` bounds ``x``'s distance to joint ``i``'s axis and for a prismatic one ``R_i = 1``;
so it moves at most ``sum_i R_i |dq_i|``. ``R_i`` here, for every configuration: for ``i = s``
the exact distance of the (fixed) centre to the axis; for ``i < s`` the triangle inequality
along the chain, ``sum_{m=i+1..s} |t(P_m)| + sum_{prismatic m in i..s} max|q_m| + |c|`` (the
lengths of the constant offsets, the prismatic travel, the centre's offset in its segment).
A self pair of links in segments ``s1 < s2`` moves relative to itself by joints ``s1 + 1 .. s2``
only (distances are frame-invariant): its bound is the largest over the second link's spheres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.robot.chain import distance, kinematics
from trajga_ros.robot.chain.covering import Covering
from trajga_ros.robot.chain.model import ChainModel
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class SphereModel:
    """
    Every covering sphere of a chain, and what the clearance and the certificate need.

    :param segment: ``(S,)`` segment of each sphere (-1 = base); :param link: ``(S,)`` index
        into :attr:`link_names`; :param local: ``(S, 3)`` centres in the segment frames (m);
        :param radii: ``(S,)`` (m).
    :param levers: ``(n, S)`` the bounds ``R_i`` of each sphere's centre (m, or 1 for a
        prismatic joint); 0 for joints that do not move it.
    :param pairs: ``(P, 2)`` link indices of the self pairs; :param pair_levers: ``(n, P)``.
    :param bounds: ``(L,)`` each link covering's bound (m).
    :param cluster_start: ``(C + 1,)`` the spheres of each cluster (a link's spheres are
        grouped into clusters of nearby ones, contiguous); :param link_clusters: ``(L + 1,)``
        the clusters of each link (the kernels' hierarchy).
    """

    link_names: tuple[str, ...]
    segment: IntArray
    link: IntArray
    local: FloatArray
    radii: FloatArray
    levers: FloatArray
    pairs: IntArray
    pair_levers: FloatArray
    bounds: FloatArray
    cluster_start: IntArray
    link_clusters: IntArray

    @property
    def size(self) -> int:
        """Entries of the distance vector: ``S + P``."""
        return len(self.radii) + len(self.pairs)


#: Most spheres in one cluster of the hierarchy.
CLUSTER = 8


def _clusters(centers: FloatArray) -> list[IntArray]:
    """Split sphere indices by halving along the widest axis until each has <= CLUSTER."""
    todo, done = [np.arange(len(centers))], []
    while todo:
        group = todo.pop()
        if len(group) <= CLUSTER:
            done.append(group)
            continue
        axis = int(np.argmax(np.ptp(centers[group], axis=0)))
        order = group[np.argsort(centers[group, axis], kind='stable')]
        todo += [order[len(order) // 2:], order[:len(order) // 2]]
    return done


def build(model: ChainModel, coverings: list[Covering]) -> SphereModel:
    """Assemble the sphere model of ``model`` from one covering per :attr:`ChainModel.links`."""
    cluster_start, link_clusters, ordered = [0], [0], []
    for c in coverings:
        groups = _clusters(c.centers)
        for group in groups:
            cluster_start.append(cluster_start[-1] + len(group))
        link_clusters.append(link_clusters[-1] + len(groups))
        order = np.concatenate(groups)
        ordered.append(Covering(c.centers[order], c.radii[order], c.bound))
    coverings = ordered
    segment = np.concatenate([np.full(len(c.radii), part.segment)
                              for part, c in zip(model.links, coverings)]).astype(np.int64)
    link = np.concatenate([np.full(len(c.radii), k)
                           for k, c in enumerate(coverings)]).astype(np.int64)
    local = np.concatenate([c.centers for c in coverings])
    radii = np.concatenate([c.radii for c in coverings])
    levers = _levers(model, segment, local)
    pairs = np.array(model.self_pairs(), dtype=np.int64).reshape(-1, 2)
    pair_levers = np.zeros((model.dof, len(pairs)))
    for p, (first, second) in enumerate(pairs):
        if model.links[first].segment > model.links[second].segment:
            first, second = second, first
        low = model.links[first].segment
        mine = link == second
        lever = levers[:, mine].max(axis=1)
        lever[:low + 1] = 0.0  # joints up to the first link's segment move both alike
        pair_levers[:, p] = lever
    return SphereModel(tuple(part.name for part in model.links), segment, link, local, radii,
                       levers, pairs, pair_levers, np.array([c.bound for c in coverings]),
                       np.array(cluster_start, dtype=np.int64),
                       np.array(link_clusters, dtype=np.int64))


def _levers(model: ChainModel, segment: IntArray, local: FloatArray) -> FloatArray:
    """Compute the bounds ``R_i`` of the module docstring, ``(n, S)``."""
    n = model.dof
    offset = np.linalg.norm(model.offsets[:, :3, 3], axis=1)  # |t(P_m)|
    travel = np.where(model.prismatic, np.max(np.abs(model.limits), axis=1), 0.0)
    levers = np.zeros((n, len(segment)))
    reach = np.linalg.norm(local, axis=1)
    for s in range(n):  # the spheres of each segment at once
        mine = np.flatnonzero(segment == s)
        if not len(mine):
            continue
        for i in range(s + 1):
            if model.prismatic[i]:
                levers[i, mine] = 1.0
            elif i == s:
                levers[i, mine] = np.linalg.norm(np.cross(local[mine], model.axes[i]), axis=1)
            else:
                levers[i, mine] = offset[i + 1:s + 1].sum() + travel[i:s + 1].sum() + reach[mine]
    return levers


def centers(model: ChainModel, spheres: SphereModel, q: ArrayLike) -> FloatArray:
    """World centres ``(..., S, 3)`` (m) of every sphere at configurations ``(..., n)``."""
    rotations, origins = kinematics.segment_frames(model, q)
    return kinematics.sphere_centers(rotations, origins, spheres.segment, spheres.local)


def distances(model: ChainModel, spheres: SphereModel, q: ArrayLike,
              obstacles: Obstacles) -> FloatArray:
    """Compute the distance vector ``(..., S + P)`` (m) of the module docstring (numpy)."""
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, q.shape[-1])
    # In chunks: the largest self pair's sphere pairs of every configuration at once.
    sizes = np.bincount(spheres.link, minlength=len(spheres.link_names))
    largest = max((int(sizes[a] * sizes[b]) for a, b in spheres.pairs), default=0)
    chunk = max(1, int(4e6 // max(largest + len(spheres.radii), 1)))
    out = np.concatenate([_distances(model, spheres, flat[i:i + chunk], obstacles)
                          for i in range(0, len(flat), chunk)]) if len(flat) \
        else np.zeros((0, spheres.size))
    return out.reshape(q.shape[:-1] + (spheres.size,))


def _distances(model: ChainModel, spheres: SphereModel, q: FloatArray,
               obstacles: Obstacles) -> FloatArray:
    """:func:`distances` of configurations ``(m, n)``."""
    world = centers(model, spheres, q)
    to_obstacles = distance.to_obstacles(world, spheres.radii, obstacles)
    if not len(spheres.pairs):
        return to_obstacles
    self_pairs = np.empty(world.shape[:-2] + (len(spheres.pairs),))
    for p, (first, second) in enumerate(spheres.pairs):
        a, b = np.flatnonzero(spheres.link == first), np.flatnonzero(spheres.link == second)
        gap = (np.linalg.norm(world[..., a, None, :] - world[..., None, b, :], axis=-1)
               - spheres.radii[a, None] - spheres.radii[b])
        self_pairs[..., p] = gap.min(axis=(-2, -1))
    return np.concatenate([to_obstacles, self_pairs], axis=-1)


def motion_bounds(spheres: SphereModel, dq: ArrayLike) -> FloatArray:
    """Bound how far (m) each entry's geometry moves over a segment ``dq``: ``(..., S + P)``."""
    magnitude = np.abs(np.asarray(dq, dtype=float))
    return np.concatenate([magnitude @ spheres.levers, magnitude @ spheres.pair_levers], axis=-1)
