"""The objective of Tian & Collins (2004): weighted joint rotation along a path (eq. 6, 7)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def joint_weights(mu: float, dof: int = 2) -> FloatArray:
    """
    Weights of the joints in the objective: ``(mu, 1 - mu)`` for the paper's two joints.

    :param mu: weight of joint 1, ``0 < mu < 1`` (eq. 6).
    :param dof: number of joints; only 2 is defined by the paper.
    :return: weights, shape ``(dof,)``.
    """
    mu = float(mu)
    if not np.isfinite(mu) or not 0.0 < mu < 1.0:
        raise ValueError(f'mu must be strictly between 0 and 1, got {mu}')
    if dof != 2:
        raise ValueError(f'the objective weights are defined for 2 joints, got {dof}')
    return np.array([mu, 1.0 - mu])


def joint_motion_cost(q_path: ArrayLike, weights: ArrayLike) -> FloatArray:
    """
    Compute ``T = mu T1 + (1 - mu) T2``, ``Tj = sum_i |theta_i^(j) - theta_(i-1)^(j)|`` (eq. 6, 7).

    :param q_path: joint angles (rad) at the steps, shape ``(..., steps + 1, dof)``.
    :param weights: joint weights, shape ``(dof,)``.
    :return: T (rad), shape ``(...)``.
    """
    q_path = np.moveaxis(np.asarray(q_path, dtype=float), -1, 0)
    return joint_motion_cost_axis_first(q_path, weights)


def joint_motion_cost_axis_first(q_path: ArrayLike, weights: ArrayLike) -> FloatArray:
    """
    Compute ``T`` like :func:`joint_motion_cost`, with the joint axis first.

    :param q_path: joint angles (rad), shape ``(dof, ..., steps + 1)``.
    :param weights: joint weights, shape ``(dof,)``.
    :return: T (rad), shape ``(...)``.
    """
    q_path = np.asarray(q_path, dtype=float)
    total = np.zeros(q_path.shape[1:-1])
    for weight, angle in zip(np.asarray(weights, dtype=float), q_path):
        total = total + weight * np.sum(np.abs(np.diff(angle, axis=-1)), axis=-1)
    return total
