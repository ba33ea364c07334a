"""
Obstacles in the planning frame: points, spheres, boxes and cylinders, as plain arrays.

The same set serves every robot; each implementation turns it into what its checks need.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def _empty(width: int) -> FloatArray:
    return np.zeros((0, width))


def _empty_rotations() -> FloatArray:
    return np.zeros((0, 3, 3))


@dataclass(frozen=True)
class Obstacles:
    """
    A scene's obstacles (m), each kind an array with one row per obstacle.

    :param points: ``(p, 3)``.
    :param spheres: centres ``(s, 3)``; radii in :attr:`sphere_radii` ``(s,)``.
    :param box_centers: ``(b, 3)``; :attr:`box_half_sizes` ``(b, 3)``; :attr:`box_rotations`
        ``(b, 3, 3)`` (columns: the box's axes in the planning frame).
    :param cylinder_centers: ``(c, 3)``; :attr:`cylinder_radii` ``(c,)``,
        :attr:`cylinder_half_lengths` ``(c,)``, :attr:`cylinder_rotations` ``(c, 3, 3)`` (the
        axis is the local z, the third column).
    """

    points: FloatArray = field(default_factory=lambda: _empty(3))
    sphere_centers: FloatArray = field(default_factory=lambda: _empty(3))
    sphere_radii: FloatArray = field(default_factory=lambda: np.zeros(0))
    box_centers: FloatArray = field(default_factory=lambda: _empty(3))
    box_half_sizes: FloatArray = field(default_factory=lambda: _empty(3))
    box_rotations: FloatArray = field(default_factory=_empty_rotations)
    cylinder_centers: FloatArray = field(default_factory=lambda: _empty(3))
    cylinder_radii: FloatArray = field(default_factory=lambda: np.zeros(0))
    cylinder_half_lengths: FloatArray = field(default_factory=lambda: np.zeros(0))
    cylinder_rotations: FloatArray = field(default_factory=_empty_rotations)

    @property
    def count(self) -> int:
        """How many obstacles of every kind together."""
        return (len(self.points) + len(self.sphere_centers) + len(self.box_centers)
                + len(self.cylinder_centers))
