"""
Compile, or load from numba's cache, every kernel the planner calls, before any plan needs it.

Each entry point is called once with the argument types the planner passes (small inputs keep
the calls themselves negligible): the model's (both path spaces), the GA's, the memetic
polish's, the time parameterisation's and the joint-space grid's. It lives here, above
:mod:`trajga_ros.fast`, because the argument types are those of a real
:class:`~trajga_ros.planning.model.PathModel`; the cache itself is
:func:`trajga_ros.fast.cache_directory`'s.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from trajga_ros import fast
from trajga_ros.ga import PRESETS, run_ga
from trajga_ros.planning.model import PathModel
from trajga_ros.planning.problem import PlanningProblem
from trajga_ros.planning.refine import polish, refine
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm


def warm_up(log: Callable[[str], None] | None = None) -> float:
    """
    Compile, or load from numba's on-disk cache, every kernel the planner calls.

    :param log: told ``'compiling the planner's kernels (once per machine) ...'`` when the cache
        is cold, before the compilation starts (which takes some seconds).
    :return: seconds spent; 0.0 when the numpy reference runs (:func:`trajga_ros.fast.backend`).
    :raises trajga_ros.fast.KernelsUnavailable: as :func:`trajga_ros.fast.available`.
    """
    started = time.perf_counter()
    if not fast.available():
        return 0.0
    cold = not fast.cache_is_warm()
    if log is not None and cold:
        log(f"compiling the planner's kernels (once per machine, cached in "
            f'{fast.cache_directory()}) ...')
    run_all()
    if cold:
        fast.remove_stale_caches(fast.cache_directory())
    return time.perf_counter() - started


def _problem() -> PlanningProblem:
    """Return a small problem of the planner's types: one obstacle, two interior points."""
    return PlanningProblem(arm=TwoLinkArm(), scene=Scene(np.array([[0.5, 1.2]]), 0.05),
                           start=np.array([1.5, 0.3]), target=np.array([-1.2, 0.6]),
                           interior_points=2, steps=8)


def run_all() -> None:
    """Call every compiled entry point once (the module docstring)."""
    from trajga_ros.fast import chain_kernels, chain_mesh, grid_kernel, timing_kernels
    from trajga_ros.fast.ga_loop import rehash

    problem = _problem()
    q_start = problem.arm.inverse(problem.start)
    values = np.array([[0.5, 1.5, -0.5, 1.5]])
    box = problem.arm.workspace_bounds()
    lower, upper = np.tile(box[:, 0], 2), np.tile(box[:, 1], 2)
    for space in ('cartesian', 'polar'):
        model = PathModel(problem, q_start, space)
        model.evaluate(values)
        _, q, _ = model.joint_paths(values, 8)
        model.certified(q, 0.0, 1)
        for preset in ('paper', 'default'):
            config = PRESETS[preset].with_overrides(population_size=8, generations=3, seed=0)
            run_ga(model.evaluate, lower, upper, config, kernel=model.kernel_spec())
    # The cache's growth (rehash) is reached by a long run only: compiled here.
    rehash(np.full(16, -1, dtype=np.int64), np.zeros((1, 1), dtype=np.uint64), 1)
    # The memetic polish (both of its kernels, with and without a box).
    model = PathModel(problem, q_start, 'polar')
    polish(model, values, np.array([10.0]), (lower, upper), iterations=2)
    for box_or_none in (None, (lower, upper)):
        refine(model, values[0], 10.0, box_or_none, iterations=2)
    timing_kernels.warm_up()
    grid_kernel.warm_up()
    # The serial chains' kernels (trajga_ros.robot.chain): FK, covering, certificate.
    chain_kernels.warm_up()
    chain_mesh.warm_up()
