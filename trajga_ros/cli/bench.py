"""
``trajga bench [--seeds N] [--cases CASE ...] [--presets PRESET ...] [--json]``.

Every case of ``config/scenarios`` is planned with seeds ``0 .. n - 1`` under each preset. The
solvable cases report the success count, the median and worst ``T`` (deg), their ratio to the
**grid optimum** (``config/optima.yaml``, written by ``python -m benchmarks.optima``: the
cheapest certified path on a C-space grid of the stated resolution; a feasible path, so an
upper bound on the true optimum, which a plan may beat by a few tenths of a degree), the median
and worst planning time (s, ``PlanResult.plan_time_s``: the search and the final check, not the
time parameterisation) and the path evaluations per second (all scored paths, and the unique
ones actually evaluated: the GA scores a duplicate chromosome once).
``paper_near_start_strict`` has no collision-free path at all: it is reported apart, with how
many runs proved it (``PlanResult.proven_infeasible``), and any feasible result there is a bug
(exit status 1). The compiled kernels (:mod:`trajga_ros.fast`) are compiled or loaded before
the first plan is timed, and the output says whether they ran (``TRAJGA_NO_COMPILE=1``: the
numpy reference). The statistics, the table and the JSON are
:mod:`trajga_ros.cli.bench_results`.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable, Sequence
import json
from pathlib import Path
import sys
import time
from typing import Any

from trajga_ros.cli.bench_results import (
    ALL_CASES,
    bench_failed,
    bench_json,
    CaseResult,
    format_table,
    GridOptima,
    Run,
)
from trajga_ros.cli.common import positive_int
from trajga_ros.ga import PRESETS
from trajga_ros.io.exit_codes import EXIT_NO_PATH, EXIT_SUCCEEDED
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import plan
import yaml


def load_optima(path: str | Path | None = None) -> GridOptima:
    """
    Read the cached grid optima (default: ``config/optima.yaml`` of the package).

    :raises OSError: when the file cannot be read.
    :raises ValueError: when it is not what ``python -m benchmarks.optima`` writes.
    """
    path = config_path('optima.yaml') if path is None else Path(path)
    data = yaml.safe_load(path.read_text(encoding='utf-8'))
    try:
        costs = {str(name): None if entry['cost_deg'] is None else float(entry['cost_deg'])
                 for name, entry in data['cases'].items()}
        return GridOptima(float(data['resolution_deg']), costs, str(path))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f'{path}: not a grid optima file ({exc!r}); regenerate it with '
                         f'python -m benchmarks.optima') from None


def run_case(case: str, preset: str, seeds: Iterable[int],
             grid_cost_deg: float | None = None) -> CaseResult:
    """
    Plan one shipped case once per seed.

    :param case: a scenario name in ``config/scenarios``.
    :param preset: a GA preset name.
    :param seeds: the GA seeds.
    :param grid_cost_deg: the case's grid optimum (deg), if known.
    :return: the runs.
    """
    scenario = load_scenario(config_path('scenarios', f'{case}.yaml'))
    result = CaseResult(case, preset, grid_cost_deg=grid_cost_deg)
    started = time.perf_counter()
    for seed in seeds:
        planned = plan(scenario.problem, scenario.ga_config(preset, seed=seed))
        result.runs.append(Run(seed, planned.outcome, planned.cost_deg, planned.plan_time_s,
                               planned.evaluations, planned.unique_evaluations,
                               planned.generations, planned.proven_infeasible))
    result.wall_time_s = time.perf_counter() - started
    return result


def run_bench(cases: Sequence[str], presets: Sequence[str], seeds: int,
              progress: Callable[[CaseResult], None] | None = None,
              optima: GridOptima | None = None) -> list[CaseResult]:
    """
    Run every case under every preset with seeds ``0 .. seeds - 1``.

    :param cases: scenario names in ``config/scenarios``.
    :param presets: GA preset names.
    :param seeds: number of seeds (>= 1).
    :param progress: called after each (case, preset) with its result.
    :param optima: the grid optima to compare with (none: no ratio).
    :return: one result per (case, preset), in that order.
    :raises ValueError: when ``seeds < 1``.
    """
    if seeds < 1:
        raise ValueError(f'seeds must be at least 1, got {seeds}')
    warm_up()
    grid = {} if optima is None else optima.cost_deg
    results = []
    for case in cases:
        for preset in presets:
            results.append(run_case(case, preset, range(seeds), grid.get(case)))
            if progress is not None:
                progress(results[-1])
    return results


def warm_up() -> str:
    """
    Compile or load the planner's kernels before any plan is timed; say which kernels run.

    :return: ``'compiled (numba)'``, or ``'numpy reference'`` (``TRAJGA_NO_COMPILE=1``, or
        the kernels cannot be loaded: then one line on stderr says why,
        :func:`trajga_ros.fast.choose`).
    """
    from trajga_ros import fast
    from trajga_ros.planning import warm

    def say(message: str) -> None:
        print(f'trajga bench: {message}', file=sys.stderr, flush=True)

    if fast.choose(say) is not fast.Backend.COMPILED:
        return 'numpy reference'
    warm.warm_up(say)
    return 'compiled (numba)'


def add_bench_command(commands: Any) -> argparse.ArgumentParser:
    """
    Register ``trajga bench`` on what ``ArgumentParser.add_subparsers`` returned.

    :return: the subcommand's parser; its ``command`` default is :func:`bench_command`.
    """
    benchmark = commands.add_parser('bench', help="benchmark the paper's case studies",
                                    description="Plan the paper's cases with seeds 0..N-1 "
                                    'under each preset and tabulate cost and time. Exit status '
                                    '1 when a case without a path was reported feasible.')
    benchmark.add_argument('--seeds', type=positive_int, default=10,
                           help='seeds per case and preset (default: 10)')
    benchmark.add_argument('--cases', nargs='+', choices=ALL_CASES, default=list(ALL_CASES),
                           metavar='CASE',
                           help=f'cases to run (default: all: {", ".join(ALL_CASES)})')
    benchmark.add_argument('--presets', nargs='+', choices=sorted(PRESETS),
                           default=sorted(PRESETS), metavar='PRESET',
                           help='presets to run (default: all)')
    benchmark.add_argument('--json', action='store_true',
                           help='print the statistics and every run as JSON')
    benchmark.set_defaults(command=bench_command)
    return benchmark


def bench_command(args: argparse.Namespace) -> int:
    """
    Run the benchmark and print its table or JSON (the handler of ``trajga bench``).

    Progress goes to stderr, one line per case and preset.

    :param args: ``seeds``, ``cases``, ``presets``, ``json``.
    :return: 1 when a case without a collision-free path was reported feasible, else 0.
    """
    def progress(result: CaseResult) -> None:
        summary = result.summary()
        print(f'trajga bench: {result.case} ({result.preset}): {summary["successes"]}/'
              f'{summary["run_count"]} feasible, {result.wall_time_s:.1f} s', file=sys.stderr)

    try:
        optima = load_optima()
    except (OSError, ValueError) as exc:  # the benchmark still runs, without the ratios
        print(f'trajga bench: warning: no grid optima ({exc})', file=sys.stderr)
        optima = None
    kernels = warm_up()
    results = run_bench(args.cases, args.presets, args.seeds, progress, optima)
    if args.json:
        data = bench_json(results, args.seeds, optima)
        data['kernels'] = kernels
        print(json.dumps(data, allow_nan=False))
    else:
        print(f'kernels: {kernels}; {time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}')
        print(format_table(results, optima))
    return EXIT_NO_PATH if bench_failed(results) else EXIT_SUCCEEDED
