"""
The ``trajga`` command line: its parser and the dispatch to the subcommands.

- ``trajga plan`` plans a scenario offline (:mod:`trajga_ros.cli.plan`);
- ``trajga plot`` writes the paper's figures of a scenario (:mod:`trajga_ros.cli.plot`);
- ``trajga bench`` benchmarks the paper's cases (:mod:`trajga_ros.cli.bench`);
- ``trajga request`` asks a running planner node for a plan
  (:mod:`trajga_ros.ros.client.client`) and ``trajga demo`` starts both nodes, plans the paper's
  one-obstacle case and executes it on the fake arm (:mod:`trajga_ros.ros.client.demo`). Both
  load rclpy only when they run, so the offline commands work without ROS.

Exit statuses: :mod:`trajga_ros.io.exit_codes`. A usage error is the one line
``trajga: error: ...`` on stderr (status 2). When stdout is closed early (``trajga plan ... |
head``) the command ends quietly with status 141, as a program killed by SIGPIPE.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import os
import sys
from typing import Any, NoReturn

from trajga_ros.cli.bench import add_bench_command
from trajga_ros.cli.common import non_negative_int, positive_float
from trajga_ros.cli.plan import add_plan_command
from trajga_ros.cli.plot import add_plot_command
from trajga_ros.io.exit_codes import EXIT_BAD_INPUT, EXIT_BROKEN_PIPE


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are the one-line ``trajga: error:`` too."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f'trajga: error: {message} (see {self.prog} --help)\n')


def build_parser() -> argparse.ArgumentParser:
    """
    Build the parser of ``trajga`` and its subcommands.

    :return: a parser whose result has a ``command`` callable taking the parsed arguments.
    """
    parser = _Parser(prog='trajga', description='Collision-free trajectories for a planar '
                     'two-link arm with a genetic algorithm (Tian & Collins 2004).')
    commands = parser.add_subparsers(title='commands', required=True, metavar='COMMAND')
    add_plan_command(commands)
    add_plot_command(commands)
    add_bench_command(commands)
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
    try:
        status = args.command(args)
        sys.stdout.flush()  # here, so that a closed pipe is caught below, not at exit
    except BrokenPipeError:
        _drop_stdout()
        return EXIT_BROKEN_PIPE
    return status


def _drop_stdout() -> None:
    """Point stdout at /dev/null: the interpreter's final flush would fail again otherwise."""
    # The usual recipe (Python's signal module documentation, "Note on SIGPIPE").
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # not a real file (a test's capture): nothing to flush
        pass
    finally:
        os.close(devnull)


