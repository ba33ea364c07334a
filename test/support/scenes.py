"""Scenes shared by the tests: the paper's first case as scenario data, random problems."""

import math
from typing import Any

import numpy as np
from trajga_ros.core.collision import Scene
from trajga_ros.core.kinematics import TwoLinkArm
from trajga_ros.planning import PlanningProblem


def paper_one_obstacle_data(name: str, ga: dict[str, Any]) -> dict[str, Any]:
    """Return the paper's one-obstacle case as scenario data, with every key INTERFACES fixes."""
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


def random_problem(seed: int, count: int, clearance: float, k: int) -> PlanningProblem:
    """Build a random arm (full-turn joint 1), start, target and obstacles, all within reach."""
    rng = np.random.default_rng(seed)
    arm = TwoLinkArm(link_lengths=rng.uniform(0.5, 1.2, 2),
                     joint_limits=np.array([[-np.pi, np.pi], [0.0, np.pi]]))
    radii = rng.uniform(arm.inner_radius + 0.05, arm.outer_radius - 0.05, count + 2)
    angles = rng.uniform(-np.pi, np.pi, count + 2)
    points = np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
    return PlanningProblem(arm, Scene(points[2:], clearance), points[0], points[1],
                           interior_points=k, steps=30)
