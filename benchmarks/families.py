"""
``python -m benchmarks.families``: the planner on randomised families of scenes, against the truth.

The scenes are :mod:`benchmarks.family_scenes`'. The ground truth of each comes from the C-space
grid (:mod:`trajga_ros.planning.cspace`, margin 0, cells of ``--resolution`` deg), whose path
the independent checker (``benchmarks/independent_check.py``) verifies:

- ``T_opt``: the grid optimum (an upper bound on the true optimum), or the straight joint
  motion's ``T`` (the least of any path) when the independent checker finds it free;
- **required**: the grid finds a path that keeps :data:`EXTRA_CLEARANCE` of the reach (10 mm
  for the paper's 2 m arm) more than the clearance: a planner that does not solve the scene
  then has a *false failure*;
- **unsolvable**: by construction (the generator's argument), or proven by the optimistic model
  (:mod:`trajga_ros.planning.proof`) at the same resolution.

Each scene is planned with the default preset and seeds ``0 .. n - 1``. A success is a path the
independent checker accepts, that starts at the start and ends at the target; a *false success*
is a claimed path it refuses; a *false proof* is ``proven_infeasible`` on a scene the grid
solves. The table gives, per family: scenes, runs, solvable runs solved, false failures, false
successes, unsolvable scenes and how many runs reported them proven, false proofs, the median
and 90th percentile of ``T / T_opt`` and the median plan time. Exit status 1 on any false
success, false failure or false proof.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
import math
import statistics
import sys
import time
from typing import Any

import numpy as np
from trajga_ros.core.objective import joint_weights
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import PRESETS
from trajga_ros.io.scenario import scenario_from_dict
from trajga_ros.planning import plan, PlanningProblem
from trajga_ros.planning.cspace import resolution_for, search
from trajga_ros.planning.joint_paths import densify
from trajga_ros.planning.problem import end_configurations
from trajga_ros.planning.proof import prove_no_path
from trajga_ros.robot.two_link.collision import Scene

from benchmarks.family_scenes import FAMILIES, family_scenes, FamilyScene
from benchmarks.independent_check import path_violations

#: The extra clearance (fraction of the reach ``L1 + L2``) of a path that must be found.
EXTRA_CLEARANCE = 0.005
#: Default cell size (deg) of the ground truth's grid, and the most nodes it may have.
RESOLUTION_DEG = 0.5
MAX_NODES = 400_000


@dataclass(frozen=True)
class Truth:
    """
    The ground truth of a scene.

    :ivar t_opt: the grid optimum ``T`` (rad), None when the grid found no path.
    :ivar required: True when a path with the extra clearance exists (on the grid).
    :ivar unsolvable: True by construction or by proof.
    :ivar elapsed_s: wall time (s) of the computation.
    """

    t_opt: float | None
    required: bool
    unsolvable: bool
    elapsed_s: float


def usable(data: dict[str, Any]) -> bool:
    """Tell whether both ends of a drawn scene are valid for the planner (else draw again)."""
    problem = scenario_from_dict(data).problem
    return end_configurations(problem)[0] is Outcome.SUCCEEDED


def ground_truth(scene: FamilyScene, problem: PlanningProblem,
                 resolution_deg: float = RESOLUTION_DEG) -> Truth:
    """Compute the truth of a scene (the module docstring)."""
    started = time.perf_counter()
    arm = problem.arm
    _, _, starts, targets = end_configurations(problem)
    weights = joint_weights(problem.mu)
    resolution = max(math.radians(resolution_deg), resolution_for(arm.joint_limits, MAX_NODES))
    found = search(arm, problem.scene, weights, starts, targets, resolution, 0.0)
    t_opt = None
    if found.found and verified(problem, found.path):
        t_opt = found.cost
    # The straight joint motion's T is the least of any path: when it is free, it is T_opt
    # (the grid cannot follow a motion shorter than its cells).
    for q_start in starts:
        for q_target in targets:
            line = np.abs(q_target - q_start) @ weights
            if (t_opt is None or line < t_opt) and verified(
                    problem, densify(np.stack([q_start, q_target]))):
                t_opt = float(line)
    extra = Scene(problem.scene.obstacles,
                  problem.scene.clearance + EXTRA_CLEARANCE * arm.outer_radius)
    required = False
    if t_opt is not None:
        wider = search(arm, extra, weights, starts, targets, resolution, 0.0)
        required = wider.found and verified(problem, wider.path)
    unsolvable = scene.unsolvable
    if t_opt is None and not unsolvable:
        proof = prove_no_path(arm, problem.scene, starts, targets, resolution)
        unsolvable = proof.proven
    return Truth(t_opt, required, unsolvable, time.perf_counter() - started)


def verified(problem: PlanningProblem, q_path: np.ndarray) -> bool:
    """Judge a joint path with the independent checker: ends, limits, clearance, sweeps."""
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    arm = problem.arm
    if len(q_path) == 0 or not np.all(np.isfinite(q_path)):
        return False
    tolerance = 1e-6 * arm.outer_radius
    if np.linalg.norm(arm.forward(q_path[0]) - problem.start) > tolerance or \
            np.linalg.norm(arm.forward(q_path[-1]) - problem.target) > tolerance:
        return False
    limits = arm.joint_limits
    if np.any(q_path < limits[:, 0] - 1e-9) or np.any(q_path > limits[:, 1] + 1e-9):
        return False
    return path_violations(q_path, arm.link_lengths, problem.scene.obstacles,
                           problem.scene.clearance) == (0, 0)


def run_scene(scene: FamilyScene, truth: Truth, problem: PlanningProblem, seeds: int,
              preset: str = 'default') -> list[dict[str, Any]]:
    """Plan a scene once per seed and judge every plan against the truth."""
    rows = []
    for seed in range(seeds):
        result = plan(problem, PRESETS[preset].with_overrides(seed=seed))
        success = result.feasible and verified(problem, result.joint_path)
        rows.append({
            'family': scene.family, 'scene': scene.name, 'seed': seed,
            'outcome': result.outcome.value, 'source': result.path_source,
            'success': success, 'false_success': result.feasible and not success,
            'false_failure': truth.required and not success,
            'solvable': truth.t_opt is not None, 'unsolvable': truth.unsolvable,
            'proven': result.proven_infeasible,
            'false_proof': result.proven_infeasible and truth.t_opt is not None,
            'ratio': result.cost / truth.t_opt if success and truth.t_opt else None,
            'plan_time_s': result.plan_time_s, 'reason': result.reason,
        })
    return rows


def family_table(rows: list[dict[str, Any]]) -> str:
    """Format the rows as a table, one line per family and a total."""
    head = (f'{"family":<16} {"scenes":>6} {"runs":>5} {"solved":>9} {"false fail":>10} '
            f'{"false succ":>10} {"unsolvable":>10} {"proven":>7} {"false proof":>11} '
            f'{"med T/opt":>9} {"p90 T/opt":>9} {"med s":>6}')
    lines = [head]
    groups = [(family, [r for r in rows if r['family'] == family]) for family in FAMILIES]
    for family, group in groups + [('all', rows)]:
        if not group:
            continue
        solvable = [r for r in group if r['solvable']]
        unsolvable = [r for r in group if r['unsolvable']]
        ratios = [r['ratio'] for r in group if r['ratio'] is not None]
        median = f'{statistics.median(ratios):.3f}' if ratios else '-'
        p90 = f'{float(np.percentile(ratios, 90)):.3f}' if ratios else '-'
        scenes = len({r['scene'] for r in group})
        lines.append(
            f'{family:<16} {scenes:>6} {len(group):>5} '
            f'{sum(r["success"] for r in solvable):>4}/{len(solvable):<4} '
            f'{sum(r["false_failure"] for r in group):>10} '
            f'{sum(r["false_success"] for r in group):>10} '
            f'{len({r["scene"] for r in unsolvable}):>10} '
            f'{sum(r["proven"] for r in unsolvable):>3}/{len(unsolvable):<3} '
            f'{sum(r["false_proof"] for r in group):>11} {median:>9} {p90:>9} '
            f'{statistics.median(r["plan_time_s"] for r in group):>6.3f}')
    return '\n'.join(lines)


def evaluate(count: int, seeds: int, seed: int = 12, families: tuple[str, ...] = FAMILIES,
             resolution_deg: float = RESOLUTION_DEG, progress: Any = None
             ) -> list[dict[str, Any]]:
    """Draw the scenes, compute their truth and plan them: every judged run."""
    rows = []
    for scene in family_scenes(count, seed, families, accept=usable):
        problem = scenario_from_dict(scene.data).problem
        truth = ground_truth(scene, problem, resolution_deg)
        scene_rows = run_scene(scene, truth, problem, seeds)
        rows += scene_rows
        if progress is not None:
            progress(scene, truth, scene_rows)
    return rows


def failed(rows: list[dict[str, Any]]) -> bool:
    """Tell whether any run is a false success, a false failure or a false proof."""
    return any(r['false_success'] or r['false_failure'] or r['false_proof'] for r in rows)


def main(argv: list[str] | None = None) -> int:
    """Run the families and print the table (exit status 1 on any false verdict)."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.families',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--count', type=int, default=6, help='scenes per family (default 6)')
    parser.add_argument('--seeds', type=int, default=3, help='plans per scene (default 3)')
    parser.add_argument('--seed', type=int, default=12, help='seed of the scenes')
    parser.add_argument('--families', nargs='+', choices=FAMILIES, default=list(FAMILIES))
    parser.add_argument('--resolution', type=float, default=RESOLUTION_DEG, metavar='DEG',
                        help=f'cell size of the ground truth (default {RESOLUTION_DEG})')
    parser.add_argument('--json', metavar='FILE', help='also write every run as JSON')
    args = parser.parse_args(argv)

    def progress(scene: FamilyScene, truth: Truth, rows: list[dict[str, Any]]) -> None:
        verdicts = ', '.join(f'{r["outcome"]}/{r["source"] or "-"}'
                             + (f' {r["ratio"]:.3f}' if r['ratio'] else '') for r in rows)
        opt = '-' if truth.t_opt is None else f'{math.degrees(truth.t_opt):.2f}'
        print(f'{scene.name}: T_opt {opt} deg, required {truth.required}, unsolvable '
              f'{truth.unsolvable} ({truth.elapsed_s:.1f} s): {verdicts}', file=sys.stderr)

    rows = evaluate(args.count, args.seeds, args.seed, tuple(args.families), args.resolution,
                    progress)
    print(family_table(rows))
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(rows, stream, indent=1)
    return 1 if failed(rows) else 0


if __name__ == '__main__':
    sys.exit(main())
