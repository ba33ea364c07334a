"""
``python -m benchmarks.planar_forms``: which form of the planner wins where on planar chains.

Both forms of issue 18's item 3 plan each scene with the same budget (default 2 s, the issue's
target for planar chains) and seed, one after the other
(:func:`trajga_ros.planning.task_space_chain.plan_both`): the joint-space GA
(:mod:`trajga_ros.planning.joint_space`, with its RRT-Connect fallback) and the paper's own
task-space form (:mod:`trajga_ros.planning.task_space_chain`: the tip's Hermite path, the
redundant link angles as genes). The scenes: the shipped and shared planar chains (3-5 links,
joint or position targets) and our own families (:mod:`benchmarks.planar_chains`): solvable
scenes of 3, 4 and 5 links by construction, and unsolvable ones.

Per group and form: successes, how many of them the independent checker
(:mod:`benchmarks.chain_check`, Pinocchio + coal on the URDF's cylinders, continuous) accepts,
the median and p90 plan time (s), the median ``T`` (rad) and the median travel ratio
``sum |dq| / sum |q_goal - q_start|`` (joint targets only: a position target has no straight
line), and per scene solved by both the form with the lower ``T`` ("wins on T", ties within
0.1 % to neither; counted per run with several ``--seeds``). :func:`plan_scene` plans one
scene file with both forms. Exit status 1 when the checker
refutes a reported path or an unsolvable scene is reported solved.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import statistics
import sys
import tempfile
from typing import Any

import numpy as np
from trajga_ros.cli.plan_chain import chain_problem, load_robot
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario
from trajga_ros.planning.task_space_chain import FORMS, plan_both, PlannedForms

from benchmarks.chain_check import check_path
from benchmarks.planar_chains import solvable_scene, unsolvable_scene

ROOT = Path(__file__).resolve().parents[1]
#: The shipped planar scenes (the shared ones are the same files).
SHIPPED = ROOT / 'config' / 'scenarios' / 'planar_chains'


def verdict(scenario: ChainScenario, path: np.ndarray) -> bool:
    """Tell whether the independent checker accepts a joint path of the scenario."""
    spec = scenario.robot
    return check_path(str(spec.urdf), None if spec.srdf is None else str(spec.srdf),
                      list(spec.joints), dict(spec.fixed_joints), spec.base_link,
                      scenario.obstacles, path, scenario.clearance).ok


def run_scene(path: Path, group: str, budget: float, seeds: list[int],
              solvable: bool | None) -> list[dict[str, Any]]:
    """Plan one scene with both forms and each seed; one row per form and seed."""
    return [row for seed in seeds for row in _run_once(path, group, budget, seed, solvable)]


def plan_scene(path: str | Path, budget: float = 2.0, seed: int = 1
               ) -> tuple[ChainScenario, Any, Any, PlannedForms]:
    """
    Plan a planar-chain scene file with both forms (:func:`plan_both`).

    :param budget: ``max_planning_time`` (s) of each form.
    :return: the scenario, its robot, the request and both forms' results with the winner.
    :raises ValueError: for a scene that is not a chain's, or one the request refuses.
    """
    scenario = load_any_scenario(path)
    if not isinstance(scenario, ChainScenario):
        raise ValueError(f'{path}: not a serial-arm scenario (no robot: key)')
    robot = load_robot(scenario)
    problem = chain_problem(scenario, robot)
    return scenario, robot, problem, plan_both(problem, budget, seed)


def _run_once(path: Path, group: str, budget: float, seed: int,
              solvable: bool | None) -> list[dict[str, Any]]:
    scenario, robot, problem, planned = plan_scene(path, budget, seed)
    rows = []
    for form in FORMS:
        result = planned.results[form]
        row = {'scene': scenario.name, 'seed': seed, 'group': group, 'form': form,
               'dof': robot.dof,
               'success': result.feasible, 'time': result.plan_time_s, 'solvable': solvable,
               'outcome': result.outcome.name, 'source': result.path_source,
               'joint_target': scenario.target_joints is not None}
        if result.feasible:
            q = result.joint_path
            row['T'] = result.cost
            row['certified'] = verdict(scenario, q)
            if scenario.target_joints is not None:
                row['travel'] = float(np.sum(np.abs(np.diff(q, axis=0)))) / max(
                    float(np.sum(np.abs(problem.goal - problem.start))), 1e-12)
        else:
            row['reason'] = result.reason
        rows.append(row)
        print(f'{scenario.name:28s} {seed:2d} {form:12s} {result.outcome.name:14s} '
              f'{result.plan_time_s:6.3f} s  T {row.get("T", float("nan")):7.3f}  '
              f'{result.path_source or result.reason[:60]}', file=sys.stderr)
    return rows


def _median(values: list[float], q: float = 0.5) -> str:
    if not values:
        return '-'
    return f'{float(np.quantile(values, q)):.3g}' if q != 0.5 else \
        f'{statistics.median(values):.3g}'


def table(rows: list[dict[str, Any]]) -> str:
    """Format one Markdown table per group, with the per-scene wins on ``T``."""
    lines = []
    for group in dict.fromkeys(row['group'] for row in rows):
        mine = [row for row in rows if row['group'] == group]
        scenes = list(dict.fromkeys(row['scene'] for row in mine))
        runs = list(dict.fromkeys((row['scene'], row['seed']) for row in mine))
        by = {((row['scene'], row['seed']), row['form']): row for row in mine}
        wins = dict.fromkeys(FORMS, 0)
        for scene in runs:
            pair = [by[(scene, form)] for form in FORMS]
            if all(row['success'] for row in pair):
                costs = [row['T'] for row in pair]
                if abs(costs[0] - costs[1]) > 1e-3 * min(costs):
                    wins[FORMS[int(np.argmin(costs))]] += 1
        lines += [f'### {group} ({len(scenes)} scenes, {len(runs)} runs)', '',
                  '| form | solved | certified by the checker | time median (s) | p90 | '
                  'T median (rad) | travel ratio median | p90 | wins on T (both solved) |',
                  '|---|---|---|---|---|---|---|---|---|']
        for form in FORMS:
            of = [row for row in mine if row['form'] == form]
            ok = [row for row in of if row['success']]
            travel = [row['travel'] for row in ok if 'travel' in row]
            lines.append(
                f'| {form} | {len(ok)}/{len(of)} | {sum(row["certified"] for row in ok)}/'
                f'{len(ok)} | {_median([r["time"] for r in of])} | '
                f'{_median([r["time"] for r in of], 0.9)} | {_median([r["T"] for r in ok])} | '
                f'{_median(travel)} | {_median(travel, 0.9)} | {wins[form]} |')
        lines.append('')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the comparison and print the tables (module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--budget', type=float, default=2.0, help='s per form and scene')
    parser.add_argument('--seeds', type=int, nargs='+', default=[1])
    parser.add_argument('--families', type=int, default=6,
                        help='solvable scenes per link count (3, 4, 5)')
    parser.add_argument('--unsolvable', type=int, default=3)
    parser.add_argument('--shipped', type=Path, default=SHIPPED)
    args = parser.parse_args(argv)
    rows = []
    for path in sorted(args.shipped.glob('*.yaml')):
        rows += run_scene(path, 'shipped planar chains', args.budget, args.seeds, None)
    with tempfile.TemporaryDirectory() as folder:
        for links in (3, 4, 5):
            for index in range(args.families):
                scene = solvable_scene(300 + 10 * links + index, links=links)
                rows += run_scene(scene.write(folder), f'own families, {links} links, solvable',
                                  args.budget, args.seeds, True)
        for index in range(args.unsolvable):
            scene = unsolvable_scene(400 + index, links=3 + index % 3)
            rows += run_scene(scene.write(folder), 'own families, unsolvable', args.budget,
                              args.seeds, False)
    print(table(rows))
    refuted = [row for row in rows if row['success'] and not row['certified']]
    false = [row for row in rows if row['success'] and row['solvable'] is False]
    for row in refuted + false:
        print(f'FAIL {row["scene"]} {row["form"]}', file=sys.stderr)
    return 1 if refuted or false else 0


if __name__ == '__main__':
    sys.exit(main())
