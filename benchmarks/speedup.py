"""
Compiled kernels against the numpy reference: population scoring, the GA, the plan.

``python -m benchmarks.speedup [--repeats N] [--seeds N] [--cases CASE ...]``

Per paper case (``config/scenarios/paper_*.yaml``) and path space (the ``paper`` preset's
Cartesian paths, the ``default`` preset's polar ones):

- **evaluate**: ``PathModel.evaluate`` of one population of 120 candidates (half random in the
  workspace box, half near the GA's best, the mix a GA scores), reference vs compiled: the
  median time of ``--repeats`` calls and the candidates scored per second;
- **GA**: ``run_ga`` with the ``paper`` preset (120 x 500) on the case's model, numpy engine
  (:func:`trajga_ros.ga.engine.run_ga_reference`) vs the compiled loop, medians over
  ``--seeds`` seeds, with the individuals scored per second (cache hits included) and the
  distinct ones; wall time, and this process's CPU time (less moved by other work on the
  machine);
- **plan**: :func:`trajga_ros.planning.plan` with the ``paper`` preset, everything the planner
  does (seeds, the coarse grid, the GA, refinement, the dense check), with
  ``TRAJGA_NO_COMPILE=1`` (numpy everywhere) and without.

Kernels are warmed up (:func:`trajga_ros.planning.warm.warm_up`) before anything is timed. The
machine's load moves the figures; the ratios of one run are the figures to quote, with its date.
"""

from __future__ import annotations

import argparse
from datetime import datetime, timezone
import os
import statistics
import time

import numpy as np
from trajga_ros import fast
from trajga_ros.ga.engine import run_ga, run_ga_reference
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import PathModel, plan, warm

CASES = ('paper_one_obstacle_neg', 'paper_one_obstacle_pos', 'paper_four_obstacles',
         'paper_near_start')


def paper_case(name: str, preset: str) -> tuple:
    """
    Load a paper case and build what its GA runs on.

    :param name: a scenario in ``config/scenarios`` (e.g. ``paper_four_obstacles``).
    :param preset: ``paper`` or ``default`` (seed 0).
    :return: ``(scenario, model, lower, upper, config)``: the path model from the start's
        configuration and the GA's search box, one ``(x, y)`` box per interior point.
    """
    scenario = load_scenario(config_path('scenarios', f'{name}.yaml'))
    problem = scenario.problem
    config = scenario.ga_config(preset, seed=0)
    model = PathModel(problem, problem.arm.inverse(problem.start), config.path_space)
    box = problem.arm.workspace_bounds() if problem.search_bounds is None \
        else problem.search_bounds
    k = problem.interior_points
    return scenario, model, np.tile(box[:, 0], k), np.tile(box[:, 1], k), config


