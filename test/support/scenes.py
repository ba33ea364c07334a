"""
Scenes shared by the tests: the paper's first case as scenario data, random problems.

:func:`random_problem` places obstacles anywhere: a path may or may not exist, which suits
properties that must hold whatever the planner answers. :func:`known_path_problem` keeps its
obstacles away from a path known to be collision-free, so that a test can also require the
planner to succeed.
"""

import math
from typing import Any

import numpy as np
from trajga_ros.planning import PlanningProblem
from trajga_ros.robot.two_link.collision import link_distances, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

from benchmarks.independent_check import path_violations

#: Distance (m), beyond the clearance, between the known path's links and every obstacle of a
#: :func:`known_path_problem`: far more than the planner's margins (a few mm).
KNOWN_PATH_GAP = 0.05


def paper_one_obstacle_data(name: str, ga: dict[str, Any]) -> dict[str, Any]:
    """Return the paper's one-obstacle case as scenario data, every key of the format set."""
    return {
        'name': name,
        'arm': {'link_lengths': [1.0, 1.0], 'joint_limits': [[0.0, math.pi], [0.0, math.pi]]},
        'start': [1.7, 0.8],
        'target': [-1.8, 0.2],
        'obstacles': [[-0.2, 1.5]],
        'clearance': 0.0,
        'mu': 0.5,
        'interior_points': 2,
        'ga': dict(ga),
    }


def _random_arm(rng: np.random.Generator) -> TwoLinkArm:
    """Draw an arm with a full-turn joint 1 and joint 2 in [0, pi] (elbow down)."""
    return TwoLinkArm(link_lengths=rng.uniform(0.5, 1.2, 2),
                      joint_limits=np.array([[-np.pi, np.pi], [0.0, np.pi]]))


def _points_within_reach(rng: np.random.Generator, arm: TwoLinkArm, count: int) -> np.ndarray:
    radii = rng.uniform(arm.inner_radius + 0.05, arm.outer_radius - 0.05, count)
    angles = rng.uniform(-np.pi, np.pi, count)
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)


def random_problem(seed: int, count: int, clearance: float, k: int) -> PlanningProblem:
    """Build a random arm (full-turn joint 1), start, target and obstacles, all within reach."""
    rng = np.random.default_rng(seed)
    arm = _random_arm(rng)
    points = _points_within_reach(rng, arm, count + 2)
    return PlanningProblem(arm, Scene(points[2:], clearance), points[0], points[1],
                           interior_points=k, steps=30)


def polar_arc(arm: TwoLinkArm, start: np.ndarray, target: np.ndarray,
              samples: int = 501) -> np.ndarray:
    """
    Joint path of the arc about the base from start to target, angle and radius linear in time.

    It is the planner's polar Hermite path without interior points (the shorter way round),
    computed here from the kinematics alone; joint 1 is unwrapped from the start.

    :return: joint angles (rad), shape ``(samples, 2)``.
    """
    psi0, psi1 = np.arctan2(start[1], start[0]), np.arctan2(target[1], target[0])
    turn = psi1 - psi0
    turn -= 2.0 * np.pi * np.round(turn / (2.0 * np.pi))
    t = np.linspace(0.0, 1.0, samples)
    rho = (1 - t) * np.hypot(*start) + t * np.hypot(*target)
    q = arm.inverse_polar(psi0 + t * turn, rho).T
    return np.unwrap(q, axis=0)


def known_path_problem(seed: int, count: int, clearance: float,
                       k: int) -> tuple[PlanningProblem, np.ndarray]:
    """
    Build a random problem and a collision-free joint path of it: a path is known to exist.

    The arm is :func:`random_problem`'s; start and target are drawn until :func:`polar_arc`
    between them stays inside the joint limits. Obstacles are drawn within reach and kept
    only farther than ``clearance + KNOWN_PATH_GAP`` from both links all along that arc (up
    to ``count`` of them; fewer when the arc sweeps most of the workspace).

    :return: the problem (``k`` interior points, 30 steps) and the known path, ``(n, 2)``
        (rad), certified by the independent checker.
    """
    rng = np.random.default_rng(seed)
    arm = _random_arm(rng)
    while True:
        start, target = _points_within_reach(rng, arm, 2)
        path = polar_arc(arm, start, target)
        if np.all(arm.within_limits(path)):
            break
    candidates = _points_within_reach(rng, arm, 20 * count)
    if len(candidates):
        nearest = link_distances(path, arm.link_lengths, candidates).min(axis=(0, 1))
        candidates = candidates[nearest > clearance + KNOWN_PATH_GAP][:count]
    assert path_violations(path, arm.link_lengths, candidates,
                           clearance + KNOWN_PATH_GAP / 2) == (0, 0)
    problem = PlanningProblem(arm, Scene(candidates.reshape(-1, 2), clearance), start, target,
                              interior_points=k, steps=30)
    return problem, path
