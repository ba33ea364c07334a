"""The objective of Tian & Collins (2004): weighted joint rotation along a path (eq. 6, 7)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core import validate

FloatArray = NDArray[np.float64]


def joint_weights(mu: float | ArrayLike, dof: int = 2) -> FloatArray:
    """
    Weights of the joints in the objective ``T = sum_j w_j T_j`` (eq. 6 generalised).

    :param mu: for the paper's two joints, the weight of joint 1, ``0 <= mu <= 1``: the weights
        are ``(mu, 1 - mu)`` (eq. 6; the paper writes ``0 < mu < 1``, the ends are defined too:
        only one joint's motion counts). For any number of joints, a sequence of ``dof``
        weights ``>= 0``, not all 0, taken as they are.
    :param dof: number of joints.
    :return: weights, shape ``(dof,)``.
    :raises trajga_ros.core.validate.FieldError: on a weight out of range, or a single ``mu``
        for other than two joints.
    """
    if np.ndim(mu) == 0:
        mu = validate.number(mu, 'mu', low=0.0, high=1.0)
        if dof != 2:
            raise validate.FieldError(
                'mu', f"is the paper's weight of joint 1 of 2; give {dof} weights, one per "
                'joint', mu)
        return np.array([mu, 1.0 - mu])
    weights = validate.numbers(mu, 'weights', dof, low=0.0)
    if not np.any(weights > 0):
        raise validate.FieldError('weights', 'must not all be 0', mu)
    return weights


def joint_motion_cost_axis_first(q_path: ArrayLike, weights: ArrayLike) -> FloatArray:
    """
    Compute ``T = sum_j w_j T_j``, ``T_j = sum_i |theta_i^(j) - theta_(i-1)^(j)|`` (eq. 6, 7).

    For the paper's two joints ``w = (mu, 1 - mu)``: ``T = mu T1 + (1 - mu) T2``.

    The joint axis comes first, as in the planner's hot path.

    :param q_path: joint angles (rad) at the steps, shape ``(dof, ..., steps + 1)``.
    :param weights: joint weights, shape ``(dof,)``.
    :return: T (rad), shape ``(...)``.
    :raises trajga_ros.core.validate.FieldError: when the first axis of ``q_path`` is not one
        per weight.
    """
    weights = np.asarray(weights, dtype=float)
    q_path = validate.joint_axis_first(q_path, 'q_path', len(weights))
    total = np.zeros(q_path.shape[1:-1])
    for weight, angle in zip(weights, q_path):
        total = total + weight * np.sum(np.abs(np.diff(angle, axis=-1)), axis=-1)
    return total
