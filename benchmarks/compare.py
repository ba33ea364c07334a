"""
Compare trajga with OMPL, a C-space grid optimum, DE, CMA-ES and a plain DEAP GA, in one run.

``python -m benchmarks.compare [--seeds N] [--random N] [--quick] [--out DIR] [--jobs N]``

Every planner runs on the same scenes (the paper's cases and a seeded random set, some of it
provably unsolvable: :mod:`benchmarks.scenes`), under the same collision model and cost
(:mod:`benchmarks.model`), on this machine, in this run. For each claimed path the benchmark
computes ``T``, ``T / T_opt`` (``T_opt``: the grid optimum, :mod:`benchmarks.grid`), the verdict
of the independent checker (a claimed path that fails it is a false success) and the execution
time under the scenario's joint velocity and acceleration limits: time-optimal along the spline for
smooth paths (:func:`trajga_ros.core.timing.time_parameterise`), rest at every corner for polylines
(:mod:`benchmarks.polyline`). Output (``--out``, default ``benchmarks/results``): every run's
numbers as JSON, ``comparison.md`` (tables, machine, date, command, targets) and
``comparison.png`` (``T / T_opt`` against planning time).

Scenes are spread over ``--jobs`` worker processes (default: one per core); each planner's time
is its own wall time within its worker. ``--quick`` is a one-minute smoke version: 2 seeds, 5
random scenes, a 1-deg grid, shorter RRT* budgets and one DEAP run, written to
``benchmarks/results/quick`` unless ``--out`` says otherwise.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
import math
import multiprocessing
import os
from pathlib import Path
import platform
import sys
import time
from typing import Any, Callable

import numpy as np
from trajga_ros.core.timing import time_parameterise

from benchmarks import peers, report
from benchmarks.grid import FINE_RESOLUTION_DEG, GridCache, GridSummary
from benchmarks.model import path_cost, Task, verify_path
from benchmarks.polyline import polyline_duration
from benchmarks.scenes import paper_tasks, random_tasks

RESULTS = Path(__file__).resolve().parent / 'results'
#: The seed of the random scene set.
RANDOM_SEED = 2004
#: Resolution (deg) of the grid that proves random scenes solvable while they are drawn.
PROOF_RESOLUTION_DEG = 1.0


@dataclass(frozen=True)
class Settings:
    """
    What one comparison runs.

    :param seeds: seeds per planner and scene.
    :param random_count: random scenes (every fifth one unsolvable).
    :param grid_resolution_deg: cell size (deg) of the grid optimum.
    :param rrt_connect_timeout: RRTConnect's planning time limit (s).
    :param rrt_star_budgets: the times (s) at which the anytime RRT* run is read.
    :param deap_seeds: seeds of the plain DEAP GA (slow), on the paper cases only.
    :param deap_cases: the scenes the DEAP GA runs on.
    :param jobs: worker processes.
    :param quick: the smoke version.
    """

    seeds: int = 10
    random_count: int = 30
    grid_resolution_deg: float = FINE_RESOLUTION_DEG
    rrt_connect_timeout: float = 1.0
    rrt_star_budgets: tuple[float, ...] = (0.1, 0.3, 1.0)
    deap_seeds: int = 3
    deap_cases: tuple[str, ...] = ('paper_one_obstacle_neg', 'paper_four_obstacles',
                                   'paper_near_start', 'paper_near_start_strict')
    jobs: int = 2
    quick: bool = False


QUICK = Settings(seeds=2, random_count=5, grid_resolution_deg=1.0,
                 rrt_star_budgets=(0.1, 0.3), deap_seeds=1,
                 deap_cases=('paper_four_obstacles',), quick=True)


def planner_runs(settings: Settings) -> list[tuple[str, Callable[..., list[peers.Attempt]],
                                                   dict[str, Any]]]:
    """
    List the planners available here, as ``(name, run function, keyword arguments)``.

    Peers whose package is missing are left out (and named in the report).
    """
    runs: list[tuple[str, Callable[..., list[peers.Attempt]], dict[str, Any]]] = [
        ('trajga default', peers.run_trajga, {'preset': 'default'}),
        ('trajga paper', peers.run_trajga, {'preset': 'paper'}),
    ]
    if peers.ompl_available():
        runs += [('OMPL RRTConnect', peers.run_rrt_connect,
                  {'timeout': settings.rrt_connect_timeout}),
                 ('OMPL RRT*', peers.run_rrt_star, {'budgets': settings.rrt_star_budgets})]
    runs.append(('DE', peers.run_differential_evolution, {}))
    if peers.cma_available():
        runs.append(('CMA-ES', peers.run_cma_es, {}))
    return runs


def missing_peers() -> list[str]:
    """Name the optional peers whose package does not import."""
    missing = []
    for name, available in (('ompl', peers.ompl_available), ('cma', peers.cma_available),
                            ('deap', peers.deap_available)):
        if not available():
            missing.append(name)
    return missing


def judge(task: Task, attempt: peers.Attempt, seed: int, t_opt: float) -> dict[str, Any]:
    """
    Turn an attempt into one row of numbers: cost, verdict, execution time.

    :param t_opt: the grid optimum (rad), inf when the grid found no path.
    """
    row: dict[str, Any] = {
        'planner': attempt.planner, 'scene': task.name, 'group': task.group, 'seed': seed,
        'claimed': attempt.claimed, 'plan_time_s': attempt.plan_time_s, 'note': attempt.note,
        'success': False, 'false_success': False, 'cost_deg': None, 'ratio': None,
        'duration_s': None, 'corners': None, 'points': None,
    }
    row.update({key: value for key, value in attempt.extra.items()
                if isinstance(value, (int, float))})
    if not attempt.claimed or attempt.q_path is None:
        return row
    q = attempt.q_path
    valid, reason = verify_path(task, q)
    reason = f'independent check: {reason}' if reason else ''
    cost = path_cost(task.problem, q)
    row.update(success=valid, false_success=not valid, note='' if valid else reason,
               cost_deg=math.degrees(cost), points=len(q),
               ratio=cost / t_opt if math.isfinite(t_opt) and t_opt > 0 else None)
    limits = (task.problem.max_velocity, task.problem.max_acceleration)
    if attempt.smooth:
        row['duration_s'] = attempt.duration_s if attempt.duration_s is not None \
            else time_parameterise(q, *limits).duration
        row['corners'] = 0
    else:
        row['duration_s'], row['corners'] = polyline_duration(q, *limits)
    return row


def run_scene(task: Task, t_opt: float, settings: Settings) -> list[dict[str, Any]]:
    """
    Run every planner on one scene for every seed (in a worker process).

    Seeds are the outer loop, so that a slow spell of the machine hits every planner alike.
    """
    rows = []
    runs = planner_runs(settings)
    for seed in range(settings.seeds):
        for _, function, kwargs in runs:
            for attempt in function(task, seed, **kwargs):
                rows.append(judge(task, attempt, seed, t_opt))
    if peers.deap_available() and task.name in settings.deap_cases:
        for seed in range(settings.deap_seeds):
            for attempt in peers.run_deap_ga(task, seed):
                rows.append(judge(task, attempt, seed, t_opt))
    return rows


def grid_row(task: Task, grid: GridSummary) -> dict[str, Any]:
    """Report the grid optimum as one row (deterministic: one run per scene)."""
    return {
        'planner': 'grid optimum', 'scene': task.name, 'group': task.group, 'seed': 0,
        'claimed': grid.solvable, 'plan_time_s': grid.elapsed_s, 'note': '',
        'success': grid.solvable and grid.verified,
        'false_success': grid.solvable and not grid.verified,
        'cost_deg': grid.cost_deg if grid.solvable else None,
        'ratio': 1.0 if grid.solvable else None,
        'duration_s': grid.duration_s if grid.solvable else None,
        'corners': grid.corners if grid.solvable else None, 'points': None,
    }


def _worker_init() -> None:
    # Infeasible candidates have NaN angles by design; their warnings are noise here.
    np.seterr(all='ignore')
    # Load the compiled kernels before anything is timed (compiled once per machine).
    from trajga_ros.planning import warm

    warm.warm_up()


def _scene_job(arguments: tuple[Task, float, Settings]) -> list[dict[str, Any]]:
    return run_scene(*arguments)


def build_tasks(settings: Settings, cache: GridCache) -> tuple[list[Task], int]:
    """Build the paper's cases and the random set; also count the rejected candidates."""
    def proven_solvable(task: Task) -> bool:
        return cache.get(task, PROOF_RESOLUTION_DEG).solvable

    tasks = paper_tasks()
    randoms, rejected = random_tasks(settings.random_count, RANDOM_SEED, proven_solvable)
    return tasks + randoms, rejected


