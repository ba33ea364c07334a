"""
The quintic joint_trajectory_controller puts between two points with accelerations.

Between a point ``(q0, v0, a0)`` and the next ``(q1, v1, a1)`` a time ``span`` later,
ros2_controllers' joint_trajectory_controller (``interpolate_between_points``) follows, for ``s``
in ``[0, span]``, ``q(s) = q0 + v0 s + a0 s^2 / 2 + c3 s^3 + c4 s^4 + c5 s^5``, the quintic that
meets ``q1, v1, a1`` at ``span``. The one formula for its coefficients, shared by the fake arm's
playback, the time parameterisation's check of the controller's acceleration, its compiled kernel
(numba compiles :func:`quintic_terms` as it is) and the replanning curves.
"""

from __future__ import annotations

from typing import TypeVar

Number = TypeVar('Number')


def quintic_terms(q0: Number, q1: Number, v0: Number, v1: Number, a0: Number, a1: Number,
                  span: Number) -> tuple[Number, Number, Number]:
    """
    Return ``c3, c4, c5`` of the quintic from ``(q0, v0, a0)`` to ``(q1, v1, a1)`` in ``span``.

    Plain arithmetic: the arguments are floats (and the function compiles with ``numba.njit``)
    or numpy arrays that broadcast (one segment or many).

    :param q0: positions (rad) at the start; ``q1`` at the end.
    :param v0: velocities (rad/s) at the start; ``v1`` at the end.
    :param a0: accelerations (rad/s^2) at the start; ``a1`` at the end.
    :param span: the segment's duration (s), ``> 0``.
    :return: ``c3`` (rad/s^3), ``c4`` (rad/s^4), ``c5`` (rad/s^5).
    """
    c3 = (20.0 * (q1 - q0) - (8.0 * v1 + 12.0 * v0) * span
          - (3.0 * a0 - a1) * span * span) / (2.0 * span ** 3)
    c4 = (30.0 * (q0 - q1) + (14.0 * v1 + 16.0 * v0) * span
          + (3.0 * a0 - 2.0 * a1) * span * span) / (2.0 * span ** 4)
    c5 = (12.0 * (q1 - q0) - 6.0 * (v1 + v0) * span
          - (a0 - a1) * span * span) / (2.0 * span ** 5)
    return c3, c4, c5
