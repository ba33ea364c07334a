"""
The comparison's statistics: per planner and group of scenes, and the issue's targets.

Success is a claimed path that the independent checker accepts; ``T / T_opt`` uses the grid
optimum of the same run; times are planning wall times (s) within a worker process; duration
is the execution time (s) of the path under the scenario's joint limits; "stops" counts the
corners where a polyline comes to rest (0 for smooth paths). Medians and 90th percentiles are
over the runs (scenes x seeds) of a group; a planner that succeeded in no run shows ``-``.
"""

from __future__ import annotations

from collections import defaultdict
import math
from typing import Any, Iterable

import numpy as np

#: The order of the planners in the tables and the plot.
PLANNER_ORDER = ('trajga default', 'trajga paper', 'OMPL RRTConnect+simplify',
                 'OMPL RRT* 0.1 s', 'OMPL RRT* 0.3 s', 'OMPL RRT* 1 s', 'DE (scipy)',
                 'CMA-ES (cma)', 'plain GA (DEAP)', 'grid optimum')


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _p90(values: list[float]) -> float | None:
    return float(np.percentile(values, 90)) if values else None


def fmt(value: float | None, digits: int = 2) -> str:
    """Format a number with ``digits`` decimals, ``-`` when there is none."""
    return '-' if value is None or not math.isfinite(value) else f'{value:.{digits}f}'


def time_text(value: float | None) -> str:
    """Format a time (s): 3 decimals below 10 s, 1 above, ``-`` when there is none."""
    if value is None or not math.isfinite(value):
        return '-'
    return f'{value:.3f}' if value < 10 else f'{value:.1f}'


def planner_names(rows: Iterable[dict[str, Any]]) -> list[str]:
    """List the planners of the rows, in :data:`PLANNER_ORDER` (others last, sorted)."""
    names = {row['planner'] for row in rows}
    ordered = [name for name in PLANNER_ORDER if name in names]
    return ordered + sorted(names - set(ordered))


