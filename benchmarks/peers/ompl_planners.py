"""
OMPL (PyPI ``ompl`` 2.x) in the 2-D joint space: RRTConnect and RRT*.

RRTConnect with OMPL's path simplification is what MoveIt runs by default; RRT*
(asymptotically optimal) is read at several time budgets of one anytime run. The objective is
our weighted-L1 ``T`` (a custom OptimizationObjective); state and motion validity are Python
callbacks on our collision model (:mod:`benchmarks.model`).
"""

from __future__ import annotations

import atexit
import math
import os
import sys
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot.two_link.collision import interval_safety_axis_first

from benchmarks.model import MAX_PIECE, Task
from benchmarks.peers.common import Attempt

FloatArray = NDArray[np.float64]


def ompl_available() -> bool:
    """Tell whether the ``ompl`` package imports."""
    try:
        import ompl.base  # noqa: F401
    except ImportError:
        return False
    return True


_OMPL_READY = False


def _ompl() -> tuple[Any, Any, Any]:
    """Import OMPL once, quiet, with a fixed seed of its random stream."""
    global _OMPL_READY
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou
    if not _OMPL_READY:
        ou.setLogLevel(ou.LOG_ERROR)
        # nanobind reports the Python subclasses that OMPL's C++ side still holds (validator,
        # objective) as leaks when the interpreter exits: noise after the work is done. Close
        # stderr just before that report, after every other exit handler has run.
        atexit.register(_silence_stderr)
        # OMPL seeds every sampler from one process-wide stream that can be seeded only before
        # its first use: runs are reproducible as a sequence, not one by one.
        ou.RNG.setSeed(2004)
        _OMPL_READY = True
    return ob, og, ou


def _silence_stderr() -> None:
    sys.stderr.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)


def _state_to_array(state: Any) -> FloatArray:
    return np.array([state[0], state[1]])


def _make_setup(task: Task) -> tuple[Any, Any, list[Any]]:
    """
    Build an OMPL SimpleSetup on our model: joint-limit bounds, validity, motion, objective.

    :return: ``(setup, objective, objects to keep alive)``.
    """
    ob, og, _ = _ompl()
    problem = task.problem
    lengths, scene = problem.arm.link_lengths, problem.scene
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for j, (lower, upper) in enumerate(problem.arm.joint_limits):
        bounds.setLow(j, float(lower))
        bounds.setHigh(j, float(upper))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    info = setup.getSpaceInformation()

    def state_valid(state: Any) -> bool:
        q = _state_to_array(state)
        if not problem.arm.within_limits(q):
            return False
        # A motion of length 0: the configuration itself, with the certificate's geometry.
        return bool(interval_safety_axis_first(np.stack([q, q], axis=-1), lengths, scene,
                                               0.0)[0])

    class MotionValidator(ob.MotionValidator):
        """Straight joint motion, certified piece by piece (pieces of at most 1 deg)."""

        def __init__(self, si: Any) -> None:
            super().__init__(si)

        def checkMotion(self, s1: Any, s2: Any, *last_valid: Any) -> bool:  # noqa: N802
            # polyline_is_safe for one segment, inlined: this is OMPL's hot path. The states
            # come from the bounded space, so they are inside the joint limits.
            a = np.array([s1[0], s1[1]])
            step = np.array([s2[0], s2[1]]) - a
            pieces = max(1, math.ceil(float(np.max(np.abs(step))) / MAX_PIECE))
            q = a + np.linspace(0.0, 1.0, pieces + 1)[:, None] * step
            return bool(np.all(interval_safety_axis_first(q.T, lengths, scene, 0.0)))

    class WeightedL1Objective(ob.OptimizationObjective):
        """``T`` of a motion: ``mu |dq1| + (1 - mu) |dq2|`` (eq. 6, 7); no state cost."""

        def __init__(self, si: Any) -> None:
            super().__init__(si)
            self.weights = task.weights

        def stateCost(self, state: Any) -> Any:  # noqa: N802
            return ob.Cost(0.0)

        def motionCost(self, s1: Any, s2: Any) -> Any:  # noqa: N802
            return ob.Cost(float(self.weights[0] * abs(s1[0] - s2[0])
                                 + self.weights[1] * abs(s1[1] - s2[1])))

    setup.setStateValidityChecker(state_valid)
    validator = MotionValidator(info)
    info.setMotionValidator(validator)
    objective = WeightedL1Objective(info)
    setup.setOptimizationObjective(objective)
    start, goal = space.allocState(), space.allocState()
    for state, q in ((start, task.q_start), (goal, task.q_goal)):
        state[0], state[1] = float(q[0]), float(q[1])
    setup.setStartAndGoalStates(start, goal)
    return setup, objective, [space, bounds, info, validator, objective, start, goal, state_valid]


def _solution(setup: Any) -> FloatArray:
    path = setup.getSolutionPath()
    return np.array([[path.getState(i)[0], path.getState(i)[1]]
                     for i in range(path.getStateCount())])


def run_rrt_connect(task: Task, seed: int, timeout: float = 1.0) -> list[Attempt]:
    """
    RRTConnect, then OMPL's path simplification (MoveIt's default pipeline).

    :param timeout: planning time limit (s); simplification runs after it, until it converges.
    """
    _, og, _ = _ompl()
    started = time.perf_counter()
    setup, _, keep = _make_setup(task)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    status = setup.solve(timeout)
    exact = bool(setup.haveExactSolutionPath())
    if exact:
        setup.simplifySolution()
    q = _solution(setup) if exact else None
    elapsed = time.perf_counter() - started
    del keep
    return [Attempt('OMPL RRTConnect+simplify', exact, q, elapsed, False,
                    note=str(status.asString()) if hasattr(status, 'asString') else str(status))]


def run_rrt_star(task: Task, seed: int, budgets: tuple[float, ...] = (0.1, 0.3, 1.0)
                 ) -> list[Attempt]:
    """
    RRT* with the ``T`` objective, read at every budget of one anytime run.

    Calling ``solve`` again continues the same tree, so the result at budget ``b`` is what a run
    with a time limit of ``b`` s would return (plus the bookkeeping of the earlier reads).
    """
    _, og, _ = _ompl()
    started = time.perf_counter()
    setup, _, keep = _make_setup(task)
    setup.setPlanner(og.RRTstar(setup.getSpaceInformation()))
    attempts, spent = [], 0.0
    for budget in budgets:
        setup.solve(max(1e-3, budget - spent))
        exact = bool(setup.haveExactSolutionPath())
        q = _solution(setup) if exact else None
        spent = time.perf_counter() - started
        attempts.append(Attempt(f'OMPL RRT* {budget:g} s', exact, q, spent, False,
                                note='exact' if exact else 'no exact solution',
                                extra={'budget_s': budget}))
    del keep
    return attempts
