"""
What crosses into the compiled kernels: named, checked argument bundles and shared constants.

The kernels are compiled for one signature: C-contiguous, writable arrays of one dtype each. A
wrong dtype or shape would be compiled afresh (seconds, inside a plan) or read out of bounds
inside ``nopython`` code; so the bundles here are checked once, when they are built, and the
entry points take them by name. This module imports neither numba nor any other part of
trajga_ros, so the numpy reference reads its constants without the kernels.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

#: A joint angle within this distance (rad) of a joint limit counts as inside and is snapped
#: onto it: the numpy reference (:mod:`trajga_ros.robot.two_link.kinematics`) and the kernels
#: (:mod:`trajga_ros.fast.paths`) use this one value.
LIMIT_TOLERANCE = 1e-9
#: In the time parameterisation (:mod:`trajga_ros.core.topp`, its compiled twin
#: :mod:`trajga_ros.fast.timing_kernels`), a coefficient at most this large counts as zero: a
#: joint speed ``|q'|``, a constraint row's ``u`` coefficient (the row then bounds ``x`` alone),
#: the spread of two rows' slopes, a row's gain.
TOPP_TINY = 1e-12
#: Floors tried on a regular grid before the golden sections (the duration may have several
#: local minima in the floor).
FLOOR_GRID = 16
#: Golden-section steps of the search for the floor on the squared path speed at the
#: last-but-one waypoint (:func:`trajga_ros.core.topp.rest_to_rest`): the bracket shrinks to
#: ``0.618^40 = 4e-9`` of its width.
FLOOR_STEPS = 40

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class KernelArgumentError(TypeError):
    """An array handed to a kernel has the wrong dtype, shape, or memory layout."""


def check_array(name: str, value: object, dtype: type, ndim: int,
                shape: tuple[int | None, ...] | None = None) -> np.ndarray:
    """
    Check one kernel argument: an ndarray of ``dtype``, ``ndim`` axes, C-contiguous, writable.

    :param shape: the expected length of each axis, None for any.
    :return: ``value`` itself (never a copy: the kernels write into some of them).
    :raises KernelArgumentError: naming the argument and what is wrong with it.
    """
    if not isinstance(value, np.ndarray):
        raise KernelArgumentError(f'{name} must be a numpy array, got {type(value).__name__}')
    if value.dtype != dtype or value.ndim != ndim:
        raise KernelArgumentError(f'{name} must be a {ndim}-d {np.dtype(dtype).name} array, '
                                  f'got {value.ndim}-d {value.dtype.name}')
    if shape is not None and any(want is not None and want != got
                                 for want, got in zip(shape, value.shape)):
        raise KernelArgumentError(f'{name} must have shape {shape}, got {value.shape}')
    if not (value.flags.c_contiguous and value.flags.writeable and value.flags.aligned):
        raise KernelArgumentError(f'{name} must be C-contiguous, aligned and writable')
    return value


class ScoreSpec(NamedTuple):
    """
    A path model as the kernels score it (:meth:`trajga_ros.planning.model.PathModel.fast_spec`).

    :ivar weights: the sampling matrix ``W``, ``(steps + 1, k + 2)`` float64.
    :ivar end_weights: the end tangents' weights, ``(2, steps + 1)`` float64.
    :ivar fspec: the float constants, indexed by :mod:`trajga_ros.fast.paths`' names (m, rad).
    :ivar ispec: the integer constants, likewise (int64).
    :ivar obstacles: the point obstacles near the arm (m), ``(p, 2)`` float64.
    :ivar radii: their distances from the base (m), ``(p,)`` float64.
    """

    weights: FloatArray
    end_weights: FloatArray
    fspec: FloatArray
    ispec: IntArray
    obstacles: FloatArray
    radii: FloatArray

    @classmethod
    def checked(cls, weights: FloatArray, end_weights: FloatArray, fspec: FloatArray,
                ispec: IntArray, obstacles: FloatArray, radii: FloatArray,
                fspec_size: int, ispec_size: int) -> ScoreSpec:
        """
        Build the bundle, checking every array (:func:`check_array`).

        :param fspec_size: the length ``fspec`` must have; ``ispec_size`` likewise.
        :raises KernelArgumentError: on the first array that does not fit.
        """
        check_array('weights', weights, np.float64, 2)
        check_array('end_weights', end_weights, np.float64, 2, (2, weights.shape[0]))
        check_array('fspec', fspec, np.float64, 1, (fspec_size,))
        check_array('ispec', ispec, np.int64, 1, (ispec_size,))
        check_array('obstacles', obstacles, np.float64, 2, (None, 2))
        check_array('radii', radii, np.float64, 1, (obstacles.shape[0],))
        return cls(weights, end_weights, fspec, ispec, obstacles, radii)