def _add_ros_commands(commands: Any) -> None:
    """Add ``request`` and ``demo``, the commands that join a ROS graph."""
    request = commands.add_parser(
        'request', help='ask a running planner node for a plan (ROS client)',
        description="With --plan-only or --execute, send a goal to the planner node's "
        'plan_trajectory action (typed outcome; feedback on a terminal; Ctrl-C cancels). '
        "Without them, set the obstacles, then call the planner node's plan service (or, with "
        '--latest, publish start_pose/target_pose and call plan_latest) and print the outcome. '
        'Exit status 0: success, 1: no collision-free path (also canceled, or the arm did not '
        'execute the trajectory), 2: bad input or no planner, 3: internal error of the planner.')
    mode = request.add_mutually_exclusive_group()
    mode.add_argument('--plan-only', action='store_true',
                      help='plan_trajectory action, execute false: plan, send nothing to the arm')
    mode.add_argument('--execute', action='store_true',
                      help='plan_trajectory action, execute true: plan, send the trajectory, '
                      'wait until the arm reached its last point (or report why not)')
    mode.add_argument('--latest', action='store_true',
                      help='publish start/target on the topics and call plan_latest')
    request.add_argument('--scenario', metavar='SCENARIO.yaml',
                         help='take obstacles, start and target from a scenario file (the '
                         "planner's own parameters give the arm and the clearance)")
    request.add_argument('--obstacle', nargs=2, type=float, action='append', metavar=('X', 'Y'),
                         help='a point obstacle (m); repeat for more (with the action: sent in '
                         "the goal, added to the planner's obstacles topic)")
    request.add_argument('--no-obstacles', action='store_true',
                         help='clear the obstacles (with the action: no goal obstacles and '
                         '--ignore-obstacles-topic)')
    request.add_argument('--ignore-obstacles-topic', action='store_true',
                         help="action only: plan among the goal's obstacles alone")
    request.add_argument('--replan', action='store_true',
                         help='with --execute: while the arm moves, stop and replan when new '
                         'obstacles block the rest of the trajectory or the arm leaves it')
    request.add_argument('--start', nargs=2, type=float, metavar=('X', 'Y'),
                         help="end-effector start (m) (default: the arm's current state)")
    request.add_argument('--from-current', action='store_true',
                         help="start from the arm's current state even with --scenario")
    request.add_argument('--target', nargs=2, type=float, metavar=('X', 'Y'),
                         help='end-effector target (m)')
    request.add_argument('--preset', choices=('paper', 'default'),
                         help="action only: the GA preset (default: the node's parameter)")
    request.add_argument('--max-planning-time', type=positive_float, metavar='SECONDS',
                         help="action only: the planning budget (default: the node's "
                         'parameter)')
    chain = request.add_argument_group(
        'serial arms (Panda, UR5, any URDF chain; with --plan-only or --execute)')
    chain.add_argument('--joints', nargs='+', type=float, metavar='Q',
                       help='joint-space goal q1 ... qn (rad, m for prismatic joints), sent as '
                       "goal_joints; the names are --joint-names, else the --scene robot's "
                       "joints, else those of the arm's joint_states when as many")
    chain.add_argument('--joint-names', nargs='+', metavar='NAME',
                       help='the names of the --joints values, in their order')
    chain.add_argument('--pose', nargs='+', type=float, metavar='V',
                       help="pose goal of the planner's tip_link: x y z (m; position only) or "
                       'x y z qx qy qz qw (a quaternion, normalised)')
    chain.add_argument('--scene', metavar='SCENARIO.yaml',
                       help='a chain scenario: its obstacles are published as collision objects '
                       'on collision_objects (points go in the goal), and its target is the '
                       'goal unless --joints or --pose is given; frame: its base_link')
    chain.add_argument('--cloud', metavar='FILE.npy',
                       help='an (n, 3) array of points (m) published as a sensor_msgs/PointCloud2 '
                       'on obstacle_cloud (x, y, z float32), again at 5 Hz until the result')
    request.add_argument('--frame-id',
                         help="frame of the poses, objects and cloud sent (default: the --scene's "
                         'base_link, else base_link)')
    request.add_argument('--namespace', default='', help="the planner's namespace")
    request.add_argument('--wait', type=positive_float, metavar='SECONDS',
                         help="how long to wait for the planner's action server (default: 5) "
                         'or its topics and services (default: 10)')
    request.add_argument('--timeout', type=positive_float, default=120.0, metavar='SECONDS',
                         help='how long to wait for the answer, planning and execution '
                         'included (default: 120); with the action the goal is then canceled')
    request.add_argument('--json', action='store_true',
                         help='print the result as one JSON object (no feedback line)')
    request.set_defaults(command=_request_command)

    demo = commands.add_parser(
        'demo', help='run the planner and the fake arm and execute one plan',
        description="Start planner_node and fake_arm_node, plan the paper's one-obstacle case "
        '(or, with --robot, a MotionBenchMaker scene of a serial arm sent as collision '
        'objects), wait until the fake arm reaches the target, stop both. Exit status 0 on '
        'success.')
    demo.add_argument('--robot', choices=('two_link', 'panda', 'ur5'), default='two_link',
                      help="the arm: the paper's two-link arm (default), or a serial arm from "
                      'its URDF planned among its box scene')
    demo.add_argument('--scenario', metavar='SCENARIO.yaml',
                      help="the case to run (default: the paper's one-obstacle case; with "
                      "--robot: config/scenarios/arms/ROBOT/box/0001.yaml)")
    demo.add_argument('--seed', type=non_negative_int, help='GA seed of the planner')
    demo.add_argument('--time-scale', type=positive_float, default=1.0,
                      help='playback speed of the fake arm (default: 1.0, real time)')
    demo.add_argument('--timeout', type=positive_float, metavar='SECONDS',
                      help='give up after this long (default: 90; with --robot: 300, the '
                      "planner's model of a new robot takes minutes to build the first time)")
    demo.add_argument('--record', metavar='FILE.json',
                      help='with --robot: write the executed joint_states there, for python -m '
                      'benchmarks.chain_check_cli SCENARIO FILE.json (the independent checker)')
    demo.set_defaults(command=_demo_command)


def _request_command(args: argparse.Namespace) -> int:
    from trajga_ros.ros.client import client  # rclpy only for the commands that need it
    return client.run(args)


def _demo_command(args: argparse.Namespace) -> int:
    from trajga_ros.ros.client import demo  # rclpy only for the commands that need it
    return demo.run(args)


if __name__ == '__main__':
    sys.exit(main())
