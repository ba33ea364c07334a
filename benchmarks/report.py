"""
The comparison's outputs: raw JSON, the Markdown tables with the issue's targets, and a plot.

:func:`write` writes them; the statistics are :mod:`benchmarks.summary`, the tables
:mod:`benchmarks.markdown`, the plot :mod:`benchmarks.figure`. This module also describes the
machine, the packages and the scenes of a run for the JSON.
"""

from __future__ import annotations

from importlib import metadata
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.figure import plot
from benchmarks.grid import GridSummary
from benchmarks.markdown import markdown
from benchmarks.model import polyline_is_safe, Task
from benchmarks.summary import summarise, targets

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
