"""
The results of ``trajga bench``: runs, their statistics per case and preset, the table, JSON.

:mod:`trajga_ros.cli.bench` runs the benchmark; this module holds what it produces. Costs are
compared with the **grid optimum** of each case (:class:`GridOptima`): the cheapest certified
path on a C-space grid, a feasible path, so an upper bound on the true optimum ``T`` that a
plan may beat by a few tenths of a degree (a ratio slightly below 1).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
import math
import statistics
from typing import Any

from trajga_ros.core.outcome import Outcome

#: The solvable case studies.
SOLVABLE_CASES: tuple[str, ...] = ('paper_one_obstacle_neg', 'paper_one_obstacle_pos',
                                   'paper_four_obstacles', 'paper_near_start')
#: Cases with no collision-free path: the planner must report failure.
MUST_FAIL_CASES: tuple[str, ...] = ('paper_near_start_strict',)
ALL_CASES: tuple[str, ...] = (*SOLVABLE_CASES, *MUST_FAIL_CASES)


@dataclass(frozen=True)
class GridOptima:
    """
    The grid optimum ``T`` of each case, as cached in ``config/optima.yaml``.

    :ivar resolution_deg: the grid's cell size (deg).
    :ivar cost_deg: case to its grid optimum ``T`` (deg): an upper bound on the true optimum;
        None when the grid found no path.
    :ivar source: the file read.
    """

    resolution_deg: float
    cost_deg: dict[str, float | None]
    source: str = ''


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
    :ivar proven: True when the failure was proven (no collision-free path exists).
    """

    seed: int
    outcome: Outcome
    cost_deg: float
    plan_time_s: float
    evaluations: int
    unique_evaluations: int
    generations: int
    proven: bool = False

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
    :ivar grid_cost_deg: the case's grid optimum ``T`` (deg, an upper bound on the optimum);
        None when unknown or when the grid found no path.
    """

    case: str
    preset: str
    runs: list[Run] = field(default_factory=list)
    wall_time_s: float = 0.0
    grid_cost_deg: float | None = None

    @property
    def must_fail(self) -> bool:
        """True for a case that has no collision-free path."""
        return self.case in MUST_FAIL_CASES

    def summary(self) -> dict[str, Any]:
        """
        Statistics of the runs; None where undefined (e.g. no feasible run).

        :return: a JSON-ready mapping.
        """
        costs = [run.cost_deg for run in self.runs if run.feasible]
        times = [run.plan_time_s for run in self.runs]
        median_cost = statistics.median(costs) if costs else None
        grid = self.grid_cost_deg
        return {
            'case': self.case,
            'preset': self.preset,
            'must_fail': self.must_fail,
            'run_count': len(self.runs),
            'successes': len(costs),
            'outcomes': dict(Counter(run.outcome.value for run in self.runs)),
            'proven': sum(run.proven for run in self.runs),
            'median_cost_deg': median_cost,
            'worst_cost_deg': max(costs) if costs else None,
            'grid_cost_deg': grid,
            'median_over_grid': median_cost / grid if median_cost is not None and grid else None,
            'median_plan_time_s': statistics.median(times) if times else None,
            'worst_plan_time_s': max(times) if times else None,
            'median_evaluations_per_s': statistics.median(
                run.evaluations_per_s for run in self.runs) if self.runs else None,
            'median_unique_evaluations_per_s': statistics.median(
                run.unique_evaluations_per_s for run in self.runs) if self.runs else None,
            'wall_time_s': self.wall_time_s,
        }


def bench_failed(results: Iterable[CaseResult]) -> bool:
    """Tell whether a case without a collision-free path was reported feasible (a bug)."""
    return any(result.must_fail and result.summary()['successes'] for result in results)


def _cell(value: float | None, digits: int) -> str:
    return '-' if value is None or not math.isfinite(value) else f'{value:.{digits}f}'


def format_table(results: Sequence[CaseResult], optima: GridOptima | None = None) -> str:
    """
    Format the benchmark as a text table: solvable cases first, then the must-fail ones.

    :param results: what :func:`run_bench` returned.
    :param optima: the grid optima the results were compared with (named in the heading).
    :return: the table, lines separated by newlines.
    """
    solvable = [result.summary() for result in results if not result.must_fail]
    must_fail = [result.summary() for result in results if result.must_fail]
    width = max([len(row['case']) for row in solvable + must_fail] + [4])
    lines = []
    if solvable:
        grid = 'a C-space grid' if optima is None else \
            f'a {optima.resolution_deg:g}-deg C-space grid (config/optima.yaml)'
        lines += ['Solvable cases (T in deg, times in s)',
                  f'grid T: the cheapest collision-free path on {grid}, an upper bound on the '
                  'optimum T',
                  f'{"case":<{width}}  preset   ok     med T   worst T  grid T  med/grid  '
                  f'med s   worst s  evals/s  uniq/s']
        for row in solvable:
            lines.append(
                f'{row["case"]:<{width}}  {row["preset"]:<7}  '
                f'{row["successes"]:>2}/{row["run_count"]:<2}  '
                f'{_cell(row["median_cost_deg"], 2):>6}  {_cell(row["worst_cost_deg"], 2):>7}  '
                f'{_cell(row["grid_cost_deg"], 2):>6}  '
                f'{_cell(row["median_over_grid"], 3):>8}  '
                f'{_cell(row["median_plan_time_s"], 3):>6}  '
                f'{_cell(row["worst_plan_time_s"], 3):>7}  '
                f'{_cell(row["median_evaluations_per_s"], 0):>7}  '
                f'{_cell(row["median_unique_evaluations_per_s"], 0):>6}')
    if must_fail:
        if lines:
            lines.append('')
        lines += ['Must fail (no collision-free path exists; a feasible result is a bug; '
                  'proven: the failure says it is a proof)',
                  f'{"case":<{width}}  preset   feasible  proven  med s   worst s  evals/s  '
                  f'uniq/s  outcomes']
        for row in must_fail:
            outcomes = ', '.join(f'{name} x{count}' for name, count in row['outcomes'].items())
            lines.append(
                f'{row["case"]:<{width}}  {row["preset"]:<7}  '
                f'{row["successes"]:>3}/{row["run_count"]:<4}  '
                f'{row["proven"]:>3}/{row["run_count"]:<2}  '
                f'{_cell(row["median_plan_time_s"], 3):>6}  '
                f'{_cell(row["worst_plan_time_s"], 3):>7}  '
                f'{_cell(row["median_evaluations_per_s"], 0):>7}  '
                f'{_cell(row["median_unique_evaluations_per_s"], 0):>6}  {outcomes}')
    return '\n'.join(lines)


def bench_json(results: Sequence[CaseResult], seeds: int,
               optima: GridOptima | None = None) -> dict[str, Any]:
    """
    Convert the benchmark to JSON-ready data: statistics and every run.

    :param results: what :func:`run_bench` returned.
    :param seeds: the number of seeds used.
    :param optima: the grid optima the results were compared with.
    """
    cases = []
    for result in results:
        row = result.summary()
        row['runs'] = [{
            'seed': run.seed, 'outcome': run.outcome.value,
            'cost_deg': run.cost_deg if math.isfinite(run.cost_deg) else None,
            'plan_time_s': run.plan_time_s, 'evaluations': run.evaluations,
            'unique_evaluations': run.unique_evaluations, 'generations': run.generations,
            'proven': run.proven,
        } for run in result.runs]
        cases.append(row)
    return {'seeds': list(range(seeds)), 'cases': cases, 'failed': bench_failed(results),
            'grid_resolution_deg': None if optima is None else optima.resolution_deg,
            'grid_optima_file': None if optima is None else optima.source}
