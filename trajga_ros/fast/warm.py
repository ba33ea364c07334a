"""
Call every compiled entry point once, with the argument types the planner uses.

Each call compiles its kernel (cold cache) or loads it from numba's cache; small inputs keep
the calls themselves negligible. :func:`trajga_ros.fast.warm_up` runs this.
"""

from __future__ import annotations

import importlib
import importlib.util

import numpy as np


def run_all() -> None:
    """Compile or load every kernel: the model's (both path spaces), the GA's, the others'."""
    from trajga_ros.core.collision import Scene
    from trajga_ros.core.kinematics import TwoLinkArm
    from trajga_ros.fast import OPTIONAL_MODULES
    from trajga_ros.fast.ga_loop import rehash
    from trajga_ros.ga import PRESETS, run_ga
    from trajga_ros.planning.model import PathModel
    from trajga_ros.planning.problem import PlanningProblem

    problem = PlanningProblem(arm=TwoLinkArm(), scene=Scene(np.array([[0.5, 1.2]]), 0.05),
                              start=np.array([1.5, 0.3]), target=np.array([-1.2, 0.6]),
                              interior_points=2, steps=8)
    q_start = problem.arm.inverse(problem.start)
    values = np.array([[0.5, 1.5, -0.5, 1.5]])
    for space in ('cartesian', 'polar'):
        model = PathModel(problem, q_start, space)
        if not model.compiled:
            return
        model.evaluate(values)
        _, q, _ = model.joint_paths(values, 8)
        model.certified(q, 0.0, 1)
        box = problem.arm.workspace_bounds()
        lower, upper = np.tile(box[:, 0], 2), np.tile(box[:, 1], 2)
        for preset in ('paper', 'default'):
            config = PRESETS[preset].with_overrides(population_size=8, generations=3, seed=0)
            run_ga(model.evaluate, lower, upper, config)
    # The cache's growth (rehash) is reached by a long run only: compiled here.
    rehash(np.full(16, -1, dtype=np.int64), np.zeros((1, 1), dtype=np.uint64), 1)
    # The other parts' kernels (the time parameterisation's, the polish's), when present.
    for name in OPTIONAL_MODULES:
        if importlib.util.find_spec(f'trajga_ros.fast.{name}') is not None:
            importlib.import_module(f'trajga_ros.fast.{name}').warm_up()
