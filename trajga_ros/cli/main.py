"""
The ``trajga`` command line: plan a scenario offline, or benchmark the paper's cases.

``trajga plan SCENARIO.yaml [--seed N] [--preset paper|default] [--json] [--plot FILE.png]``
plans without a ROS graph (``INTERFACES.md``). Exit status: 0 when a collision-free path was
found, 1 when none was (no valid path, timed out, preempted), 2 on bad input (a bad scenario, a
missing file, an unreachable start or target, a start or target in collision), with one line
``trajga: error: <reason>`` on stderr and nothing on stdout.

``trajga bench [--seeds N] [--cases CASE ...] [--presets PRESET ...] [--json]`` runs the paper's
case studies (:mod:`trajga_ros.cli.bench`); exit status 1 when a case that has no collision-free
path was reported feasible.

``trajga request`` is a ROS client of a running planner node (:mod:`trajga_ros.ros.client`,
exit status as ``trajga plan``) and ``trajga demo`` starts both nodes, plans the paper's
one-obstacle case and executes it on the fake arm (:mod:`trajga_ros.ros.demo`). Both import
rclpy only when they run, so the offline commands work without ROS.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import json
import math
import sys
from typing import Any, NoReturn, TextIO

from trajga_ros.cli import bench
from trajga_ros.ga import PRESETS
from trajga_ros.io.scenario import load_scenario, Scenario
from trajga_ros.planning import plan, PlanResult
from trajga_ros.viz.figures import add_plot_command
from trajga_ros.viz.plan_plot import plot_plan, PlottingUnavailable, require_matplotlib

EXIT_FEASIBLE = 0
EXIT_INFEASIBLE = 1
EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are the one-line ``trajga: error:`` too."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f'trajga: error: {message} (see {self.prog} --help)\n')


def _non_negative_int(text: str) -> int:
    value = int(text) if text.lstrip('-').isdigit() else None
    if value is None or value < 0:
        raise argparse.ArgumentTypeError(f'must be an integer >= 0, got {text!r}')
    return value


def _positive_int(text: str) -> int:
    value = _non_negative_int(text)
    if value == 0:
        raise argparse.ArgumentTypeError(f'must be an integer >= 1, got {text!r}')
    return value


def _file_name(text: str) -> str:
    # An empty name would make matplotlib write a hidden '.png' in the working directory.
    if not text.strip():
        raise argparse.ArgumentTypeError('needs a file name, got an empty one')
    return text


def build_parser() -> argparse.ArgumentParser:
    """
    Build the parser of ``trajga`` and its subcommands.

    :return: a parser whose result has a ``command`` callable taking the parsed arguments.
    """
    parser = _Parser(prog='trajga', description='Collision-free trajectories for a planar '
                     'two-link arm with a genetic algorithm (Tian & Collins 2004).')
    commands = parser.add_subparsers(title='commands', required=True, metavar='COMMAND')

    planning = commands.add_parser('plan', help='plan one scenario file offline',
                                   description='Plan one scenario offline. Exit status 0: '
                                   'feasible, 1: no feasible path, 2: bad input.')
    planning.add_argument('scenario', metavar='SCENARIO.yaml', help='the scenario file')
    planning.add_argument('--seed', type=_non_negative_int,
                          help="GA seed (overrides the scenario's ga.seed)")
    planning.add_argument('--preset', choices=sorted(PRESETS), default='default',
                          help='GA preset the scenario overrides apply to (default: default)')
    planning.add_argument('--json', action='store_true',
                          help='print the result as one JSON object')
    planning.add_argument('--plot', metavar='FILE.png', type=_file_name,
                          help='also draw the path and joint angles (needs matplotlib)')
    planning.set_defaults(command=_plan_command)
    add_plot_command(commands)

    benchmark = commands.add_parser('bench', help="benchmark the paper's case studies",
                                    description="Plan the paper's cases with seeds 0..N-1 "
                                    'under each preset and tabulate cost and time.')
    benchmark.add_argument('--seeds', type=_positive_int, default=10,
                           help='seeds per case and preset (default: 10)')
    benchmark.add_argument('--cases', nargs='+', choices=bench.ALL_CASES,
                           default=list(bench.ALL_CASES), metavar='CASE',
                           help=f'cases to run (default: all: {", ".join(bench.ALL_CASES)})')
    benchmark.add_argument('--presets', nargs='+', choices=sorted(PRESETS),
                           default=sorted(PRESETS), metavar='PRESET',
                           help='presets to run (default: all)')
    benchmark.add_argument('--json', action='store_true',
                           help='print the statistics and every run as JSON')
    benchmark.set_defaults(command=_bench_command)
    _add_ros_commands(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """
    Run ``trajga`` (the console script).

    :param argv: the arguments after the program name (default: ``sys.argv[1:]``).
    :return: the exit status.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error already reported on stderr
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    return args.command(args)