def _median_time(call, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        call()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def evaluate_row(name: str, preset: str, repeats: int) -> list[str]:
    """Time one population's scoring, reference and compiled."""
    _, model, lower, upper, config = paper_case(name, preset)
    best = run_ga(model.evaluate, lower, upper, config.with_overrides(generations=50),
                  kernel=model.kernel_spec()).best
    rng = np.random.default_rng(0)
    values = rng.uniform(lower, upper, (120, lower.size))
    values[60:] = best + rng.normal(0.0, 0.02, (60, lower.size))
    compiled = _median_time(lambda: model.evaluate(values), repeats)
    model.compiled = False
    reference = _median_time(lambda: model.evaluate(values), repeats)
    model.compiled = True
    return [name, f'evaluate ({config.path_space})', f'{1e3 * reference:.3f}',
            f'{1e3 * compiled:.3f}', f'{reference / compiled:.1f}',
            f'{120 / reference:,.0f}', f'{120 / compiled:,.0f}']


def _timed(call):
    """Run ``call``; return its result, wall time and this process's CPU time (s)."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = call()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def ga_rows(name: str, seeds: int) -> list[list[str]]:
    """Time the paper preset's GA on the case's model: numpy engine and compiled loop."""
    _, model, lower, upper, config = paper_case(name, 'paper')
    rows = {}

    def compiled_ga(evaluate, lower, upper, config):
        return run_ga(evaluate, lower, upper, config, kernel=model.kernel_spec())

    for label, engine in (('reference', run_ga_reference), ('compiled', compiled_ga)):
        runs = [_timed(lambda s=s: engine(model.evaluate, lower, upper,
                                          config.with_overrides(seed=s)))
                for s in range(seeds)]
        rows[label] = (statistics.median(wall for _, wall, _ in runs),
                       statistics.median(cpu for _, _, cpu in runs),
                       statistics.median(r.evaluations / wall for r, wall, _ in runs),
                       statistics.median(r.unique_evaluations / wall for r, wall, _ in runs))
    reference, compiled = rows['reference'], rows['compiled']
    return [[name, 'GA paper 120x500', f'{1e3 * reference[0]:.1f}', f'{1e3 * compiled[0]:.1f}',
             f'{reference[0] / compiled[0]:.1f}',
             f'{reference[2]:,.0f} ({reference[3]:,.0f} uniq)',
             f'{compiled[2]:,.0f} ({compiled[3]:,.0f} uniq)'],
            [name, 'GA paper, CPU time', f'{1e3 * reference[1]:.1f}', f'{1e3 * compiled[1]:.1f}',
             f'{reference[1] / compiled[1]:.1f}', '', '']]


def plan_row(name: str, seeds: int) -> list[str]:
    """Time whole plans with the paper preset: numpy everywhere, then compiled."""
    scenario = paper_case(name, 'paper')[0]
    times = {}
    for label, disabled in (('reference', '1'), ('compiled', '')):
        os.environ[fast.DISABLE_VARIABLE] = disabled
        try:
            runs = [plan(scenario.problem, scenario.ga_config('paper', seed=s))
                    for s in range(seeds)]
        finally:
            os.environ.pop(fast.DISABLE_VARIABLE, None)
        assert all(r.feasible for r in runs), f'{name}: a plan failed'
        times[label] = statistics.median(r.plan_time_s for r in runs)
    return [name, 'plan, paper preset', f'{1e3 * times["reference"]:.1f}',
            f'{1e3 * times["compiled"]:.1f}', f'{times["reference"] / times["compiled"]:.1f}',
            '', '']


HEADER = ['case', 'what', 'numpy ms', 'compiled ms', 'speed-up', 'numpy /s', 'compiled /s']


def print_table(rows: list[list[str]]) -> None:
    """Print rows under :data:`HEADER`, columns aligned."""
    widths = [max(len(row[i]) for row in [HEADER] + rows) for i in range(len(HEADER))]
    for row in [HEADER] + rows:
        print('  '.join(cell.ljust(w) if i < 2 else cell.rjust(w)
                        for i, (cell, w) in enumerate(zip(row, widths))))


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeats', type=int, default=50, help='calls per evaluate timing')
    parser.add_argument('--seeds', type=int, default=5, help='seeds per GA and plan timing')
    parser.add_argument('--cases', nargs='+', choices=CASES, default=list(CASES))
    args = parser.parse_args(argv)
    if not fast.available():
        print('the compiled kernels are not available (numba missing or '
              f'{fast.DISABLE_VARIABLE}=1): nothing to compare')
        return 1
    warmed = warm.warm_up(lambda message: print(message, flush=True))
    started = datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    print(f'{started}, {os.cpu_count()} CPUs, kernels warmed in {warmed:.2f} s; medians '
          f'({args.repeats} evaluate calls, {args.seeds} seeds per GA and plan)')
    rows = []
    for name in args.cases:
        rows.append(evaluate_row(name, 'paper', args.repeats))
        rows.append(evaluate_row(name, 'default', args.repeats))
        rows.extend(ga_rows(name, args.seeds))
        rows.append(plan_row(name, args.seeds))
    print_table(rows)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
