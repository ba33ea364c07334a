"""
The ``trajectory`` figure: joint angles, velocities and accelerations against time.

The paper's Fig. 7c, with the time parameterisation the paper leaves out, and the velocity and
acceleration limits it respects. Feasible plans only: an infeasible one has no trajectory.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from trajga_ros.io.scenario import Scenario
from trajga_ros.planning import PlanResult
from trajga_ros.viz.common import headline, new_figure
from trajga_ros.viz.mpl import require_matplotlib


def trajectory_figure(scenario: Scenario, result: PlanResult) -> Any:
    """
    Draw joint angles, velocities and accelerations against time (Fig. 7c, with the timing).

    The velocity and acceleration limits of the time parameterisation are dashed lines.

    :return: a ``matplotlib.figure.Figure`` on an Agg canvas.
    :raises ValueError: when the plan has no trajectory (it is infeasible).
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """
    trajectory = result.trajectory
    if trajectory is None:
        raise ValueError(f'the plan has no trajectory ({result.outcome.value})')
    mpl = require_matplotlib()
    problem = scenario.problem
    figure = new_figure(mpl, 'trajectory')
    panels = figure.subplots(3, 1, sharex=True)
    colors = ('tab:blue', 'tab:orange')
    limits = (np.degrees(problem.arm.joint_limits.T), np.degrees(problem.max_velocity),
              np.degrees(problem.max_acceleration))
    series = (trajectory.q, trajectory.qd, trajectory.qdd)
    names = ('angle (deg)', 'velocity (deg/s)', 'acceleration (deg/s$^2$)')
    for panel, values, limit, name in zip(panels, series, limits, names):
        for j in range(problem.arm.dof):
            panel.plot(trajectory.t, np.degrees(values[:, j]), '-' if len(values) > 1 else 'o',
                       color=colors[j % 2], linewidth=1.6, label=f'joint {j + 1}')
        if values is trajectory.q:
            continue  # the position limits bound the panel, they are not a speed
        same = bool(np.allclose(limit, limit[0]))
        for j in range(1 if same else problem.arm.dof):
            label = ('limit' if same else f'joint {j + 1} limit') + f' \u00b1{limit[j]:.1f}'
            for sign in (1.0, -1.0):
                panel.axhline(sign * limit[j], linestyle='--', linewidth=1.0,
                              color='0.4' if same else colors[j % 2],
                              label=label if sign > 0 else None)
        panel.set_ylim(-1.15 * limit.max(), 1.15 * limit.max())
    for panel, name in zip(panels, names):
        panel.set_ylabel(name)
        panel.grid(True, alpha=0.3)
        panel.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize='small',
                     borderaxespad=0.0)
    panels[0].set_title(f'joint trajectory: {len(trajectory.t)} points, '
                        f'{trajectory.duration:.2f} s (time-optimal, rest to rest)',
                        fontsize='medium')
    panels[-1].set_xlabel('time from start (s)')
    panels[-1].set_xlim(0.0, max(trajectory.duration, 1e-3))
    headline(figure, scenario, result)
    return figure
