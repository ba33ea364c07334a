"""
``python -m benchmarks.chain_check_cli SCENARIO.yaml PLAN.json``: the checker on a plan's output.

For example ``trajga plan S.yaml --json | python -m benchmarks.chain_check_cli S.yaml -``.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario

from benchmarks.chain_check import check_path


def main(argv: list[str] | None = None) -> int:
    """
    Check the ``joint_path`` of a plan (``python -m benchmarks.chain_check_cli S.yaml P.json``).

    ``PLAN.json`` is what ``trajga plan SCENARIO.yaml --json`` printed (``-`` reads stdin).
    Prints the verdict; exit status 0 when the path passes, 1 when it fails, 2 on bad input.
    """
    parser = argparse.ArgumentParser(prog='python -m benchmarks.chain_check_cli',
                                     description=main.__doc__)
    parser.add_argument('scenario')
    parser.add_argument('plan')
    args = parser.parse_args(argv)
    try:
        scenario = load_any_scenario(args.scenario)
        if not isinstance(scenario, ChainScenario):
            raise ValueError(f'{args.scenario} is not a chain scenario')
        text = sys.stdin.read() if args.plan == '-' else open(args.plan, encoding='utf-8').read()
        plan = json.loads(text)
        path = np.asarray(plan['joint_path'], dtype=float)
        names = plan.get('joint_names') or scenario.robot.joints
    except (OSError, ValueError, KeyError) as exc:
        print(f'chain_check: error: {exc}', file=sys.stderr)
        return 2
    if len(path) == 0:
        print('chain_check: error: the plan has no joint_path', file=sys.stderr)
        return 2
    spec = scenario.robot
    verdict = check_path(str(spec.urdf), None if spec.srdf is None else str(spec.srdf), names,
                         dict(spec.fixed_joints), spec.base_link, scenario.obstacles, path,
                         scenario.clearance)
    if verdict.ok:
        print(f'ok: {len(path)} configurations, {verdict.queries} distance queries, '
              f'{verdict.seconds * 1000:.1f} ms')
        return 0
    print(f'FAILED at segment {verdict.segment}, s = {verdict.s:.6f}: {verdict.reason}; '
          f'configuration {np.round(verdict.configuration, 6).tolist()}')
    return 1


if __name__ == '__main__':
    raise SystemExit(main())
