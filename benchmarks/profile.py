"""
Where the time of a plan goes: a breakdown by stage of the planner, per paper case.

``python -m benchmarks.profile [--preset P] [--seeds N] [--cases CASE ...] [--cprofile N]``

Every stage of the pipeline (the straight joint motion's check, the coarse grid, the GA and its
evaluations, the refinement, the dense check, the joint-space search, ...) is wrapped by a
timer for the run: a stage's **own** time excludes the time of the wrapped stages it calls, so
the own times of a plan add up to its wall time (the rest, ``(unwrapped)``, is the planner's
own glue). With the compiled kernels the model's ``evaluate`` is not wrapped (the GA's compiled
loop needs the model's own method): the evaluations then count in the stage that calls them.
Stages are shown as call paths (``ga > evaluate`` is the evaluations inside the GA, ``ga``
alone its selection, crossover, mutation, decoding and caching). Figures are medians over the
seeds, in milliseconds, with the calls per plan. The time parameterisation (``timing``) is
listed but is not part of ``plan_time_s``. ``--cprofile N`` also prints cProfile's top ``N``
functions by own time over all the plans of a case (cProfile's overhead inflates them; read it
for the ranking, not the milliseconds).

``TRAJGA_NO_COMPILE=1`` selects the numpy reference where compiled kernels exist
(:mod:`trajga_ros.fast`); the heading says which ran.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
import cProfile
import importlib
import io
import pstats
import statistics
import sys
import time
from typing import Any, Callable

from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario

#: The paper's solvable cases, then the must-fail one.
CASES = ('paper_one_obstacle_neg', 'paper_one_obstacle_pos', 'paper_four_obstacles',
         'paper_near_start', 'paper_near_start_strict')

#: ``(module, attribute, stage name)``: what is timed. A class attribute is ``Class.method``.
#: Missing ones are skipped (the pipeline changes; the profile should not break).
STAGES = (
    ('trajga_ros.planning.planner', 'end_configurations', 'ends'),
    ('trajga_ros.planning.attempt', 'straight', 'straight'),
    ('trajga_ros.planning.attempt', 'run_within', 'ga'),
    ('trajga_ros.planning.attempt', 'from_ga', 'candidates'),
    ('trajga_ros.planning.attempt', 'from_grid', 'grid_report'),
    ('trajga_ros.planning.attempt', 'refine', 'refine'),
    ('trajga_ros.planning.attempt', 'first_dense_feasible', 'dense_check'),
    ('trajga_ros.planning.memetic', 'seed_pool', 'seeds'),
    ('trajga_ros.planning.memetic', 'polish_best', 'polish'),
    ('trajga_ros.planning.attempt', 'coarse_grid', 'coarse_grid'),
    ('trajga_ros.planning.planner', '_report', 'report'),
    ('trajga_ros.planning.model', 'PathModel.__init__', 'model'),
    ('trajga_ros.planning.cspace', 'search', 'grid'),
    ('trajga_ros.planning.planner', 'search_joint_space', 'joint_space_search'),
    ('trajga_ros.planning.fallback', 'prove_no_path', 'proof'),
    ('trajga_ros.planning.model', 'PathModel.evaluate', 'evaluate'),
    ('trajga_ros.planning.model', 'PathModel.joint_paths', 'joint_paths'),
    ('trajga_ros.planning.planner', 'time_parameterise', 'timing (not in plan time)'),
)

#: Not wrapped when the kernels are compiled: the GA's evaluations then run inside its compiled
#: loop, and show as part of ``ga``.
COMPILED_GA_STAGES = ('PathModel.evaluate', 'PathModel.joint_paths')


class StageTimer:
    """Wraps functions by timers that record own and inclusive time per call path."""

    def __init__(self) -> None:
        self.stack: list[str] = []
        self.child_time: list[float] = []
        self.own: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self.restore: list[tuple[Any, str, Any]] = []

    def wrap(self, owner: Any, name: str, stage: str) -> None:
        """Replace ``owner.name`` by a timed wrapper (undone by :meth:`undo`)."""
        original = getattr(owner, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            self.stack.append(stage)
            self.child_time.append(0.0)
            started = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - started
                children = self.child_time.pop()
                path = ' > '.join(self.stack)
                self.stack.pop()
                self.own[path] += elapsed - children
                self.calls[path] += 1
                if self.child_time:
                    self.child_time[-1] += elapsed

        self.restore.append((owner, name, original))
        setattr(owner, name, timed)

    def install(self, compiled: bool = False) -> None:
        """
        Wrap every stage of :data:`STAGES` that exists.

        :param compiled: leave :data:`COMPILED_GA_STAGES` alone (the compiled GA loop runs only
            for a model's own bound ``evaluate``; a wrapper would select the numpy engine).
        """
        for module_name, attribute, stage in STAGES:
            if compiled and attribute in COMPILED_GA_STAGES:
                continue
            owner: Any = importlib.import_module(module_name)
            *classes, name = attribute.split('.')
            for cls in classes:
                owner = getattr(owner, cls, None)
            if owner is not None and hasattr(owner, name):
                self.wrap(owner, name, stage)

    def undo(self) -> None:
        """Put the original functions back."""
        for owner, name, original in reversed(self.restore):
            setattr(owner, name, original)
        self.restore.clear()

    def take(self) -> tuple[dict[str, float], dict[str, int]]:
        """Return and reset what was recorded since the last call."""
        own, calls = dict(self.own), dict(self.calls)
        self.own.clear()
        self.calls.clear()
        return own, calls


def compiled_label() -> str:
    """Say whether the compiled kernels ran (``trajga_ros.fast``), or that none exist."""
    try:
        fast = importlib.import_module('trajga_ros.fast')
    except ImportError:
        return 'numpy (no trajga_ros.fast)'
    return 'compiled (numba)' if fast.available() else 'numpy reference (TRAJGA_NO_COMPILE=1)'


def warm_up() -> float:
    """Compile or load the kernels before timing, when they exist; seconds taken."""
    try:
        warm = importlib.import_module('trajga_ros.planning.warm')
    except ImportError:
        # Before the warm-up moved to trajga_ros.planning.warm (kernels of an older checkout).
        try:
            warm = importlib.import_module('trajga_ros.fast')
        except ImportError:
            return 0.0
    return float(warm.warm_up())


def profile_case(case: str, preset: str, seeds: int, timer: StageTimer,
                 plan: Callable[..., Any]) -> dict[str, Any]:
    """Plan one case per seed with the timers on; medians per stage (ms) and calls."""
    scenario = load_scenario(config_path('scenarios', f'{case}.yaml'))
    plan(scenario.problem, scenario.ga_config(preset, seed=10_000))     # warm caches
    timer.take()
    per_run: list[dict[str, float]] = []
    calls_run: list[dict[str, int]] = []
    totals, costs, sources = [], [], []
    for seed in range(seeds):
        started = time.perf_counter()
        result = plan(scenario.problem, scenario.ga_config(preset, seed=seed))
        wall = time.perf_counter() - started
        own, calls = timer.take()
        own['(unwrapped)'] = wall - sum(own.values())
        per_run.append(own)
        calls_run.append(calls)
        totals.append(result.plan_time_s)
        costs.append(result.cost_deg)
        sources.append(result.path_source or result.outcome.value)
    paths = sorted({path for run in per_run for path in run})
    stages = {path: (1e3 * statistics.median(run.get(path, 0.0) for run in per_run),
                     statistics.median(run.get(path, 0) for run in calls_run))
              for path in paths}
    return {'case': case, 'plan_ms': 1e3 * statistics.median(totals), 'stages': stages,
            'cost_deg': statistics.median(costs), 'sources': sources}


def format_case(row: dict[str, Any]) -> str:
    """One case's breakdown as text."""
    kinds = ', '.join(f'{name} x{row["sources"].count(name)}'
                      for name in sorted(set(row['sources'])))
    lines = [f'{row["case"]}: plan_time_s median {row["plan_ms"]:.2f} ms, T median '
             f'{row["cost_deg"]:.2f} deg ({kinds})',
             f'  {"stage (call path)":<58} {"own ms":>8} {"calls":>6}']
    for path, (ms, calls) in sorted(row['stages'].items(), key=lambda item: -item[1][0]):
        lines.append(f'  {path:<58} {ms:8.2f} {calls:6.0f}')
    return '\n'.join(lines)


def cprofile_case(case: str, preset: str, seeds: int, top: int,
                  plan: Callable[..., Any]) -> str:
    """Profile ``seeds`` plans of one case by cProfile: its top functions by own time."""
    scenario = load_scenario(config_path('scenarios', f'{case}.yaml'))
    profiler = cProfile.Profile()
    profiler.enable()
    for seed in range(seeds):
        plan(scenario.problem, scenario.ga_config(preset, seed=seed))
    profiler.disable()
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats('tottime').print_stats(top)
    return out.getvalue()


def main(argv: list[str] | None = None) -> int:
    """Print the breakdown of every case asked for."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.profile',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--preset', default='default', help='GA preset (default: default)')
    parser.add_argument('--seeds', type=int, default=10, help='plans per case (default 10)')
    parser.add_argument('--cases', nargs='+', default=list(CASES), choices=CASES,
                        metavar='CASE', help='cases (default: all paper cases)')
    parser.add_argument('--cprofile', type=int, default=0, metavar='N',
                        help="also print cProfile's top N functions per case")
    args = parser.parse_args(argv)
    import numpy as np
    from trajga_ros.planning import planner
    np.seterr(all='ignore')
    compile_s = warm_up()
    print(f'benchmarks.profile: preset {args.preset}, {args.seeds} seeds, kernels: '
          f'{compiled_label()} (warm-up {compile_s:.2f} s), '
          f'{time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}')
    timer = StageTimer()
    timer.install(compiled=compiled_label().startswith('compiled'))
    try:
        for case in args.cases:
            print(format_case(profile_case(case, args.preset, args.seeds, timer,
                                           planner.plan)))
    finally:
        timer.undo()
    if args.cprofile:
        for case in args.cases:
            print(f'--- cProfile: {case}')
            print(cprofile_case(case, args.preset, args.seeds, args.cprofile, planner.plan))
    return 0


if __name__ == '__main__':
    sys.exit(main())
