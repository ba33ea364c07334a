"""
``trajga plan SCENARIO.yaml [--seed N] [--preset paper|default] [--json] [--plot FILE.png]``.

Plans one scenario offline, without a ROS graph (``docs/ros.md``), and prints the result:
one JSON object with ``--json`` (:func:`trajga_ros.io.serialize.plan_json`), else a few lines
for people (:func:`trajga_ros.io.serialize.plan_report`); a progress bar on a terminal's stderr
while the GA runs. Exit status (:mod:`trajga_ros.io.exit_codes`): 0 when a collision-free path
was found, 1 when none was, 2 on bad input, 3 on an internal error; on 2 and 3, one line on
stderr and nothing on stdout.

Before planning, the compiled kernels are loaded from numba's on-disk cache, or compiled when
it is cold (once per machine, some seconds; the command says so on stderr), so that the plan's
own time never includes a compilation (:func:`trajga_ros.planning.warm.warm_up`). When the
kernels cannot be loaded, one line on stderr says that the numpy reference runs, and why.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any, TextIO

from trajga_ros.cli.common import (
    add_scenario_arguments,
    error,
    file_name,
    positive_float,
    unplannable,
)
from trajga_ros.cli.plan_chain import FORMS, plan_chain
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario
from trajga_ros.io.exit_codes import exit_code
from trajga_ros.io.serialize import plan_json, plan_report
from trajga_ros.planning import plan
from trajga_ros.viz.mpl import PlottingUnavailable, require_matplotlib
from trajga_ros.viz.plan_plot import plot_plan


def add_plan_command(commands: Any) -> argparse.ArgumentParser:
    """
    Register ``trajga plan`` on what ``ArgumentParser.add_subparsers`` returned.

    :return: the subcommand's parser; its ``command`` default is :func:`plan_command`.
    """
    planning = commands.add_parser('plan', help='plan one scenario file offline',
                                   description='Plan one scenario offline. Exit status 0: '
                                   'feasible, 1: no feasible path, 2: bad input, 3: internal '
                                   'error.')
    add_scenario_arguments(planning)
    planning.add_argument('--json', action='store_true',
                          help='print the result as one JSON object')
    planning.add_argument('--plot', metavar='FILE.png', type=file_name,
                          help='also draw the path and joint angles (needs matplotlib)')
    planning.add_argument('--max-planning-time', type=positive_float, metavar='S',
                          help='time budget (s): the best path found by then, or TIMED_OUT')
    planning.add_argument('--form', choices=FORMS, default='joint_space',
                          help="a chain scenario's planner: the joint-space GA (default), the "
                          "paper's task-space form (planar chains) or both, keeping the lower "
                          'T (docs/arms.md)')
    planning.set_defaults(command=plan_command)
    return planning


def plan_command(args: argparse.Namespace) -> int:
    """
    Plan a scenario and print the result (the handler of ``trajga plan``).

    :param args: ``scenario``, ``seed`` (None: the scenario's), ``preset``, ``json``, ``plot``.
    :return: the exit status.
    """
    try:
        if args.plot is not None:
            require_matplotlib()  # before planning, not after
        scenario = load_any_scenario(args.scenario)
        budget = {} if args.max_planning_time is None else {
            'max_planning_time': args.max_planning_time}
        if not isinstance(scenario, ChainScenario):
            config = scenario.ga_config(args.preset, **budget,
                                        **({} if args.seed is None else {'seed': args.seed}))
    except (ValueError, PlottingUnavailable) as exc:  # ScenarioError is a ValueError
        return error(str(exc))
    if isinstance(scenario, ChainScenario):
        warm_up_kernels()
        return plan_chain(args, scenario, ProgressBar)
    warm_up_kernels()
    progress = ProgressBar(config.generations, sys.stderr) \
        if not args.json and sys.stderr.isatty() else None
    result = plan(scenario.problem, config, on_generation=progress)
    if progress is not None:
        progress.close()
    failed = unplannable(str(scenario.source), result)
    if failed is not None:
        return failed
    if args.plot is not None:
        try:
            plot_plan(scenario, result, args.plot)
        except (OSError, ValueError) as exc:
            return error(f'cannot write the plot {args.plot}: {exc}')
    if args.json:
        print(json.dumps(plan_json(result, scenario=scenario.name, preset=args.preset),
                         allow_nan=False))
    else:
        print(plan_report(result, scenario=scenario.name, preset=args.preset))
    return exit_code(result.outcome)


def warm_up_kernels() -> float:
    """
    Load the planner's compiled kernels, or compile them, saying so on stderr when compiling.

    When they cannot be loaded (numba missing, a kernel module broken) and
    ``TRAJGA_NO_COMPILE=1`` is not set, one line on stderr says that the numpy reference runs
    and why (:func:`trajga_ros.fast.choose`), and the plan goes on with it.

    :return: seconds spent (0 when the numpy reference runs).
    """
    from trajga_ros import fast
    from trajga_ros.planning import warm

    def say(message: str) -> None:
        print(f'trajga: {message}', file=sys.stderr, flush=True)

    started = time.perf_counter()
    fast.choose(say)
    warm.warm_up(say)  # nothing to do when the numpy reference runs
    return time.perf_counter() - started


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
