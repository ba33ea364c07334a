"""The objective of Tian & Collins (2004): weighted joint rotation along a path (eq. 6, 7)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core import validate

FloatArray = NDArray[np.float64]


def joint_weights(mu: float, dof: int = 2) -> FloatArray:
    """
    Weights of the joints in the objective: ``(mu, 1 - mu)`` for the paper's two joints.

    :param mu: weight of joint 1, ``0 <= mu <= 1``. The paper writes ``0 < mu < 1`` (eq. 6); the
        ends are defined too (only one joint's motion counts) and are accepted.
    :param dof: number of joints; only 2 is defined by the paper.
    :return: weights, shape ``(dof,)``.
    """
    mu = validate.number(mu, 'mu', low=0.0, high=1.0)
    if dof != 2:
        raise validate.FieldError('dof', 'must be 2 (the paper weighs two joints)', dof)
    return np.array([mu, 1.0 - mu])


def joint_motion_cost_axis_first(q_path: ArrayLike, weights: ArrayLike) -> FloatArray:
    """
    Compute ``T = mu T1 + (1 - mu) T2``, ``Tj = sum_i |theta_i^(j) - theta_(i-1)^(j)|`` (eq. 6, 7).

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
