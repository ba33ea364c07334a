"""
The comparison's outputs: raw JSON, the Markdown tables with the issue's targets, and a plot.

Statistics: success is a claimed path that the independent checker accepts; ``T / T_opt`` uses
the grid optimum of the same run; times are planning wall times (s) within a worker process;
duration is the execution time (s) of the path under the scenario's joint limits; "stops" counts
the corners where a polyline comes to rest (0 for smooth paths). Medians and 90th percentiles
are over the runs (scenes x seeds) of a group; a planner that succeeded in no run shows ``-``.
"""

from __future__ import annotations

from collections import defaultdict
from importlib import metadata
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from benchmarks.grid import GridSummary
from benchmarks.model import polyline_is_safe, Task

#: The order of the planners in the tables and the plot.
PLANNER_ORDER = ('trajga default', 'trajga paper', 'OMPL RRTConnect+simplify',
                 'OMPL RRT* 0.1 s', 'OMPL RRT* 0.3 s', 'OMPL RRT* 1 s', 'DE (scipy)',
                 'CMA-ES (cma)', 'plain GA (DEAP)', 'grid optimum')
#: Columns of the raw rows in the JSON, in order (rows are lists, to keep the file small).
COLUMNS = ('planner', 'scene', 'seed', 'claimed', 'success', 'false_success', 'cost_deg',
           'ratio', 'plan_time_s', 'duration_s', 'corners', 'evaluations', 'note')
#: Significant digits kept in the JSON.
_DIGITS = 5


def machine() -> str:
    """Describe the CPU (model from /proc/cpuinfo) and its core count."""
    model = 'unknown CPU'
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                model = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return f'{model}, {os.cpu_count()} cores'


def versions() -> dict[str, str]:
    """Versions of the packages the comparison depends on."""
    found = {}
    for name in ('numpy', 'scipy', 'toppra', 'ompl', 'cma', 'deap', 'matplotlib'):
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = 'missing'
    return found


def scene_entry(task: Task, grid: GridSummary) -> dict[str, Any]:
    """Describe a scene for the JSON: its data and grid optimum, whether it is solvable."""
    return {
        'name': task.name, 'group': task.group,
        'unsolvable_by_construction': task.unsolvable_by_construction,
        'grid_solvable': grid.solvable,
        'T_opt_deg': round(grid.cost_deg, 4) if grid.solvable else None,
        'straight_T_deg': round(math.degrees(float(np.abs(task.q_goal - task.q_start)
                                                   @ task.weights)), 4),
        'straight_free': polyline_is_safe(task.problem, np.stack([task.q_start, task.q_goal])),
        'grid_resolution_deg': grid.resolution_deg, 'grid_nodes': grid.nodes,
        'grid_time_s': round(grid.elapsed_s, 3),
        'scene': task.description,
    }


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        if not math.isfinite(value):
            return None
        return float(f'{value:.{_DIGITS}g}')
    if isinstance(value, (np.floating, np.integer)):
        return _rounded(value.item())
    return value


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _p90(values: list[float]) -> float | None:
    return float(np.percentile(values, 90)) if values else None


def _fmt(value: float | None, digits: int = 2) -> str:
    return '-' if value is None or not math.isfinite(value) else f'{value:.{digits}f}'


