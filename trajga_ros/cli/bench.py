"""
Benchmark of the planner on the paper's case studies, across presets and seeds.

Every case of ``config/scenarios`` is planned with seeds ``0 .. n - 1`` under each preset. The
solvable cases report the success count, the median and worst ``T`` (deg), their ratio to the
optimum measured on a fine C-space grid (``PAPER_NOTES.md``), the median and worst planning
time (s, ``PlanResult.plan_time_s``: the search and the final check, not the time
parameterisation) and the path evaluations per second (all scored paths, and the unique ones
actually evaluated: the GA scores a duplicate chromosome once). ``paper_near_start_strict``
has no collision-free path at all: it is reported apart, and any feasible result there is a
bug.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
import math
import statistics
import time
from typing import Any

from trajga_ros.core.outcome import Outcome
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import plan

#: The solvable case studies, with the optimum ``T`` (deg) of a fine C-space grid.
OPTIMUM_T_DEG: dict[str, float] = {
    'paper_one_obstacle_neg': 108.39,
    'paper_one_obstacle_pos': 108.39,
    'paper_four_obstacles': 104.89,
    'paper_near_start': 131.14,
}
#: Cases with no collision-free path: the planner must report failure.
MUST_FAIL_CASES: tuple[str, ...] = ('paper_near_start_strict',)
ALL_CASES: tuple[str, ...] = (*OPTIMUM_T_DEG, *MUST_FAIL_CASES)


@dataclass(frozen=True)
class Run:
    """
    One plan of a benchmark.

    :ivar seed: the GA seed.
    :ivar outcome: how the plan ended.
    :ivar cost_deg: ``T`` (deg), inf when infeasible.
    :ivar plan_time_s: planning time (s).
    :ivar evaluations: paths scored by the GA (population x generations).
    :ivar unique_evaluations: paths actually evaluated (the GA scores duplicates once).
    :ivar generations: generations run.
    """

    seed: int
    outcome: Outcome
    cost_deg: float
    plan_time_s: float
    evaluations: int
    unique_evaluations: int
    generations: int

    @property
    def feasible(self) -> bool:
        """True when the plan found a collision-free path."""
        return self.outcome is Outcome.SUCCEEDED

    @property
    def evaluations_per_s(self) -> float:
        """Paths scored per second of planning."""
        return self.evaluations / self.plan_time_s if self.plan_time_s > 0 else 0.0

    @property
    def unique_evaluations_per_s(self) -> float:
        """Paths actually evaluated per second of planning."""
        return self.unique_evaluations / self.plan_time_s if self.plan_time_s > 0 else 0.0


@dataclass
class CaseResult:
    """
    All the runs of one case under one preset, and their statistics.

    :ivar case: the scenario's name (a file in ``config/scenarios``).
    :ivar preset: the GA preset.
    :ivar runs: one entry per seed.
    :ivar wall_time_s: wall time (s) of all the runs, time parameterisation included.
    """

    case: str
    preset: str
    runs: list[Run] = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def must_fail(self) -> bool:
        """True for a case that has no collision-free path."""
        return self.case in MUST_FAIL_CASES

    @property
    def optimum_deg(self) -> float | None:
        """The grid optimum ``T`` (deg), None when unknown or when no path exists."""
        return OPTIMUM_T_DEG.get(self.case)

    def summary(self) -> dict[str, Any]:
        """
        Statistics of the runs; None where undefined (e.g. no feasible run).

        :return: a JSON-ready mapping.
        """
        costs = [run.cost_deg for run in self.runs if run.feasible]
        times = [run.plan_time_s for run in self.runs]
        median_cost = statistics.median(costs) if costs else None
        optimum = self.optimum_deg
        return {
            'case': self.case,
            'preset': self.preset,
            'must_fail': self.must_fail,
            'run_count': len(self.runs),
            'successes': len(costs),
            'outcomes': dict(Counter(run.outcome.value for run in self.runs)),
            'median_cost_deg': median_cost,
            'worst_cost_deg': max(costs) if costs else None,
            'optimum_cost_deg': optimum,
            'median_over_optimum': (median_cost / optimum
                                    if median_cost is not None and optimum else None),
            'median_plan_time_s': statistics.median(times) if times else None,
            'worst_plan_time_s': max(times) if times else None,
            'median_evaluations_per_s': statistics.median(
                run.evaluations_per_s for run in self.runs) if self.runs else None,
            'median_unique_evaluations_per_s': statistics.median(
                run.unique_evaluations_per_s for run in self.runs) if self.runs else None,
            'wall_time_s': self.wall_time_s,
        }


def run_case(case: str, preset: str, seeds: Iterable[int]) -> CaseResult:
    """
    Plan one shipped case once per seed.

    :param case: a scenario name in ``config/scenarios``.
    :param preset: a GA preset name.
    :param seeds: the GA seeds.
    :return: the runs.
    """
    scenario = load_scenario(config_path('scenarios', f'{case}.yaml'))
    result = CaseResult(case, preset)
    started = time.perf_counter()
    for seed in seeds:
        planned = plan(scenario.problem, scenario.ga_config(preset, seed=seed))
        result.runs.append(Run(seed, planned.outcome, planned.cost_deg, planned.plan_time_s,
                               planned.evaluations, planned.unique_evaluations,
                               planned.generations))
    result.wall_time_s = time.perf_counter() - started
    return result


def run_bench(cases: Sequence[str], presets: Sequence[str], seeds: int,
              progress: Callable[[CaseResult], None] | None = None) -> list[CaseResult]:
    """
    Run every case under every preset with seeds ``0 .. seeds - 1``.

    :param cases: scenario names in ``config/scenarios``.
    :param presets: GA preset names.
    :param seeds: number of seeds (>= 1).
    :param progress: called after each (case, preset) with its result.
    :return: one result per (case, preset), in that order.
    :raises ValueError: when ``seeds < 1``.
    """
    if seeds < 1:
        raise ValueError(f'seeds must be at least 1, got {seeds}')
    results = []
    for case in cases:
        for preset in presets:
            results.append(run_case(case, preset, range(seeds)))
            if progress is not None:
                progress(results[-1])
    return results


def bench_failed(results: Iterable[CaseResult]) -> bool:
    """Tell whether a case without a collision-free path was reported feasible (a bug)."""
    return any(result.must_fail and result.summary()['successes'] for result in results)


def _cell(value: float | None, digits: int) -> str:
    return '-' if value is None or not math.isfinite(value) else f'{value:.{digits}f}'


def format_table(results: Sequence[CaseResult]) -> str:
    """
    Format the benchmark as a text table: solvable cases first, then the must-fail ones.

    :param results: what :func:`run_bench` returned.
    :return: the table, lines separated by newlines.
    """
    solvable = [result.summary() for result in results if not result.must_fail]
    must_fail = [result.summary() for result in results if result.must_fail]
    width = max([len(row['case']) for row in solvable + must_fail] + [4])
    lines = []
    if solvable:
        lines += ['Solvable cases (T in deg, times in s; optimum T: fine C-space grid)',
                  f'{"case":<{width}}  preset   ok     med T   worst T  opt T   med/opt  '
                  f'med s   worst s  evals/s  uniq/s']
        for row in solvable:
            lines.append(
                f'{row["case"]:<{width}}  {row["preset"]:<7}  '
                f'{row["successes"]:>2}/{row["run_count"]:<2}  '
                f'{_cell(row["median_cost_deg"], 2):>6}  {_cell(row["worst_cost_deg"], 2):>7}  '
                f'{_cell(row["optimum_cost_deg"], 2):>6}  '
                f'{_cell(row["median_over_optimum"], 3):>7}  '
                f'{_cell(row["median_plan_time_s"], 3):>6}  '
                f'{_cell(row["worst_plan_time_s"], 3):>7}  '
                f'{_cell(row["median_evaluations_per_s"], 0):>7}  '
                f'{_cell(row["median_unique_evaluations_per_s"], 0):>6}')
    if must_fail:
        if lines:
            lines.append('')
        lines += ['Must fail (no collision-free path exists; a feasible result is a bug)',
                  f'{"case":<{width}}  preset   feasible  med s   worst s  evals/s  uniq/s  '
                  f'outcomes']
        for row in must_fail:
            outcomes = ', '.join(f'{name} x{count}' for name, count in row['outcomes'].items())
            lines.append(
                f'{row["case"]:<{width}}  {row["preset"]:<7}  '
                f'{row["successes"]:>3}/{row["run_count"]:<4}  '
                f'{_cell(row["median_plan_time_s"], 3):>6}  '
                f'{_cell(row["worst_plan_time_s"], 3):>7}  '
                f'{_cell(row["median_evaluations_per_s"], 0):>7}  '
                f'{_cell(row["median_unique_evaluations_per_s"], 0):>6}  {outcomes}')
    return '\n'.join(lines)


def bench_json(results: Sequence[CaseResult], seeds: int) -> dict[str, Any]:
    """
    Convert the benchmark to JSON-ready data: statistics and every run.

    :param results: what :func:`run_bench` returned.
    :param seeds: the number of seeds used.
    """
    cases = []
    for result in results:
        row = result.summary()
        row['runs'] = [{
            'seed': run.seed, 'outcome': run.outcome.value,
            'cost_deg': run.cost_deg if math.isfinite(run.cost_deg) else None,
            'plan_time_s': run.plan_time_s, 'evaluations': run.evaluations,
            'unique_evaluations': run.unique_evaluations, 'generations': run.generations,
        } for run in result.runs]
        cases.append(row)
    return {'seeds': list(range(seeds)), 'cases': cases, 'failed': bench_failed(results)}
