"""
``python -m trajga_ros.cli.prepare_robots SCENARIO.yaml ...``: fit the robots' coverings once.

A serial arm's collision coverings (:mod:`trajga_ros.robot.chain.covering`: a fine one and a
coarse first test) are fitted the first time its URDF is loaded on a machine (a few minutes
for a Panda or a UR5 on 2 cores) and kept on disk (:mod:`trajga_ros.robot.chain.cache`).
``make kernels`` runs this before the tests, the demo and the benchmarks, as it compiles the
kernels, so that no test's timeout and no measured plan includes a fit.
"""

from __future__ import annotations

import sys
import time

from trajga_ros.cli.plan_chain import load_robot
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario


def main(argv: list[str] | None = None) -> int:
    """
    Load the robot of every chain scenario named, fitting its covering when not yet on disk.

    :param argv: scenario files (default: ``sys.argv[1:]``).
    :return: 0, or 2 when a scenario or its robot is refused (the reason on stderr).
    """
    for path in sys.argv[1:] if argv is None else argv:
        started = time.perf_counter()
        try:
            scenario = load_any_scenario(path)
            if not isinstance(scenario, ChainScenario):
                raise ValueError('not a serial-arm scenario (it has no robot: key)')
            robot = load_robot(scenario)
        except ValueError as error:
            print(f'prepare_robots: {path}: {error}', file=sys.stderr)
            return 2
        worst = 1000.0 * max(robot.covering_bounds().values())
        coarse = '' if robot.coarse is None else (
            f'; coarse: {len(robot.coarse.radii)} spheres, bound up to '
            f'{1000.0 * float(robot.coarse.bounds.max(initial=0.0)):.1f} mm')
        print(f'robot {robot.name}: {robot.dof} joints, coverings ready in '
              f'{time.perf_counter() - started:.1f} s (fine: {len(robot.spheres.radii)} spheres, '
              f'bound up to {worst:.1f} mm{coarse})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
