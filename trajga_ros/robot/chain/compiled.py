"""
The chain's collision model packed for the compiled kernels (:mod:`trajga_ros.fast.chain_kernels`).

:class:`Packed` holds the model's arrays in the kernels' one layout (C-contiguous float64 and
int64) and packs an obstacle set into one table (kind, position, sizes, rotation per
obstacle: points and spheres kind 0, boxes 1, cylinders 2). Lengths in metres.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from trajga_ros.fast import chain_kernels
from trajga_ros.robot.chain.collision import SphereModel
from trajga_ros.robot.chain.model import ChainModel
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]


def _f(array: object) -> FloatArray:
    return np.require(array, np.float64, ['C', 'W', 'A'])


def _i(array: object) -> NDArray[np.int64]:
    return np.require(array, np.int64, ['C', 'W', 'A'])


def bounding(spheres: SphereModel, start: NDArray[np.int64]) -> tuple[FloatArray, FloatArray,
                                                                      NDArray[np.int64]]:
    """
    One sphere per group of consecutive spheres (``start``: group starts), holding them all.

    Centre: the middle of the group's box (segment frame, m); radius: the largest
    ``|c_k - c| + r_k``. :return: centres ``(G, 3)``, radii ``(G,)``, segments ``(G,)``.
    """
    count = len(start) - 1
    centres, radii, segments = np.zeros((count, 3)), np.zeros(count), np.zeros(count, int)
    for g in range(count):
        mine = slice(start[g], start[g + 1])
        low = np.min(spheres.local[mine] - spheres.radii[mine, None], axis=0)
        high = np.max(spheres.local[mine] + spheres.radii[mine, None], axis=0)
        centres[g] = (low + high) / 2.0
        radii[g] = np.max(np.linalg.norm(spheres.local[mine] - centres[g], axis=1)
                          + spheres.radii[mine]) * (1.0 + 1e-12)
        segments[g] = spheres.segment[start[g]]
    return centres, radii, segments


class Packed:
    """A chain model in the kernels' layout; :meth:`bind` packs obstacles."""

    def __init__(self, chain: ChainModel, spheres: SphereModel) -> None:
        if np.any(np.diff(spheres.link) < 0):
            raise ValueError('the spheres must be grouped by link')
        link_start = spheres.cluster_start[spheres.link_clusters]
        clusters = bounding(spheres, spheres.cluster_start)
        links = bounding(spheres, link_start)
        self.model = (np.require(chain.prismatic, np.bool_, ['C', 'W', 'A']), _f(chain.axes),
                      _f(chain.offsets), _i(spheres.segment), _f(spheres.local),
                      _f(spheres.radii), _i(spheres.cluster_start), _i(spheres.link_clusters),
                      _i(clusters[2]), _f(clusters[0]), _f(clusters[1]), _i(links[2]),
                      _f(links[0]), _f(links[1]), _i(spheres.pairs.reshape(-1, 2)))
        self.levers = _f(np.concatenate([spheres.levers, spheres.pair_levers], axis=1))
        # Per link (kernel order) the largest lever of its spheres: the adaptive cutoffs'.
        self.link_levers = _f(np.stack([spheres.levers[:, start:end].max(axis=1, initial=0.0)
                                        for start, end in zip(link_start[:-1], link_start[1:])],
                                       axis=1) if len(link_start) > 1
                              else np.zeros((chain.dof, 0)))
        self.dof = chain.dof

    @staticmethod
    def bind(obstacles: Obstacles) -> tuple:
        """Pack the obstacle table ``(kinds, positions, sizes, rotations)``."""
        eye = np.eye(3)
        p, s, b, c = (len(obstacles.points), len(obstacles.sphere_centers),
                      len(obstacles.box_centers), len(obstacles.cylinder_centers))
        kinds = np.concatenate([np.zeros(p + s), np.ones(b), np.full(c, 2)])
        positions = np.concatenate([np.reshape(obstacles.points, (-1, 3)),
                                    np.reshape(obstacles.sphere_centers, (-1, 3)),
                                    np.reshape(obstacles.box_centers, (-1, 3)),
                                    np.reshape(obstacles.cylinder_centers, (-1, 3))])
        sizes = np.zeros((p + s + b + c, 3))
        sizes[p:p + s, 0] = obstacles.sphere_radii
        sizes[p + s:p + s + b] = np.reshape(obstacles.box_half_sizes, (-1, 3))
        sizes[p + s + b:, 0] = obstacles.cylinder_radii
        sizes[p + s + b:, 1] = obstacles.cylinder_half_lengths
        rotations = np.concatenate([np.broadcast_to(eye, (p + s, 3, 3)),
                                    np.reshape(obstacles.box_rotations, (-1, 3, 3)),
                                    np.reshape(obstacles.cylinder_rotations, (-1, 3, 3))])
        return (_i(kinds), _f(positions), _f(sizes), _f(rotations))

    def distances(self, q: FloatArray, table: tuple, cutoff: float = np.inf) -> FloatArray:
        """Distance vectors ``(..., S + P)`` (m); ``cutoff`` as in the kernels' docstring."""
        flat = _f(np.reshape(q, (-1, self.dof)))
        out = chain_kernels.distances_many(flat, self.model, table, float(cutoff))
        return out.reshape(np.shape(q)[:-1] + (out.shape[-1],))

    def clearance(self, q: FloatArray, table: tuple, cutoff: float = np.inf) -> FloatArray:
        """Least entry (m) of each configuration's distance vector, ``(...)``."""
        flat = _f(np.reshape(q, (-1, self.dof)))
        return chain_kernels.clearance_many(flat, self.model, table,
                                            float(cutoff)).reshape(np.shape(q)[:-1])

    def certify(self, q_path: FloatArray, table: tuple, clearance: float, max_depth: int,
                cutoff: float | None = None, span: bool = False) -> NDArray[np.bool_]:
        """
        Certify the segments of ``(..., steps + 1, n)``: ``(..., steps)``.

        :param cutoff: distance (m) from which bounding spheres stand for their spheres
            (default: adaptive, :mod:`trajga_ros.fast.chain_kernels`; ``inf``: the reference's
            verdicts exactly; any value certifies only what the reference certifies).
        :param span: from each end up to the first refused segment only (the rest False).
        """
        shape = np.shape(q_path)
        flat = _f(np.reshape(q_path, (-1, shape[-2], self.dof)))
        out = chain_kernels.certify_paths(flat, self.model, table, self.levers,
                                          self.link_levers, float(clearance),
                                          np.inf if cutoff is None else float(cutoff),
                                          cutoff is None, int(max_depth), bool(span))
        return out.reshape(shape[:-2] + (shape[-2] - 1,))