def _error(message: str) -> int:
    print(f'trajga: error: {" ".join(message.splitlines())}', file=sys.stderr)
    return EXIT_BAD_INPUT


def _plan_command(args: argparse.Namespace) -> int:
    try:
        if args.plot is not None:
            require_matplotlib()  # before planning, not after
        scenario = load_scenario(args.scenario)
        config = scenario.ga_config(args.preset,
                                    **({} if args.seed is None else {'seed': args.seed}))
    except (ValueError, PlottingUnavailable) as exc:  # ScenarioError is a ValueError
        return _error(str(exc))
    progress = ProgressBar(config.generations, sys.stderr) \
        if not args.json and sys.stderr.isatty() else None
    result = plan(scenario.problem, config, on_generation=progress)
    if progress is not None:
        progress.close()
    if result.outcome.is_input_error:
        return _error(f'{scenario.source}: {result.outcome.value}: {result.reason}')
    if args.plot is not None:
        try:
            plot_plan(scenario, result, args.plot)
        except (OSError, ValueError) as exc:
            return _error(f'cannot write the plot {args.plot}: {exc}')
    if args.json:
        print(json.dumps(plan_to_json(scenario, result, args.preset), allow_nan=False))
    else:
        print(format_summary(scenario, result, args.preset))
    return EXIT_FEASIBLE if result.feasible else EXIT_INFEASIBLE


class ProgressBar:
    """
    A one-line progress bar on a terminal: generation and best T while the GA runs.

    Used as the planner's ``on_generation`` callback; redraws at most ten times a second, and
    :meth:`close` erases the line so that the summary that follows starts clean.

    :param generations: the most generations the run may take.
    :param stream: where to draw (a terminal).
    """

    width = 30

    def __init__(self, generations: int, stream: TextIO) -> None:
        self.generations = max(1, generations)
        self.stream = stream
        self.last_draw = -math.inf

    def __call__(self, generation: int, best: float, feasible: bool, elapsed: float) -> None:
        """Redraw the bar after a generation (throttled)."""
        if elapsed - self.last_draw < 0.1 and generation < self.generations:
            return
        self.last_draw = elapsed
        done = int(self.width * generation / self.generations)
        cost = f'best T {math.degrees(best):7.2f} deg' if feasible else 'no feasible path yet'
        self.stream.write(f'\r[{"#" * done}{"." * (self.width - done)}] generation '
                          f'{generation}/{self.generations}, {cost}, {elapsed:5.2f} s')
        self.stream.flush()

    def close(self) -> None:
        """Erase the bar."""
        self.stream.write('\r\033[K')
        self.stream.flush()


def _finite(value: float) -> float | None:
    """JSON has no inf or NaN: they become null."""
    return float(value) if math.isfinite(value) else None


def plan_to_json(scenario: Scenario, result: PlanResult, preset: str) -> dict[str, Any]:
    """
    Convert a plan to the JSON object of ``trajga plan --json`` (rad, m, s; INTERFACES.md).

    :param scenario: the scenario planned.
    :param result: its result.
    :param preset: the GA preset used.
    :return: JSON-ready data with finite floats only (inf and NaN become null).
    """
    trajectory = result.trajectory
    points = [] if trajectory is None else [
        {'t': float(t), 'positions': q.tolist(), 'velocities': qd.tolist(),
         'accelerations': qdd.tolist()}
        for t, q, qd, qdd in zip(trajectory.t, trajectory.q, trajectory.qd, trajectory.qdd)]
    return {
        'scenario': scenario.name,
        'preset': preset,
        'outcome': result.outcome.value,
        'feasible': result.feasible,
        'reason': result.reason,
        'note': result.note,
        'cost': _finite(result.cost),
        'cost_deg': _finite(result.cost_deg),
        'joint_path': result.joint_path.tolist(),
        'ee_path': result.ee_path.tolist(),
        'interior_points': result.interior_points.tolist(),
        'trajectory': points,
        'duration_s': None if trajectory is None else trajectory.duration,
        'generations': result.generations,
        'evaluations': result.evaluations,
        'unique_evaluations': result.unique_evaluations,
        'stop_reason': result.stop_reason,
        'plan_time_s': result.plan_time_s,
        'timing_time_s': result.timing_time_s,
        'seed': result.seed,
        'best_history': [_finite(cost) for cost in result.best_history],
    }


