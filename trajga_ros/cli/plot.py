"""
``trajga plot SCENARIO.yaml [--seed N] [--preset P] -o DIR``: the paper's figures of a scenario.

Plans the scenario offline, recording the best path after the paper's generations (Fig. 9),
and writes the figures of :mod:`trajga_ros.viz.figures` into ``DIR`` (``make figures`` runs it
on the paper's cases). Exit status (:mod:`trajga_ros.io.exit_codes`): 0 feasible, 1 no
feasible path (the other figures are still written), 2 bad input, 3 internal error; on 2 and
3 one line on stderr, nothing on stdout and no file written.
"""

from __future__ import annotations

import argparse
from typing import Any

from trajga_ros.cli.common import add_scenario_arguments, error, unplannable
from trajga_ros.cli.plan_chain import plot_chain
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario
from trajga_ros.io.exit_codes import exit_code
from trajga_ros.io.serialize import cost_text, outcome_line
from trajga_ros.planning import plan
from trajga_ros.viz.convergence import snapshot_generations
from trajga_ros.viz.figures import write_figures
from trajga_ros.viz.mpl import PlottingUnavailable, require_matplotlib


def add_plot_command(commands: Any) -> argparse.ArgumentParser:
    """
    Register ``trajga plot`` on what ``ArgumentParser.add_subparsers`` returned.

    :return: the subcommand's parser; its ``command`` default is :func:`plot_command`.
    """
    plotting = commands.add_parser(
        'plot', help="draw the paper's figures of one scenario (needs matplotlib)",
        description='Plan one scenario offline and write its figures as PNG files into DIR: '
        'world space, joint space, joint trajectory (feasible plans only) and GA convergence. '
        'Exit status 0: feasible, 1: no feasible path (the other figures are still written), '
        '2: bad input, 3: internal error.')
    add_scenario_arguments(plotting)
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
    :return: the exit status.
    """
    try:
        require_matplotlib()  # before planning, not after
        scenario = load_any_scenario(args.scenario)
        if not isinstance(scenario, ChainScenario):
            config = scenario.ga_config(args.preset,
                                        **({} if args.seed is None else {'seed': args.seed}))
    except (ValueError, PlottingUnavailable) as exc:  # ScenarioError is a ValueError
        return error(str(exc))
    if isinstance(scenario, ChainScenario):
        return plot_chain(args, scenario)
    result = plan(scenario.problem, config, snapshot_generations=snapshot_generations(config))
    failed = unplannable(str(scenario.source), result)
    if failed is not None:
        return failed
    try:
        written = write_figures(scenario, result, args.output_dir)
    except (OSError, ValueError) as exc:
        return error(f'cannot write the figures to {args.output_dir}: {exc}')
    print(f'{outcome_line(result, scenario=scenario.name, preset=args.preset)}, '
          f'{cost_text(result)}')
    for path in written.values():
        print(f'  wrote {path}')
    return exit_code(result.outcome)