def statistics(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """
    Aggregate the runs of one group of rows (any mix of scenes) for one planner.

    :return: runs, successes, false successes, medians and 90th percentiles.
    """
    ok = [row for row in rows if row['success']]
    return {
        'runs': len(rows),
        'successes': len(ok),
        'false_successes': sum(bool(row['false_success']) for row in rows),
        'median_T_deg': _median([row['cost_deg'] for row in ok]),
        'median_ratio': _median([row['ratio'] for row in ok if row['ratio'] is not None]),
        'p90_ratio': _p90([row['ratio'] for row in ok if row['ratio'] is not None]),
        'median_time_s': _median([row['plan_time_s'] for row in rows]),
        'p90_time_s': _p90([row['plan_time_s'] for row in rows]),
        'median_duration_s': _median([row['duration_s'] for row in ok]),
        'median_stops': _median([row['corners'] for row in ok]),
    }


def summarise(rows: list[dict[str, Any]], scenes: list[dict[str, Any]]) -> dict[str, Any]:
    """Statistics per paper case, for the random solvable set and for the unsolvable scenes."""
    unsolvable = {scene['name'] for scene in scenes if not scene['grid_solvable']}
    paper = [scene['name'] for scene in scenes
             if scene['group'] == 'paper' and scene['name'] not in unsolvable]
    by = defaultdict(list)
    for row in rows:
        if row['scene'] in unsolvable:
            by[('unsolvable', row['planner'])].append(row)
        elif row['group'] == 'paper':
            by[(row['scene'], row['planner'])].append(row)
        else:
            by[('random', row['planner'])].append(row)
    planners = planner_names(rows)
    return {
        'paper_cases': paper,
        'unsolvable_names': sorted(unsolvable),
        'planners': planners,
        'groups': {f'{group}|{planner}': statistics(group_rows)
                   for (group, planner), group_rows in by.items()},
    }


def group_stats(summary: dict[str, Any], group: str, planner: str) -> dict[str, Any] | None:
    """Return the statistics of one planner on one group of :func:`summarise`, if it ran."""
    return summary['groups'].get(f'{group}|{planner}')


def _median_of(rows: list[dict[str, Any]], planner: str, scene: str, key: str) -> float | None:
    return _median([row[key] for row in rows if row['planner'] == planner
                    and row['scene'] == scene and row['success']])


def targets(summary: dict[str, Any], rows: list[dict[str, Any]]) -> list[tuple[str, str, bool]]:
    """
    Check the issue's targets: ``(target, measured, met)`` for each.

    Plan times compare medians over all runs; execution durations, medians over successful
    runs; the speed-up over DEAP, median plan times on the scenes both ran.
    """
    paper = summary['paper_cases']
    unsolvable = set(summary['unsolvable_names'])

    def get(group: str, planner: str) -> dict[str, Any]:
        return group_stats(summary, group, planner) or {}

    def short(case: str) -> str:
        return case.removeprefix('paper_')

    out = []
    ratios = [get(case, 'trajga default').get('median_ratio') for case in paper]
    out.append(('trajga default: median T/T_opt <= 1.05 on each paper case',
                ', '.join(f'{short(c)} {fmt(r, 3)}' for c, r in zip(paper, ratios)),
                all(r is not None and r <= 1.05 for r in ratios)))
    ratio = get('random', 'trajga default').get('median_ratio')
    out.append(('trajga default: median T/T_opt <= 1.10 on the random set', fmt(ratio, 3),
                ratio is not None and ratio <= 1.10))
    solvable = [row for row in rows
                if row['planner'] == 'trajga default' and row['scene'] not in unsolvable]
    ok = sum(row['success'] for row in solvable)
    out.append(('trajga default: 100 % success on solvable scenes', f'{ok}/{len(solvable)}',
                ok == len(solvable) > 0))
    false = sum(row['false_success'] for row in rows if row['planner'].startswith('trajga'))
    out.append(('trajga (both presets): zero false successes', str(false), false == 0))

    rival = 'OMPL RRTConnect+simplify'
    if get(paper[0], rival) if paper else False:
        for key, what, better in (('median_time_s', 'plans at least as fast as', '<='),
                                  ('median_duration_s', 'paths execute faster than', '<')):
            cells, met = [], True
            for group in paper + ['random']:
                mine, theirs = get(group, 'trajga default').get(key), get(group, rival).get(key)
                cells.append(f'{short(group)} {time_text(mine)} vs {time_text(theirs)} s')
                met &= mine is not None and theirs is not None and (
                    mine <= theirs if better == '<=' else mine < theirs)
            out.append((f'trajga default {what} {rival} (median; paper cases, random set)',
                        '; '.join(cells), met))
        randoms = sorted({row['scene'] for row in rows
                          if row['group'] == 'random' and row['scene'] not in unsolvable})
        wins = [(_median_of(rows, 'trajga default', scene, 'duration_s') or math.inf)
                < (_median_of(rows, rival, scene, 'duration_s') or math.inf)
                for scene in randoms]
        out.append((f"... per random scene: trajga default's median duration below {rival}'s",
                    f'{sum(wins)} of {len(wins)} scenes', sum(wins) == len(wins)))

    cells, met = [], bool(rows)
    cases = sorted({row['scene'] for row in rows if row['planner'] == 'plain GA (DEAP)'},
                   key=lambda name: (name in unsolvable, name))
    for case in cases:
        deap = [row['plan_time_s'] for row in rows
                if row['planner'] == 'plain GA (DEAP)' and row['scene'] == case]
        ours = [row['plan_time_s'] for row in rows
                if row['planner'] == 'trajga paper' and row['scene'] == case]
        if ours:
            speedup = float(np.median(deap) / np.median(ours))
            met &= speedup >= 100
            cells.append(f'{short(case)} {speedup:.0f}x ({time_text(float(np.median(ours)))} vs '
                         f'{time_text(float(np.median(deap)))} s)')
    if cells:
        out.append(('trajga paper >= 100x faster than the plain DEAP GA (median plan time)',
                    '; '.join(cells), met))
    return out
