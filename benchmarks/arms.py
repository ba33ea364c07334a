"""
``python -m benchmarks.arms``: trajga against OMPL RRTConnect + simplification on chains.

On the shared problems (``../shared/scenarios/arms/`` and ``planar_chains/``, or a folder
given), both planners use the same robot model, :class:`trajga_ros.robot.chain.ChainRobot`:
OMPL's state validity is ``robot.clearance(q) > clearance`` and its edges are checked by
``robot.certify`` (a continuous certificate, stricter than MoveIt's discrete check at a
resolution), so the comparison is of the planners, not of the collision models. Per robot it
prints a Markdown table: success; plan time median and p90 (s) and the CPU time's median (the
process's, which other load on a shared machine changes less); joint travel ``sum |dq|`` and
the L2 length over the straight joint line's (a lower bound); ``T`` (weighted); the duration
(s) of the time-optimal trajectory along each path under the same velocity and acceleration
limits (:func:`trajga_ros.core.timing.time_parameterise`; OMPL's polyline is sampled densely
first, so that the timed spline follows it; trajga's dense path is timed as reported);
and how many reported paths the independent checker (:mod:`benchmarks.chain_check`) certifies.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path
import sys
import time
from typing import Any

import numpy as np
from trajga_ros.cli.plan_chain import chain_config, chain_problem, load_robot
from trajga_ros.core.timing import time_parameterise
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario
from trajga_ros.planning.joint_space import plan
from trajga_ros.planning.warm import warm_up

from benchmarks.chain_check import check_path

#: The shared problems: ``shared/scenarios`` beside the checkout (the steering repository's).
SHARED = Path(__file__).resolve().parents[2] / 'shared' / 'scenarios'
#: The problems run by default: the shared set where it exists, else the examples shipped.
DEFAULT = SHARED if SHARED.is_dir() else Path(__file__).resolve().parents[1] / 'config' / \
    'scenarios'

#: What the tables mean, printed above them.
NOTES = ('- both planners on the same model (ChainRobot: validity `clearance > clearance`, edges '
         '`certify`), one seed, one attempt per problem, these 2 shared cores\n'
         '- times include everything the call does (inverse kinematics, seeding, polishing; '
         'OMPL: set-up, RRTConnect, simplification); medians and p90 of the quality columns are '
         "over each planner's own successes, so they compare different sets of problems\n"
         '- a problem whose start or target the model refuses (START_IN_COLLISION, '
         'GOAL_IN_COLLISION) fails for both; "certified" is the independent checker '
         '(benchmarks.chain_check: Pinocchio + coal on the URDF meshes) on the reported path\n')
#: Largest joint step (rad) of the samples of a polyline before timing it.
TIMING_STEP = 0.01


def scenes(folders: list[Path], limit: int | None) -> list[Path]:
    """List the chain scenario files under ``folders`` (at most ``limit`` per folder)."""
    found = []
    for folder in folders:
        files = sorted(p for p in folder.glob('**/*.yaml') if 'robot' in p.read_text())
        found += files[:limit] if limit else files
    return found


def ompl_rrt_connect(problem: Any, budget: float) -> tuple[np.ndarray | None, float]:
    """
    Plan with OMPL RRTConnect, then ``simplifySolution`` (MoveIt's default pipeline).

    :return: the polyline ``(m, n)`` (None when no exact solution), the wall time and the
        process's CPU time (s).
    """
    from benchmarks.peers.ompl_planners import _ompl
    ob, og, _ = _ompl()
    started, cpu = time.perf_counter(), time.process_time()
    robot, obstacles, clearance = problem.robot, problem.obstacles, problem.clearance
    n = robot.dof
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for j, (low, high) in enumerate(robot.joint_limits):
        bounds.setLow(j, float(low))
        bounds.setHigh(j, float(high))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    info = setup.getSpaceInformation()

    def array(state: Any) -> np.ndarray:
        return np.array([state[i] for i in range(n)])

    def valid(state: Any) -> bool:
        return bool(robot.clearance(array(state), obstacles) > clearance)

    class Certified(ob.MotionValidator):
        """Edges certified by the robot's continuous certificate."""

        def checkMotion(self, s1: Any, s2: Any, *last_valid: Any) -> bool:  # noqa: N802
            return bool(robot.certify(np.stack([array(s1), array(s2)]), obstacles,
                                      clearance)[0])

    setup.setStateValidityChecker(valid)
    validator = Certified(info)
    info.setMotionValidator(validator)
    start, goal = space.allocState(), space.allocState()
    for state, q in ((start, problem.start), (goal, problem.goal)):
        for i in range(n):
            state[i] = float(q[i])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(info))
    setup.solve(budget)
    path = None
    if setup.haveExactSolutionPath():
        setup.simplifySolution()
        solution = setup.getSolutionPath()
        path = np.array([array(solution.getState(i)) for i in range(solution.getStateCount())])
    del validator
    return path, time.perf_counter() - started, time.process_time() - cpu