def _time(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return '-'
    return f'{value:.3f}' if value < 10 else f'{value:.1f}'


def _planners(rows: Iterable[dict[str, Any]]) -> list[str]:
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
    planners = _planners(rows)
    return {
        'paper_cases': paper,
        'unsolvable_names': sorted(unsolvable),
        'planners': planners,
        'groups': {f'{group}|{planner}': statistics(group_rows)
                   for (group, planner), group_rows in by.items()},
    }


def _stats(summary: dict[str, Any], group: str, planner: str) -> dict[str, Any] | None:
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
        return _stats(summary, group, planner) or {}

    def short(case: str) -> str:
        return case.removeprefix('paper_')

    out = []
    ratios = [get(case, 'trajga default').get('median_ratio') for case in paper]
    out.append(('trajga default: median T/T_opt <= 1.05 on each paper case',
                ', '.join(f'{short(c)} {_fmt(r, 3)}' for c, r in zip(paper, ratios)),
                all(r is not None and r <= 1.05 for r in ratios)))
    ratio = get('random', 'trajga default').get('median_ratio')
    out.append(('trajga default: median T/T_opt <= 1.10 on the random set', _fmt(ratio, 3),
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
                cells.append(f'{short(group)} {_time(mine)} vs {_time(theirs)} s')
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
            cells.append(f'{short(case)} {speedup:.0f}x ({_time(float(np.median(ours)))} vs '
                         f'{_time(float(np.median(deap)))} s)')
    if cells:
        out.append(('trajga paper >= 100x faster than the plain DEAP GA (median plan time)',
                    '; '.join(cells), met))
    return out


def markdown(summary: dict[str, Any], rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    """Format the conditions of the run, the tables and the targets as Markdown."""
    settings = meta['settings']
    scenes = meta['scenes']
    random_solvable = [s for s in scenes if s['group'] == 'random' and s['grid_solvable']]
    unsolvable = [s for s in scenes if not s['grid_solvable']]
    free = sum(1 for s in random_solvable if s['straight_free'])
    monotone = sum(1 for s in random_solvable if s['T_opt_deg'] <= s['straight_T_deg'] * 1.005)
    budgets = ', '.join(f'{b:g}' for b in settings['rrt_star_budgets'])
    load = meta['load_average']
    lines = [
        '# trajga compared with OMPL, a C-space grid optimum and general optimisers',
        '',
        f'- command: `{meta["command"]}`: wall time {meta["wall_time_s"]:.0f} s with '
        f'{settings["jobs"]} worker process(es); load average {load[0]:.2f} before, '
        f'{load[1]:.2f} after',
        f'- date: {meta["date"]}',
        f'- machine: {meta["machine"]}; Python {meta["python"]}; '
        + ', '.join(f'{k} {v}' for k, v in meta['packages'].items()),
        f'- scenes: {len(summary["paper_cases"])} solvable paper cases; {len(random_solvable)} '
        f'random solvable scenes (seed {meta["random_seed"]}; {meta["random_rejected"]} '
        f'candidates without a certified 1-deg grid path were redrawn; in {free} of them the '
        f'straight joint motion is free, in {monotone} T_opt equals its T, a monotone path '
        f'existing); {len(unsolvable)} provably unsolvable scenes',
        f'- seeds: {settings["seeds"]} per planner and scene; the plain DEAP GA (slow): '
        f'{settings["deap_seeds"]} on {", ".join(settings["deap_cases"])}',
        f'- T_opt: Dijkstra on a {settings["grid_resolution_deg"]:g}-deg joint grid, '
        f'4-connected, weighted-L1 edges certified by the same collision check; a certified '
        f'path, so others can beat it by a few tenths of a degree (T/T_opt slightly below 1)',
        f'- OMPL: RRTConnect (time limit {settings["rrt_connect_timeout"]:g} s) then '
        f'simplifySolution(); RRT* read at {budgets} s of one anytime run, not simplified; '
        f'objective: our weighted-L1 T (a custom OptimizationObjective); state and motion '
        f'validity are Python callbacks on our collision model (motions in pieces of at most '
        f'1 deg)',
        "- DE and CMA-ES search the interior points of the `default` preset's polar Hermite "
        "path, scored by trajga's own vectorised path model, with the same final dense check",
        '- columns: success = claimed and accepted by the independent checker; times = planning '
        'wall time; duration = execution time under the joint limits (TOPP-RA for smooth '
        'paths; rest at every corner for polylines); stops = corners where the arm rests',
    ]
    if meta['missing_peers']:
        lines.append(f'- not run (package missing): {", ".join(meta["missing_peers"])}')
    planners = summary['planners']
    header = ('| planner | success | median T (deg) | median T/T_opt | median time (s) | '
              'p90 time (s) | false successes | median duration (s) | median stops |')
    for case in summary['paper_cases']:
        t_opt = next(s['T_opt_deg'] for s in scenes if s['name'] == case)
        lines += ['', f'## {case} (T_opt = {t_opt:.2f} deg)', '', header, '|' + '---|' * 9]
        for planner in planners:
            st = _stats(summary, case, planner)
            if st:
                lines.append(_row(planner, st, cost_column=True))
    lines += ['', f'## Random set: {len(random_solvable)} solvable scenes', '',
              header.replace('median T (deg) | median T/T_opt',
                             'median T/T_opt | p90 T/T_opt'), '|' + '---|' * 9]
    for planner in planners:
        st = _stats(summary, 'random', planner)
        if st:
            lines.append(_row(planner, st, cost_column=False))
    lines += ['', f'## {len(unsolvable)} provably unsolvable scenes: '
              f'{", ".join(s["name"] for s in unsolvable)}', '',
              '| planner | runs | reported failure | false successes | median time to give up '
              '(s) | p90 time (s) |', '|' + '---|' * 6]
    for planner in planners:
        st = _stats(summary, 'unsolvable', planner)
        if st:
            failures = st['runs'] - st['successes'] - st['false_successes']
            lines.append(f'| {planner} | {st["runs"]} | {failures}/{st["runs"]} | '
                         f'{st["false_successes"]} | {_time(st["median_time_s"])} | '
                         f'{_time(st["p90_time_s"])} |')
    lines += ['', '## Targets of the issue', '', '| target | measured | met |', '|---|---|---|']
    for target, measured, met in targets(summary, rows):
        lines.append(f'| {target} | {measured} | {"yes" if met else "**no**"} |')
    lines += ['', '![T/T_opt against planning time](comparison.png)', '']
    return '\n'.join(lines)


def _row(planner: str, st: dict[str, Any], cost_column: bool) -> str:
    stops = st['median_stops']
    cells = [planner, f'{st["successes"]}/{st["runs"]}']
    cells += [_fmt(st['median_T_deg']), _fmt(st['median_ratio'], 3)] if cost_column \
        else [_fmt(st['median_ratio'], 3), _fmt(st['p90_ratio'], 3)]
    cells += [_time(st['median_time_s']), _time(st['p90_time_s']), str(st['false_successes']),
              _fmt(st['median_duration_s']), '-' if stops is None else f'{stops:.0f}']
    return '| ' + ' | '.join(cells) + ' |'


#: Colour and marker of each planner in the plot (families share a hue).
_STYLE = {
    'trajga default': ('#1f4e99', 'o'), 'trajga paper': ('#6fa8dc', 'o'),
    'OMPL RRTConnect+simplify': ('#38761d', 's'), 'OMPL RRT* 0.1 s': ('#b6d7a8', '^'),
    'OMPL RRT* 0.3 s': ('#6aa84f', '^'), 'OMPL RRT* 1 s': ('#274e13', '^'),
    'DE (scipy)': ('#b45f06', 'D'), 'CMA-ES (cma)': ('#c27ba0', 'D'),
    'plain GA (DEAP)': ('#666666', 'v'), 'grid optimum': ('#000000', 'X'),
}


def plot(rows: list[dict[str, Any]], path: Path, unsolvable: set[str]) -> None:
    """Draw T/T_opt against planning time (log axis): paper cases and random set side by side."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    ceiling = 1.3
    planners = _planners(rows)
    figure, axes = plt.subplots(1, 2, figsize=(13, 5.8), dpi=100, sharey=True)
    for axis, group, title in ((axes[0], 'paper', 'paper cases'),
                               (axes[1], 'random', 'random set, solvable scenes')):
        for planner in planners:
            ok = [row for row in rows if row['planner'] == planner and row['success']
                  and row['group'] == group and row['ratio'] is not None
                  and row['scene'] not in unsolvable]
            if not ok:
                continue
            colour, marker = _STYLE.get(planner, ('#999999', 'o'))
            times = np.array([row['plan_time_s'] for row in ok])
            ratios = np.array([row['ratio'] for row in ok])
            axis.scatter(times, np.minimum(ratios, ceiling), s=16, alpha=0.35, color=colour,
                         marker=marker, linewidths=0)
            axis.scatter([np.median(times)], [min(float(np.median(ratios)), ceiling)], s=150,
                         color=colour, marker=marker, edgecolors='white', linewidths=1.2,
                         zorder=3, label=planner)
        axis.set_xscale('log')
        axis.set_ylim(0.97, ceiling + 0.01)
        axis.axhline(1.0, color='grey', linewidth=0.8, linestyle='--')
        axis.set_xlabel('planning time (s, log scale)')
        axis.set_title(title)
        axis.grid(True, which='both', alpha=0.3)
    axes[0].set_ylabel(f'T / T_opt (grid optimum = 1; clipped at {ceiling})')
    handles, labels = axes[0].get_legend_handles_labels()
    more = [(h, lab) for h, lab in zip(*axes[1].get_legend_handles_labels()) if lab not in labels]
    for handle, label in more:
        handles.append(handle)
        labels.append(label)
    figure.legend(handles, labels, loc='lower center', ncol=5, fontsize=9, frameon=False)
    figure.suptitle('Path cost against planning time: every successful run (small), median '
                    '(large)')
    figure.tight_layout(rect=(0, 0.1, 1, 1))
    figure.savefig(path)
    plt.close(figure)


def write(rows: list[dict[str, Any]], meta: dict[str, Any], out: Path) -> str:
    """
    Write ``comparison.json``, ``comparison.md`` and ``comparison.png`` to ``out``.

    :return: the Markdown text.
    """
    unsolvable = {s['name'] for s in meta['scenes'] if not s['grid_solvable']}
    summary = summarise(rows, meta['scenes'])
    text = markdown(summary, rows, meta)
    data = {
        'meta': {key: _rounded(value) for key, value in meta.items()},
        'columns': list(COLUMNS),
        'rows': [[_rounded(row.get(column)) for column in COLUMNS] for row in rows],
        'summary': {key: {k: _rounded(v) for k, v in value.items()}
                    for key, value in summary['groups'].items()},
        'targets': [{'target': t, 'measured': m, 'met': bool(ok)}
                    for t, m, ok in targets(summary, rows)],
    }
    # One run per line: the file stays diffable and greppable.
    body = json.dumps({key: value for key, value in data.items() if key != 'rows'},
                      separators=(',', ':'))
    rows_text = ',\n'.join(json.dumps(row, separators=(',', ':')) for row in data['rows'])
    (out / 'comparison.json').write_text(f'{body[:-1]},"rows":[\n{rows_text}\n]}}\n',
                                         encoding='utf-8')
    (out / 'comparison.md').write_text(text, encoding='utf-8')
    plot(rows, out / 'comparison.png', unsolvable)
    return text