def parse_args(argv: list[str] | None) -> tuple[Settings, Path, list[str]]:
    """Read the command line; return the settings, the output folder and the command."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.compare',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--seeds', type=int, help='seeds per planner and scene (default 10)')
    parser.add_argument('--random', type=int, help='random scenes (default 30, at least 5)')
    parser.add_argument('--quick', action='store_true', help='a one-minute smoke run')
    parser.add_argument('--out', type=Path, help='output folder (default benchmarks/results, '
                                                 'or benchmarks/results/quick with --quick)')
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1,
                        help='worker processes (default: the number of cores)')
    args = parser.parse_args(argv)
    settings = QUICK if args.quick else Settings()
    if args.seeds is not None:
        if args.seeds < 1:
            parser.error(f'--seeds must be at least 1, got {args.seeds}')
        settings = replace(settings, seeds=args.seeds)
    if args.random is not None:
        if args.random < 0:
            parser.error(f'--random must be >= 0, got {args.random}')
        settings = replace(settings, random_count=args.random)
    if args.jobs < 1:
        parser.error(f'--jobs must be at least 1, got {args.jobs}')
    settings = replace(settings, jobs=args.jobs)
    out = args.out if args.out is not None else (RESULTS / 'quick' if settings.quick
                                                 else RESULTS)
    command = 'python -m benchmarks.compare' + ''.join(f' {a}' for a in (argv or sys.argv[1:]))
    return settings, out, [command]


def main(argv: list[str] | None = None) -> int:
    """
    Run the comparison and write its outputs.

    :return: 0, or 1 when some planner claimed a path that the independent check refuses
        (or claimed one on a provably unsolvable scene).
    """
    settings, out, (command,) = parse_args(argv)
    np.seterr(all='ignore')
    load_before = os.getloadavg()[0]
    started = time.perf_counter()
    cache = GridCache(RESULTS / 'grid_cache.json')
    tasks, rejected = build_tasks(settings, cache)
    grids = {task.name: cache.get(task, settings.grid_resolution_deg) for task in tasks}
    cache.save()
    grid_time = time.perf_counter() - started
    for task in tasks:
        if task.unsolvable_by_construction and grids[task.name].solvable:
            raise RuntimeError(f'{task.name}: the grid found a path through a scene built to '
                               f'have none: the construction or the grid is wrong')
    print(f'{len(tasks)} scenes ({rejected} random candidates rejected), grids ready in '
          f'{grid_time:.1f} s; planners: '
          f'{", ".join(name for name, _, _ in planner_runs(settings))}'
          f'{", DEAP" if peers.deap_available() else ""}', flush=True)

    jobs = [(task, grids[task.name].cost, settings) for task in tasks]
    # The paper scenes carry the DEAP runs: start them first so that no worker idles at the end.
    jobs.sort(key=lambda job: (job[0].name not in settings.deap_cases, job[0].group != 'paper'))
    rows = [grid_row(task, grids[task.name]) for task in tasks]
    if settings.jobs == 1:
        _worker_init()
        for job in jobs:
            rows += _scene_job(job)
            print(f'  {job[0].name} done', flush=True)
    else:
        # Each worker owns one core: no BLAS thread pools competing for it (inherited by the
        # spawned workers, which read it when they import numpy).
        for name in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
            os.environ.setdefault(name, '1')
        context = multiprocessing.get_context('spawn')
        with ProcessPoolExecutor(settings.jobs, mp_context=context,
                                 initializer=_worker_init) as pool:
            for job, result in zip(jobs, pool.map(_scene_job, jobs)):
                rows += result
                print(f'  {job[0].name} done', flush=True)
    wall = time.perf_counter() - started

    meta = {
        'command': command,
        'date': time.strftime('%Y-%m-%d %H:%M %Z'),
        'machine': report.machine(),
        'python': platform.python_version(),
        'packages': report.versions(),
        'missing_peers': missing_peers(),
        'wall_time_s': wall,
        'load_average': [round(load_before, 2), round(os.getloadavg()[0], 2)],
        'settings': {key: list(value) if isinstance(value, tuple) else value
                     for key, value in asdict(settings).items()},
        'random_seed': RANDOM_SEED,
        'random_rejected': rejected,
        'scenes': [report.scene_entry(task, grids[task.name]) for task in tasks],
    }
    out.mkdir(parents=True, exist_ok=True)
    summary = report.write(rows, meta, out)
    print(summary)
    print(f'wrote {out}/comparison.md, comparison.json, comparison.png in {wall:.0f} s')
    bad = [row for row in rows if row['false_success']]
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
