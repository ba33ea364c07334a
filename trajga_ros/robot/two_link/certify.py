"""
The exact continuous certificate of two-link joint paths, compiled when the kernels run.

:func:`interval_safety_axis_first` gives the result of
:func:`trajga_ros.robot.two_link.collision.interval_safety_axis_first` (the numpy reference,
whose module docstring has the argument) through
:func:`trajga_ros.fast.population.certify_paths` when :func:`trajga_ros.fast.available`, or
when ``compiled=True`` is asked for; the reference otherwise.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros import fast
from trajga_ros.robot.two_link import collision
from trajga_ros.robot.two_link.collision import Scene


def interval_safety_axis_first(q_path: ArrayLike, link_lengths: ArrayLike, scene: Scene,
                               margin: float = 0.0, subdivisions: int = 0,
                               second_look: bool = True, *, compiled: bool | None = None
                               ) -> NDArray[np.bool_]:
    """
    Certify every interval of two-link joint paths against point obstacles (exact, continuous).

    :param q_path: joint angles (rad), shape ``(2, ..., steps + 1)``.
    :param link_lengths: ``(l1, l2)`` (m).
    :param scene: the point obstacles and their clearance (m).
    :param margin: extra distance (m) beyond the clearance.
    :param subdivisions: how many times an interval may be halved.
    :param second_look: whether an interval the first test cannot certify is looked at again.
    :param compiled: True: the kernels (:class:`trajga_ros.fast.KernelsUnavailable` when they
        cannot be loaded); False: the reference; None (default): :func:`trajga_ros.fast.available`.
        A planar arm of another number of links always runs the reference.
    :return: certified intervals, shape ``(..., steps)``.
    """
    q_path = np.asarray(q_path, dtype=float)
    lengths = np.ascontiguousarray(link_lengths, dtype=float).reshape(-1)
    if compiled is None:
        compiled = fast.available()
    # The kernels are the two-link arm's; the reference takes planar arms of any links.
    if not compiled or len(lengths) != 2 or q_path.ndim < 2 or len(q_path) != 2 \
            or q_path.shape[-1] < 1:
        return collision.interval_safety_axis_first(q_path, lengths, scene, margin,
                                                    subdivisions, second_look)
    # The kernels' one signature: C-contiguous, writable float64 (trajga_ros.fast.interface).
    obstacles = np.require(np.reshape(scene.obstacles, (-1, 2)), np.float64, ['C', 'W', 'A'])
    lengths = np.require(lengths, np.float64, ['C', 'W', 'A'])
    batch = q_path.shape[1:-1]
    flat = np.require(q_path.reshape(2, -1, q_path.shape[-1]), np.float64, ['C', 'W', 'A'])
    safe = fast.kernels().certify_paths(flat, lengths, obstacles,
                                        np.hypot(obstacles[:, 0], obstacles[:, 1]),
                                        float(scene.clearance), float(margin), int(subdivisions),
                                        bool(second_look))
    return safe.reshape(batch + (q_path.shape[-1] - 1,))
