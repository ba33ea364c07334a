"""The comparison's ``comparison.md``: the conditions of the run, the tables, the targets."""

from __future__ import annotations

from typing import Any

from benchmarks.summary import fmt, group_stats, targets, time_text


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
        'wall time; duration = execution time under the joint limits (time-optimal for smooth '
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
            st = group_stats(summary, case, planner)
            if st:
                lines.append(_row(planner, st, cost_column=True))
    lines += ['', f'## Random set: {len(random_solvable)} solvable scenes', '',
              header.replace('median T (deg) | median T/T_opt',
                             'median T/T_opt | p90 T/T_opt'), '|' + '---|' * 9]
    for planner in planners:
        st = group_stats(summary, 'random', planner)
        if st:
            lines.append(_row(planner, st, cost_column=False))
    lines += ['', f'## {len(unsolvable)} provably unsolvable scenes: '
              f'{", ".join(s["name"] for s in unsolvable)}', '',
              '| planner | runs | reported failure | false successes | median time to give up '
              '(s) | p90 time (s) |', '|' + '---|' * 6]
    for planner in planners:
        st = group_stats(summary, 'unsolvable', planner)
        if st:
            failures = st['runs'] - st['successes'] - st['false_successes']
            lines.append(f'| {planner} | {st["runs"]} | {failures}/{st["runs"]} | '
                         f'{st["false_successes"]} | {time_text(st["median_time_s"])} | '
                         f'{time_text(st["p90_time_s"])} |')
    lines += ['', '## Targets of the issue', '', '| target | measured | met |', '|---|---|---|']
    for target, measured, met in targets(summary, rows):
        lines.append(f'| {target} | {measured} | {"yes" if met else "**no**"} |')
    lines += ['', '![T/T_opt against planning time](comparison.png)', '']
    return '\n'.join(lines)


def _row(planner: str, st: dict[str, Any], cost_column: bool) -> str:
    stops = st['median_stops']
    cells = [planner, f'{st["successes"]}/{st["runs"]}']
    cells += [fmt(st['median_T_deg']), fmt(st['median_ratio'], 3)] if cost_column \
        else [fmt(st['median_ratio'], 3), fmt(st['p90_ratio'], 3)]
    cells += [time_text(st['median_time_s']), time_text(st['p90_time_s']),
              str(st['false_successes']), fmt(st['median_duration_s']),
              '-' if stops is None else f'{stops:.0f}']
    return '| ' + ' | '.join(cells) + ' |'