def measures(path: np.ndarray, problem: Any, polyline: bool) -> dict[str, float]:
    """
    Joint travel, L2 length and their ratios to the straight line, T and the duration.

    :param polyline: sample the path every :data:`TIMING_STEP` first, so that the timed spline
        follows the polyline that was checked (a planner's dense smooth path is timed as is).
    """
    straight = problem.goal - problem.start
    steps = np.diff(path, axis=0)
    travel = float(np.sum(np.abs(steps)))
    l2 = float(np.sum(np.linalg.norm(steps, axis=1)))
    dense = [path[:1]]
    for a, b in zip(path[:-1], path[1:]) if polyline else ():
        count = max(1, int(np.ceil(np.max(np.abs(b - a)) / TIMING_STEP)))
        dense.append(a + np.linspace(0, 1, count + 1)[1:, None] * (b - a))
    trajectory = time_parameterise(np.concatenate(dense) if polyline else path,
                                   problem.max_velocity,
                                   problem.max_acceleration)
    return {'travel_ratio': travel / max(float(np.sum(np.abs(straight))), 1e-12),
            'l2_ratio': l2 / max(float(np.linalg.norm(straight)), 1e-12),
            'T': float(problem.cost(path)), 'duration': float(trajectory.duration)}


def certified(path: np.ndarray, scenario: ChainScenario) -> bool:
    """Whether the independent checker certifies a path."""
    spec = scenario.robot
    verdict = check_path(str(spec.urdf), None if spec.srdf is None else str(spec.srdf),
                         list(spec.joints), dict(spec.fixed_joints), spec.base_link,
                         scenario.obstacles, path, scenario.clearance)
    return verdict.ok


def run(files: list[Path], budget: float, seed: int) -> list[dict[str, Any]]:
    """Plan every scene with both planners; one row per scene and planner."""
    rows = []
    # Compile (or load) every kernel first: no plan pays for it.
    warm_up()
    for path in files:
        scenario = load_any_scenario(path)
        if not isinstance(scenario, ChainScenario) or scenario.target_joints is None:
            continue
        robot = load_robot(scenario)
        problem = chain_problem(scenario, robot)
        group = 'planar' if 'planar' in str(path) else robot.name
        config = chain_config(scenario, 'default', seed=seed, max_planning_time=budget)
        cpu = time.process_time()
        result = plan(problem, config)
        attempts = [('trajga', result.joint_path if result.feasible else None,
                     result.plan_time_s, time.process_time() - cpu, result.path_source)]
        attempts.append(('OMPL RRTConnect+simplify', *ompl_rrt_connect(problem, budget), ''))
        for planner, q, seconds, cpu, source in attempts:
            row = {'scene': scenario.name, 'group': group, 'planner': planner,
                   'success': q is not None, 'time': seconds, 'cpu': cpu}
            if q is not None:
                row.update(measures(q, problem, planner != 'trajga'),
                           certified=certified(q, scenario))
            rows.append(row)
            print(f'{scenario.name:28s} {planner:26s} '
                  f'{"ok " if q is not None else "--"} {seconds:7.3f} s (cpu {cpu:6.3f} s) '
                  f'{source}',
                  file=sys.stderr)
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    """Format the rows as one Markdown table per group of scenes."""
    lines = []
    groups: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[row['group']].append(row)
    for group, items in groups.items():
        scenes_count = len({r['scene'] for r in items})
        lines += [f'### {group} ({scenes_count} problems)', '',
                  '| planner | success | time median (s) | time p90 (s) | CPU median (s) | '
                  'travel / straight median | p90 | L2 / straight median | T median (rad) | '
                  'duration median (s) | certified by the checker |',
                  '|---|---|---|---|---|---|---|---|---|---|---|']
        for planner in dict.fromkeys(r['planner'] for r in items):
            mine = [r for r in items if r['planner'] == planner]
            ok = [r for r in mine if r['success']]

            def q(key: str, p: float, among: list[dict[str, Any]] = ok) -> str:
                values = [r[key] for r in among]
                return f'{np.percentile(values, p):.3g}' if values else '-'

            lines.append(f'| {planner} | {len(ok)}/{len(mine)} | {q("time", 50, mine)} | '
                         f'{q("time", 90, mine)} | {q("cpu", 50, mine)} | '
                         f'{q("travel_ratio", 50)} | '
                         f'{q("travel_ratio", 90)} | {q("l2_ratio", 50)} | {q("T", 50)} | '
                         f'{q("duration", 50)} | {sum(r["certified"] for r in ok)}/{len(ok)} |')
        lines.append('')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the comparison and print the tables."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.arms', description=__doc__)
    parser.add_argument('folders', nargs='*', type=Path,
                        default=[DEFAULT / 'arms', DEFAULT / 'planar_chains'])
    parser.add_argument('--budget', type=float, default=1.0, help='time budget per plan (s)')
    parser.add_argument('--limit', type=int, help='at most this many scenes per folder')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--output', type=Path, help='also write the tables to this file')
    args = parser.parse_args(argv)
    started = time.perf_counter()
    rows = run(scenes(args.folders, args.limit), args.budget, args.seed)
    text = (f'## trajga vs OMPL RRTConnect + simplification (budget {args.budget:g} s, seed '
            f'{args.seed}, {time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}, '
            f'{time.perf_counter() - started:.0f} s)\n\n' + NOTES + '\n' + table(rows))
    print(text)
    if args.output is not None:
        args.output.write_text(text + '\n', encoding='utf-8')
    return 0


if __name__ == '__main__':
    sys.exit(main())