def format_summary(scenario: Scenario, result: PlanResult, preset: str) -> str:
    """
    Describe a plan in a few human-readable lines (angles in degrees).

    :param scenario: the scenario planned.
    :param result: its result.
    :param preset: the GA preset used.
    """
    lines = [f'{scenario.name}: {result.outcome.value} (preset {preset}, seed {result.seed})']
    if result.feasible:
        lines.append(f'  T = {result.cost_deg:.2f} deg ({result.cost:.4f} rad)')
    for remark in (result.reason, result.note):
        if remark:
            lines.append(f'  {remark}')
    points = ', '.join(f'({x:.3f}, {y:.3f})' for x, y in result.interior_points)
    which = '' if result.feasible else ' of the best (colliding) candidate'
    lines.append(f'  interior points{which} (m): {points or "none"}')
    lines.append(f'  plan time {result.plan_time_s:.3f} s: {result.generations} generations, '
                 f'{result.evaluations} evaluations ({result.unique_evaluations} unique), '
                 f'stopped by {result.stop_reason or "-"}')
    if result.trajectory is not None:
        lines.append(f'  trajectory: {len(result.trajectory.t)} points, '
                     f'{result.trajectory.duration:.2f} s')
    return '\n'.join(lines)


def _bench_command(args: argparse.Namespace) -> int:
    def progress(result: bench.CaseResult) -> None:
        summary = result.summary()
        print(f'trajga bench: {result.case} ({result.preset}): {summary["successes"]}/'
              f'{summary["run_count"]} feasible, {result.wall_time_s:.1f} s', file=sys.stderr)

    results = bench.run_bench(args.cases, args.presets, args.seeds, progress)
    if args.json:
        print(json.dumps(bench.bench_json(results, args.seeds), allow_nan=False))
    else:
        print(bench.format_table(results))
    return EXIT_INFEASIBLE if bench.bench_failed(results) else EXIT_FEASIBLE


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'must be a finite number, got {text!r}')
    return value


def _positive_float(text: str) -> float:
    value = _finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text!r}')
    return value


def _add_ros_commands(commands: Any) -> None:
    """Add ``request`` and ``demo``, the commands that join a ROS graph."""
    request = commands.add_parser(
        'request', help='ask a running planner node for a plan (ROS client)',
        description="Set the obstacles, then call the planner node's plan service (or, with "
        '--latest, publish start_pose/target_pose and call plan_latest) and print the outcome. '
        'Exit status 0: success, 1: no collision-free path, 2: bad input or no planner.')
    request.add_argument('--scenario', metavar='SCENARIO.yaml',
                         help='take obstacles, start and target from a scenario file (the '
                         "planner's own parameters give the arm and the clearance)")
    request.add_argument('--obstacle', nargs=2, type=float, action='append', metavar=('X', 'Y'),
                         help='a point obstacle (m); repeat for more')
    request.add_argument('--no-obstacles', action='store_true', help='clear the obstacles')
    request.add_argument('--start', nargs=2, type=float, metavar=('X', 'Y'),
                         help="end-effector start (m) (default: the arm's current state)")
    request.add_argument('--from-current', action='store_true',
                         help="start from the arm's current state even with --scenario")
    request.add_argument('--target', nargs=2, type=float, metavar=('X', 'Y'),
                         help='end-effector target (m)')
    request.add_argument('--latest', action='store_true',
                         help='publish start/target on the topics and call plan_latest')
    request.add_argument('--frame-id', default='base_link',
                         help='frame of the poses sent (default: base_link)')
    request.add_argument('--namespace', default='', help="the planner's namespace")
    request.add_argument('--wait', type=_positive_float, default=10.0, metavar='SECONDS',
                         help="how long to wait for the planner's topics and services "
                         '(default: 10)')
    request.add_argument('--timeout', type=_positive_float, default=120.0, metavar='SECONDS',
                         help='how long to wait for the answer (default: 120)')
    request.add_argument('--json', action='store_true', help='print the result as JSON')
    request.set_defaults(command=_request_command)

    demo = commands.add_parser(
        'demo', help='run the planner and the fake arm and execute one plan',
        description="Start planner_node and fake_arm_node, plan the paper's one-obstacle case, "
        'wait until the fake arm reaches the target, stop both. Exit status 0 on success.')
    demo.add_argument('--scenario', metavar='SCENARIO.yaml',
                      help="the case to run (default: the paper's one-obstacle case)")
    demo.add_argument('--seed', type=_non_negative_int, help='GA seed of the planner')
    demo.add_argument('--time-scale', type=_positive_float, default=1.0,
                      help='playback speed of the fake arm (default: 1.0, real time)')
    demo.add_argument('--timeout', type=_positive_float, default=90.0, metavar='SECONDS',
                      help='give up after this long (default: 90)')
    demo.set_defaults(command=_demo_command)


def _request_command(args: argparse.Namespace) -> int:
    from trajga_ros.ros import client as request  # rclpy only for the commands that need it
    return request.run(args)


def _demo_command(args: argparse.Namespace) -> int:
    from trajga_ros.ros import demo  # rclpy only for the commands that need it
    return demo.run(args)


if __name__ == '__main__':
    sys.exit(main())
