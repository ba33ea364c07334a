"""
Plan one planar-chain request with both forms: the joint-space GA and the task-space GA.

:func:`plan_both` runs :func:`trajga_ros.planning.joint_space.plan` and the task-space
:func:`~trajga_ros.planning.task_space_chain.planner.plan` on the same request, each with its own
settings and the same budget and seed, one after the other, and says which one wins: a success
beats a failure, then the lower ``T`` (rad), ties (within :data:`TIE`) to the faster plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from trajga_ros.ga import GAConfig
from trajga_ros.planning import joint_space
from trajga_ros.planning.joint_space.problem import JointSpaceProblem
from trajga_ros.planning.result import PlanResult
from trajga_ros.planning.task_space_chain import planner as task_space

#: The two forms, in the order they run.
FORMS = ('joint_space', 'task_space')
#: Relative difference of ``T`` under which two successes tie.
TIE = 1e-3


@dataclass
class PlannedForms:
    """
    Both forms' results on one request.

    :ivar results: ``{form: PlanResult}`` for each of :data:`FORMS`.
    :ivar winner: the winning form's name, ``''`` when neither succeeded.
    """

    results: dict[str, PlanResult]
    winner: str

    @property
    def best(self) -> PlanResult:
        """The winner's result (the joint-space form's when neither succeeded)."""
        return self.results[self.winner or FORMS[0]]


def winner(results: dict[str, PlanResult]) -> str:
    """Name the winning form of ``results`` (module docstring); ``''`` when none succeeded."""
    ok = [form for form in FORMS if results[form].feasible]
    if not ok:
        return ''
    best = min(results[form].cost for form in ok)
    close = [form for form in ok if results[form].cost <= best * (1 + TIE) + 1e-12]
    return min(close, key=lambda form: results[form].plan_time_s)


def plan_both(problem: JointSpaceProblem, budget: float, seed: int,
              joint_config: GAConfig | None = None, task_config: GAConfig | None = None,
              should_stop: Callable[[], bool] | None = None) -> PlannedForms:
    """
    Plan ``problem`` with both forms (module docstring).

    :param budget: ``max_planning_time`` (s) of each form.
    :param seed: the GA seed of each form.
    :param joint_config: the joint-space form's settings (default its own).
    :param task_config: the task-space form's settings (default its own).
    :return: both results and the winner.
    """
    configs = {'joint_space': joint_config or joint_space.JOINT_SPACE_CONFIG,
               'task_space': task_config or task_space.TASK_SPACE_CONFIG}
    planners = {'joint_space': joint_space.plan, 'task_space': task_space.plan}
    results = {form: planners[form](problem, configs[form].with_overrides(
        max_planning_time=budget, seed=seed), should_stop) for form in FORMS}
    return PlannedForms(results, winner(results))
