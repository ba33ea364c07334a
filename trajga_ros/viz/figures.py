"""
The paper's figures for any scenario, and the ``trajga plot`` command that writes them.

Tian & Collins (2004) argue with four kinds of pictures; :func:`write_figures` draws each for a
plan, as one PNG file:

- ``world``: the workspace (Fig. 7a, 8, 11, 13): reach circles R1 and R3, the obstacles with
  their clearance, start, target, interior points, the end-effector path and the arm at
  several instants along it;
- ``joint_space``: the configuration space (Fig. 2, 7b): the region where some link is within
  the clearance of each obstacle, sampled on a joint grid, the joint limits and the joint path;
- ``trajectory``: joint angles, velocities and accelerations against time (Fig. 7c, with the
  time parameterisation the paper leaves out), and the velocity and acceleration limits;
- ``convergence``: best and mean ``T`` per generation, and the end-effector path of the best
  individual after a few generations (Fig. 9: 5, 100 and 500).

An infeasible plan gets every figure but ``trajectory``, with the reason in the title.
matplotlib is an optional dependency (:func:`trajga_ros.viz.plan_plot.require_matplotlib`); figures
are drawn on Agg canvases without ``pyplot``, so no global state changes. Angles are shown in
degrees, lengths in metres, times in seconds; the core's radians are converted here only.

``python -m trajga_ros.viz.figures SCENARIO.yaml [--seed N] [--preset P] -o DIR`` runs the command
without the rest of the command line (``make figures`` does).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import math
from pathlib import Path
import re
import sys
import textwrap
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.collision import interval_safety, link_distances, Scene
from trajga_ros.core.kinematics import TwoLinkArm
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.io.scenario import load_scenario, Scenario
from trajga_ros.planning import plan, PlanningProblem, PlanResult
from trajga_ros.viz.plan_plot import PlottingUnavailable, require_matplotlib

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: The generations whose best path the paper's Fig. 9 shows.
PAPER_SNAPSHOT_GENERATIONS = (5, 100, 500)
#: Resolution (dots per inch) of the PNG files.
DPI = 120
#: Size (inches) of every figure: a PNG is ``size * dpi`` pixels, whatever the scenario.
FIGURE_SIZES: dict[str, tuple[float, float]] = {
    'world': (10.0, 5.5),
    'joint_space': (8.0, 6.0),
    'trajectory': (8.0, 8.0),
    'convergence': (13.0, 5.0),
}
#: The figures of a plan, in the order they are written.
FIGURE_KINDS = tuple(FIGURE_SIZES)
#: Grid step (deg) of the sampled configuration-space obstacles.
JOINT_GRID_STEP_DEG = 0.5
#: Arm configurations drawn along the path in the ``world`` figure, start and target included.
ARM_POSES = 12

# The exit statuses of the command line (trajga_ros.cli.main), repeated: cli imports this module.
EXIT_FEASIBLE = 0
EXIT_INFEASIBLE = 1
EXIT_BAD_INPUT = 2

_START_COLOR = 'tab:green'
_TARGET_COLOR = 'tab:red'
_PATH_COLOR = 'tab:blue'
_INTERIOR_COLOR = 'tab:orange'
_OBSTACLE_COLORS = ('black', 'tab:purple', 'tab:brown', 'tab:olive', 'tab:cyan', 'tab:pink')


# --- the command ------------------------------------------------------------------------------

# argparse has no public name for the type of what add_subparsers returns.
def add_plot_command(commands: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """
    Register ``trajga plot SCENARIO.yaml [--seed N] [--preset P] -o DIR`` on a subparsers object.

    :param commands: what ``ArgumentParser.add_subparsers`` returned.
    :return: the new subcommand's parser; its ``command`` default is :func:`plot_command`.
    """
    plotting = commands.add_parser(
        'plot', help="draw the paper's figures of one scenario (needs matplotlib)",
        description='Plan one scenario offline and write its figures as PNG files into DIR: '
        'world space, joint space, joint trajectory (feasible plans only) and GA convergence. '
        'Exit status 0: feasible, 1: no feasible path (the other figures are still written), '
        '2: bad input.')
    plotting.add_argument('scenario', metavar='SCENARIO.yaml', help='the scenario file')
    plotting.add_argument('--seed', type=_seed, help="GA seed (overrides the scenario's ga.seed)")
    plotting.add_argument('--preset', choices=sorted(PRESETS), default='default',
                          help='GA preset the scenario overrides apply to (default: default)')
    plotting.add_argument('-o', '--output-dir', required=True, metavar='DIR',
                          help='directory for the PNG files (created when missing)')
    plotting.set_defaults(command=plot_command)
    return plotting


def plot_command(args: argparse.Namespace) -> int:
    """
    Plan a scenario and write its figures (the handler of ``trajga plot``).

    Prints a summary and the files written on stdout. On bad input (a bad scenario, matplotlib
    missing, an unreachable start or target, a start or target in collision, a directory that
    cannot be created) prints one line ``trajga: error: <reason>`` on stderr and writes no file.

    :param args: ``scenario``, ``seed`` (None: the scenario's), ``preset``, ``output_dir``.
    :return: 0 when a collision-free path was found, 1 when none was, 2 on bad input.
    """
    try:
        require_matplotlib()  # before planning, not after
        scenario = load_scenario(args.scenario)
        config = scenario.ga_config(args.preset,
                                    **({} if args.seed is None else {'seed': args.seed}))
    except (ValueError, PlottingUnavailable) as exc:  # ScenarioError is a ValueError
        return _error(str(exc))
    result = plan(scenario.problem, config, snapshot_generations=snapshot_generations(config))
    if result.outcome.is_input_error:
        return _error(f'{scenario.source}: {result.outcome.value}: {result.reason}')
    try:
        written = write_figures(scenario, result, args.output_dir)
    except (OSError, ValueError) as exc:
        return _error(f'cannot write the figures to {args.output_dir}: {exc}')
    summary = f'T = {result.cost_deg:.2f} deg' if result.feasible else result.reason
    print(f'{scenario.name}: {result.outcome.value} (preset {args.preset}, seed {result.seed}), '
          f'{summary}')
    for path in written.values():
        print(f'  wrote {path}')
    return EXIT_FEASIBLE if result.feasible else EXIT_INFEASIBLE


def main(argv: Sequence[str] | None = None) -> int:
    """
    Run ``trajga plot`` on its own: ``python -m trajga_ros.viz.figures SCENARIO.yaml ... -o DIR``.

    :param argv: the arguments after ``plot`` (default: ``sys.argv[1:]``).
    :return: the exit status of :func:`plot_command`, or 2 on a usage error.
    """
    parser = argparse.ArgumentParser(prog='trajga')
    add_plot_command(parser.add_subparsers())
    try:
        args = parser.parse_args(['plot', *(sys.argv[1:] if argv is None else argv)])
    except SystemExit as exc:  # --help, or a usage error already reported on stderr
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    return args.command(args)


def snapshot_generations(config: GAConfig) -> tuple[int, ...]:
    """
    Choose the generations to record for the convergence figure.

    :param config: the GA settings of the run.
    :return: the paper's generations (Fig. 9) that the run can reach, its first and its last.
    """
    chosen = {g for g in PAPER_SNAPSHOT_GENERATIONS if g <= config.generations}
    # The first generation is the last one too when there is nothing to search (k = 0).
    return tuple(sorted(chosen | {1, config.generations}))


def _seed(text: str) -> int:
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f'must be an integer >= 0, got {text!r}')
    return int(text)


def _error(message: str) -> int:
    print(f'trajga: error: {" ".join(message.splitlines())}', file=sys.stderr)
    return EXIT_BAD_INPUT


# --- writing ----------------------------------------------------------------------------------

def figure_paths(scenario: Scenario, result: PlanResult, directory: str | Path
                 ) -> dict[str, Path]:
    """
    Name the files :func:`write_figures` writes: ``<DIR>/<scenario name>_<kind>.png``.

    :return: kind (see :data:`FIGURE_KINDS`) to path; no ``trajectory`` for an infeasible plan.
    """
    stem = re.sub(r'[^A-Za-z0-9_.-]+', '_', scenario.name).strip('._') or 'scenario'
    kinds = [kind for kind in FIGURE_KINDS if result.feasible or kind != 'trajectory']
    return {kind: Path(directory) / f'{stem}_{kind}.png' for kind in kinds}


def write_figures(scenario: Scenario, result: PlanResult, directory: str | Path, *,
                  dpi: int = DPI) -> dict[str, Path]:
    """
    Draw the figures of a plan and save them as PNG files, creating ``directory`` if needed.

    :param scenario: the scenario planned.
    :param result: its result, planned with :func:`snapshot_generations` for Fig. 9.
    :param directory: where to write.
    :param dpi: resolution; every PNG is ``FIGURE_SIZES[kind] * dpi`` pixels.
    :return: kind to path of the files written (see :func:`figure_paths`).
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    :raises OSError: when the directory or a file cannot be written.
    """
    draw = {'world': world_figure, 'joint_space': joint_space_figure,
            'trajectory': trajectory_figure, 'convergence': convergence_figure}
    paths = figure_paths(scenario, result, directory)
    Path(directory).mkdir(parents=True, exist_ok=True)
    for kind, path in paths.items():
        draw[kind](scenario, result).savefig(path, dpi=dpi)
    return paths


# --- the figures ------------------------------------------------------------------------------

def world_figure(scenario: Scenario, result: PlanResult) -> Any:
    """
    Draw the workspace with the path and the arm along it (the paper's Fig. 7a and 8).

    The arm is drawn at :data:`ARM_POSES` instants equally spaced in time, coloured by the time
    from the start; an infeasible plan shows the best (colliding) candidate's path instead.

    :return: a ``matplotlib.figure.Figure`` on an Agg canvas.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """
    mpl = _Matplotlib()
    problem = scenario.problem
    arm = problem.arm
    figure = mpl.figure('world')
    axes = figure.add_subplot()
    _draw_scene(mpl, axes, scenario)
    shown = [problem.start, problem.target, np.zeros(2)]

    trajectory = result.trajectory
    if result.feasible and trajectory is not None and len(trajectory.t) > 1:
        times = np.linspace(0.0, trajectory.duration, ARM_POSES)
        poses = np.stack([np.interp(times, trajectory.t, trajectory.q[:, j])
                          for j in range(arm.dof)], axis=-1)
        colormap = mpl.colormaps['viridis']
        norm = mpl.colors.Normalize(0.0, trajectory.duration)
        for time, q in zip(times, poses):
            points = arm.joint_positions(q)
            axes.plot(points[:, 0], points[:, 1], '-o', color=colormap(norm(time)),
                      linewidth=1.2, markersize=3, alpha=0.8, zorder=2)
            shown.append(points)
        colorbar = figure.colorbar(mpl.ScalarMappable(norm=norm, cmap=colormap), ax=axes,
                                   location='bottom', shrink=0.5, aspect=40, pad=0.02)
        colorbar.set_label('time from start of the arm poses (s)')
        axes.plot([], [], '-o', color=colormap(0.5), linewidth=1.2, markersize=3,
                  label=f'arm at {ARM_POSES} equal times')
    if len(result.ee_path):
        axes.plot(result.ee_path[:, 0], result.ee_path[:, 1], '-', color=_PATH_COLOR,
                  linewidth=2.2, label='end-effector path', zorder=3)
        shown.append(result.ee_path)
    elif result.snapshots:
        last = max(result.snapshots)
        path = result.snapshots[last]
        axes.plot(path[:, 0], path[:, 1], '--', color=_PATH_COLOR, linewidth=1.5,
                  label=f'best candidate (colliding), generation {last}', zorder=3)
        shown.append(path)
        for q, color, label in ((arm.inverse(problem.start), _START_COLOR, 'arm at the start'),
                                (arm.inverse(problem.target), _TARGET_COLOR,
                                 'arm at the target')):
            points = arm.joint_positions(q)
            axes.plot(points[:, 0], points[:, 1], '-o', color=color, linewidth=2.5,
                      markersize=4, alpha=0.6, label=label, zorder=2)
        violation = first_violation(problem.arm, problem.scene, path)
        if violation is not None:
            step, q, what = violation
            points = arm.joint_positions(q)
            axes.plot(points[:, 0], points[:, 1], '-o', color='black', linewidth=2.5,
                      markersize=4, label=f'arm at step {step}: {what}', zorder=4)
            shown.append(points)
    if len(result.interior_points):
        points = result.interior_points
        which = 'interior points' if result.feasible else 'its interior points'
        axes.plot(points[:, 0], points[:, 1], 's', color=_INTERIOR_COLOR, markersize=7,
                  markeredgecolor='black', label=which, zorder=5)
        shown.append(points)
    _draw_ends(axes, problem.start, problem.target)
    _set_world_limits(axes, arm, np.vstack([np.reshape(p, (-1, 2)) for p in shown]))
    axes.set_title('world space', fontsize='medium')
    axes.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), fontsize='small',
                borderaxespad=0.0)
    _headline(figure, scenario, result)
    return figure


def joint_space_figure(scenario: Scenario, result: PlanResult) -> Any:
    """
    Draw the configuration space with the obstacle regions and the joint path (Fig. 2, 7b).

    Each obstacle's region (configurations where some link is within the clearance of it) is
    sampled by :func:`joint_space_occupancy` on a :data:`JOINT_GRID_STEP_DEG` grid over the
    joint limits and some margin; the limits are the dashed rectangle.

    :return: a ``matplotlib.figure.Figure`` on an Agg canvas.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """
    mpl = _Matplotlib()
    problem = scenario.problem
    arm, scene = problem.arm, problem.scene
    figure = mpl.figure('joint_space')
    axes = figure.add_subplot()
    theta1, theta2, occupied = joint_space_occupancy(arm, scene)
    extent = (*np.degrees(theta1[[0, -1]]), *np.degrees(theta2[[0, -1]]))
    cell = np.degrees(theta1[1] - theta1[0]) / 2.0, np.degrees(theta2[1] - theta2[0]) / 2.0
    extent = (extent[0] - cell[0], extent[1] + cell[0], extent[2] - cell[1], extent[3] + cell[1])
    image = np.zeros(occupied.shape[1:] + (4,))
    outside = ~arm.within_limits(np.stack(np.meshgrid(theta1, theta2), axis=-1))
    image[outside] = mpl.colors.to_rgba('0.85', 0.7)
    axes.fill_between([], [], color=image[outside][0] if outside.any() else '0.85',
                      label='outside the joint limits')
    for i, (region, point) in enumerate(zip(occupied, scene.obstacles)):
        if not region.any():
            continue  # out of reach
        color = mpl.colors.to_rgba(_obstacle_color(i), 0.75)
        image[region] = color
        axes.fill_between([], [], color=color, label=f'region of obstacle ({point[0]:g}, '
                                                     f'{point[1]:g})')
    axes.imshow(image, origin='lower', extent=extent, aspect='auto', interpolation='nearest',
                zorder=1)
    lower, upper = np.degrees(arm.joint_limits[:, 0]), np.degrees(arm.joint_limits[:, 1])
    axes.add_patch(mpl.patches.Rectangle(tuple(lower), *(upper - lower), fill=False,
                                         linestyle='--', edgecolor='0.3', linewidth=1.2,
                                         label='joint limits', zorder=2))
    if len(result.joint_path):
        q = np.degrees(result.joint_path)
        axes.plot(q[:, 0], q[:, 1], '-', color=_PATH_COLOR, linewidth=2.2, label='joint path',
                  zorder=3)
    elif result.snapshots:
        last = max(result.snapshots)
        q = np.degrees(arm.inverse(result.snapshots[last]))
        axes.plot(q[:, 0], q[:, 1], '--', color=_PATH_COLOR, linewidth=1.5,
                  label=f'best candidate (colliding), generation {last}', zorder=3)
    if len(result.interior_points):
        q = np.degrees(arm.inverse(result.interior_points))
        which = 'interior points' if result.feasible else 'its interior points'
        axes.plot(q[:, 0], q[:, 1], 's', color=_INTERIOR_COLOR, markersize=7,
                  markeredgecolor='black', label=which, zorder=5)
    q_start, q_target = np.degrees(arm.inverse(problem.start)), np.degrees(arm.inverse(
        problem.target))
    axes.plot(*q_start, 'o', color=_START_COLOR, markersize=9, markeredgecolor='black',
              label=f'start ({q_start[0]:.1f}, {q_start[1]:.1f}) deg', zorder=6)
    axes.plot(*q_target, '*', color=_TARGET_COLOR, markersize=15, markeredgecolor='black',
              label=f'target ({q_target[0]:.1f}, {q_target[1]:.1f}) deg', zorder=6)
    axes.set_xlim(extent[0], extent[1])
    axes.set_ylim(extent[2], extent[3])
    axes.set_xlabel('joint 1, theta1 (deg)')
    axes.set_ylabel('joint 2, theta2 (deg)')
    axes.grid(True, alpha=0.25)
    axes.set_title(f'joint space: both links, clearance {scene.clearance:g} m, '
                   f'{JOINT_GRID_STEP_DEG:g} deg grid', fontsize='medium')
    axes.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), fontsize='small',
                borderaxespad=0.0)
    _headline(figure, scenario, result)
    return figure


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
    mpl = _Matplotlib()
    problem = scenario.problem
    figure = mpl.figure('trajectory')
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
                        f'{trajectory.duration:.2f} s (TOPP-RA, rest to rest)',
                        fontsize='medium')
    panels[-1].set_xlabel('time from start (s)')
    panels[-1].set_xlim(0.0, max(trajectory.duration, 1e-3))
    _headline(figure, scenario, result)
    return figure


def convergence_figure(scenario: Scenario, result: PlanResult) -> Any:
    """
    Draw the GA's progress: ``T`` per generation, and the best path at a few (Fig. 9).

    Left: the best ``T`` so far and the mean ``T`` of the feasible individuals of each
    generation (deg), on a logarithmic generation axis; generations before the first feasible
    individual are shaded. Right: the best individual's end-effector path after the
    generations of :data:`PAPER_SNAPSHOT_GENERATIONS` the run reached (``result.snapshots``),
    and the path finally reported.

    :return: a ``matplotlib.figure.Figure`` on an Agg canvas.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """
    mpl = _Matplotlib()
    problem = scenario.problem
    figure = mpl.figure('convergence')
    costs, paths = figure.subplots(1, 2, width_ratios=(1.0, 1.25))

    best = np.degrees(np.asarray(result.best_history, dtype=float))
    mean = np.degrees(np.asarray(result.mean_history, dtype=float))
    generations = np.arange(1, len(best) + 1)
    shown = _shown_snapshots(problem, result)
    colormap = mpl.colormaps['plasma']
    snapshot_colors = [colormap(0.8 * i / max(len(shown) - 1, 1)) for i in range(len(shown))]
    infeasible = ~np.isfinite(best)
    costs.plot(generations, np.where(np.isfinite(mean), mean, np.nan), '-', color='0.55',
               linewidth=1.0, label='mean T of the feasible individuals')
    costs.plot(generations, np.where(infeasible, np.nan, best), '-', color=_PATH_COLOR,
               linewidth=2.0, label='best T so far')
    if len(best) == 0:
        costs.text(0.5, 0.5, f'no generation run ({result.stop_reason or "-"})',
                   transform=costs.transAxes, ha='center', va='center', fontsize='large')
        costs.set_yticks([])
    elif infeasible.all():
        costs.text(0.5, 0.5, 'no feasible individual\nin any generation',
                   transform=costs.transAxes, ha='center', va='center', fontsize='large',
                   color=_TARGET_COLOR)
        costs.axvspan(0.5, len(best) + 0.5, color=_TARGET_COLOR, alpha=0.12)
        costs.set_yticks([])
    elif infeasible.any():
        first = int(np.argmin(infeasible)) + 1
        costs.axvspan(0.5, first - 0.5, color=_TARGET_COLOR, alpha=0.15,
                      label='no feasible individual yet')
    for (generation, _, _), color in zip(shown, snapshot_colors):
        costs.axvline(generation, color=color, linestyle=':', linewidth=1.5)
    if len(best) > 1:
        costs.set_xscale('log')
    costs.set_xlim(0.8, max(len(best), 1) * 1.25)
    if len(best) and not infeasible.all():
        # The whole best curve, and the mean where it is not far above it.
        low = float(np.nanmin(best[~infeasible]))
        high = float(np.nanmax(best[~infeasible]))
        high = max(high, low + 1.0)
        margin = 0.05 * (high - low)
        costs.set_ylim(low - margin, high + 4.0 * margin)
    costs.set_xlabel('generation (log scale)' if len(best) > 1 else 'generation')
    costs.set_ylabel('T = mu T1 + (1 - mu) T2 (deg)')
    costs.set_title(f'T per generation ({result.generations} generations, stopped by '
                    f'{result.stop_reason or "-"})', fontsize='medium')
    costs.grid(True, which='both', alpha=0.25)
    if len(best) and not infeasible.all():
        costs.legend(loc='upper right', fontsize='small')

    _draw_scene(mpl, paths, scenario, full_legend=False)
    points = [problem.start, problem.target, np.zeros(2)]
    for i, ((_, path, label), color) in enumerate(zip(shown, snapshot_colors)):
        # Later paths are drawn thinner on top, so that equal ones stay visible.
        width = 1.6 + 1.2 * (len(shown) - 1 - i)
        paths.plot(path[:, 0], path[:, 1], '-', color=color, linewidth=width, label=label,
                   zorder=3 + i, solid_capstyle='round')
        points.append(path)
    _draw_ends(paths, problem.start, problem.target, labels=False)
    _set_world_limits(paths, problem.arm, np.vstack([np.reshape(p, (-1, 2)) for p in points]))
    paths.set_title('end-effector path of the best individual so far (Fig. 9)',
                    fontsize='medium')
    paths.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), fontsize='small',
                 borderaxespad=0.0)
    _headline(figure, scenario, result)
    return figure


def first_violation(arm: TwoLinkArm, scene: Scene, path: FloatArray
                    ) -> tuple[int, FloatArray, str] | None:
    """
    Find where an end-effector path first fails: unreachable, a joint limit or a collision.

    :param arm: the arm.
    :param scene: the obstacles (m) and clearance (m).
    :param path: end-effector positions (m), shape ``(n, 2)``.
    :return: ``(step, joint angles (rad), what failed)``: the pose is where a colliding step
        begins, or the last valid one before an invalid sample; None when the whole path is
        valid.
    """
    q = arm.inverse(path)
    valid = arm.within_limits(q)
    # A step collides when it joins two valid samples and fails the continuous check.
    colliding = ~interval_safety(q, arm.link_lengths, scene) & valid[:-1] & valid[1:]
    bad = ~valid | np.concatenate([colliding, [False]])
    if not bad.any():
        return None
    step = int(np.argmax(bad))
    if not valid[step]:
        what = 'unreachable' if np.isnan(q[step]).any() else 'outside the joint limits'
        return step, q[max(step - 1, 0)], what
    return step, q[step], f'collides before step {step + 1}'


def joint_space_occupancy(arm: TwoLinkArm, scene: Scene, step_deg: float = JOINT_GRID_STEP_DEG,
                          margin_deg: float = 10.0, max_cells: int = 1500
                          ) -> tuple[FloatArray, FloatArray, BoolArray]:
    """
    Sample the configuration-space region of every obstacle on a joint grid.

    A cell is marked when some configuration inside it may bring a link within the clearance of
    the obstacle: its centre's distance is at most the clearance plus how far a link point can
    move within half a cell (``(L1 + L2) h1 + L2 h2``, ``h`` the half-steps in rad). The region
    is thus never drawn smaller than it is; a clearance-0 obstacle, a curve in joint space
    (eq. 1), shows as a band about one cell wide.

    :param arm: the arm; the grid covers its joint limits and ``margin_deg`` on every side.
    :param scene: the obstacles (m) and clearance (m).
    :param step_deg: the grid step (deg), coarsened when an axis would get more than
        ``max_cells`` cells.
    :return: ``(theta1, theta2, occupied)``: the cell centres of each axis (rad), shapes
        ``(n1,)`` and ``(n2,)``, and one boolean image per obstacle, shape ``(o, n2, n1)``.
    """
    axes = []
    for lower, upper in np.degrees(arm.joint_limits):
        lower, upper = lower - margin_deg, upper + margin_deg
        step = max(step_deg, (upper - lower) / max_cells)
        count = int(math.ceil((upper - lower) / step))
        axes.append(np.radians(lower + step * (np.arange(count) + 0.5)))
    theta1, theta2 = axes
    q = np.stack(np.meshgrid(theta1, theta2, indexing='xy'), axis=-1)
    half1, half2 = (theta1[1] - theta1[0]) / 2.0, (theta2[1] - theta2[0]) / 2.0
    l1, l2 = arm.link_lengths
    pad = (l1 + l2) * half1 + l2 * half2
    occupied = np.zeros((len(scene.obstacles),) + q.shape[:2], dtype=bool)
    for i, point in enumerate(scene.obstacles):  # one at a time: memory stays one image
        distances = link_distances(q, arm.link_lengths, point[None, :])
        occupied[i] = np.any(distances[..., 0] <= scene.clearance + pad, axis=-1)
    return theta1, theta2, occupied


# --- helpers ----------------------------------------------------------------------------------

class _Matplotlib:
    """The few matplotlib pieces the figures use, imported when the first figure is drawn."""

    def __init__(self) -> None:
        require_matplotlib()
        try:
            from matplotlib import colormaps, colors, patches
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.cm import ScalarMappable
            from matplotlib.figure import Figure
        except ImportError as exc:  # a broken or too old installation
            raise PlottingUnavailable(f'the figures need matplotlib >= 3.6 ({exc})') from None
        self.colormaps = colormaps
        self.colors = colors
        self.patches = patches
        self.ScalarMappable = ScalarMappable
        self._canvas = FigureCanvasAgg
        self._figure = Figure

    def figure(self, kind: str) -> Any:
        """Return an empty figure of the size of ``kind`` on its own Agg canvas."""
        # 'compressed' places the legend of an equal-aspect axes next to it, not off the page.
        layout = 'compressed' if kind == 'world' else 'constrained'
        figure = self._figure(figsize=FIGURE_SIZES[kind], layout=layout)
        self._canvas(figure)
        return figure


def _obstacle_color(i: int) -> str:
    return _OBSTACLE_COLORS[i % len(_OBSTACLE_COLORS)]


def _headline(figure: Any, scenario: Scenario, result: PlanResult) -> None:
    """Title a figure: the scenario, the outcome and T, or why there is no path."""
    if result.feasible:
        text = f'{scenario.name}: T = {result.cost_deg:.2f} deg (seed {result.seed})'
    else:
        text = f'{scenario.name}: no path ({result.outcome.value}, seed {result.seed}): ' \
               f'{result.reason}'
    # About ten characters of the title's font per inch of figure.
    figure.suptitle(textwrap.fill(text, width=int(figure.get_figwidth() * 10)))


def _shown_snapshots(problem: PlanningProblem, result: PlanResult
                     ) -> list[tuple[int, FloatArray, str]]:
    """
    Pick the paths of the convergence figure: ``(generation, path, label)``, oldest first.

    The paper's generations the run reached, then the last one: the reported path when the
    plan is feasible, else the best (colliding) individual's.
    """
    last = result.generations

    def label(generation: int) -> str:
        if not 1 <= generation <= len(result.best_history):
            return 'no search (nothing to choose)'
        cost = result.best_history[generation - 1]
        what = f'T = {math.degrees(cost):.1f} deg' if math.isfinite(cost) else 'colliding'
        return f'generation {generation}: {what}'

    shown = [(generation, result.snapshots[generation], label(generation))
             for generation in sorted(result.snapshots)
             if generation in PAPER_SNAPSHOT_GENERATIONS and generation < last]
    if result.feasible and len(result.ee_path):
        # The reported path is the best one sampled densely: its T differs a little.
        dense = f'\n(reported path, {problem.dense_factor}x denser: {result.cost_deg:.1f} deg)'
        shown.append((last, result.ee_path, label(last) + dense))
    elif last in result.snapshots:
        shown.append((last, result.snapshots[last], label(last)))
    return shown


def _draw_scene(mpl: _Matplotlib, axes: Any, scenario: Scenario, full_legend: bool = True
                ) -> None:
    """Draw the reach circles, the base and the obstacles (one legend entry if not full)."""
    problem = scenario.problem
    arm, scene = problem.arm, problem.scene
    for radius, name, style in ((arm.outer_radius, 'R1', '--'), (arm.inner_radius, 'R3', ':')):
        if radius > 0.0:
            label = f'reach {name} = {radius:g} m' if full_legend else None
            axes.add_patch(mpl.patches.Circle((0.0, 0.0), radius, fill=False, linestyle=style,
                                              edgecolor='0.5', linewidth=1.0, label=label,
                                              zorder=1))
    axes.plot(0.0, 0.0, 'k^', markersize=8, label='base' if full_legend else None, zorder=4)
    reach = arm.outer_radius + scene.clearance
    for i, point in enumerate(scene.obstacles):
        color = _obstacle_color(i)
        far = ', out of reach' if np.hypot(*point) > reach else ''
        label = f'obstacle ({point[0]:g}, {point[1]:g}){far}' if full_legend else \
            ('obstacles' if i == 0 else None)
        axes.plot(*point, 'X', color=color, markersize=10, markeredgecolor='white', label=label,
                  zorder=6)
        if scene.clearance > 0.0:
            axes.add_patch(mpl.patches.Circle(tuple(point), scene.clearance, color=color,
                                              alpha=0.25, zorder=1))
    if scene.clearance > 0.0 and len(scene.obstacles):
        axes.fill_between([], [], color='0.3', alpha=0.25,
                          label=f'clearance {scene.clearance:g} m')
    axes.set_aspect('equal')
    axes.set_xlabel('x (m)')
    axes.set_ylabel('y (m)')
    axes.grid(True, alpha=0.25)


def _draw_ends(axes: Any, start: FloatArray, target: FloatArray, labels: bool = True) -> None:
    axes.plot(*start, 'o', color=_START_COLOR, markersize=10, markeredgecolor='black',
              label=f'start ({start[0]:g}, {start[1]:g})' if labels else None, zorder=7)
    axes.plot(*target, '*', color=_TARGET_COLOR, markersize=16, markeredgecolor='black',
              label=f'target ({target[0]:g}, {target[1]:g})' if labels else None, zorder=7)


def _set_world_limits(axes: Any, arm: TwoLinkArm, points: FloatArray) -> None:
    """Frame the reach circle, cut at the base's height when nothing drawn goes beyond it."""
    reach = arm.outer_radius
    pad = 0.08 * reach
    axes.set_xlim(-reach - pad, reach + pad)
    finite = points[np.all(np.isfinite(points), axis=1)]
    low = float(finite[:, 1].min()) if len(finite) else -reach
    high = float(finite[:, 1].max()) if len(finite) else reach
    bottom = -reach if low < -0.5 * reach else min(low, 0.0)
    top = reach if high > -0.5 * reach else max(high, 0.0)
    axes.set_ylim(bottom - pad, top + pad)


if __name__ == '__main__':
    sys.exit(main())
