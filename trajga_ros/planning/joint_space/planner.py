"""
The paper's planner for any serial chain: a GA over a joint-space Hermite path's interior points.

It minimises the weighted joint rotation ``T``; every reported path is certified.

For each goal configuration (one, or several from inverse kinematics, least straight-line ``T``
first, while that bound can still beat the best plan):

1. the straight joint-space line, the least ``T`` of any path, is reported when the robot
   certifies it;
2. otherwise the GA (:func:`trajga_ros.ga.run_ga`, the project's engine, over the genes of
   :class:`~trajga_ros.planning.joint_space.model.HermiteJointModel`) starts from the best of
   the seeds of :mod:`~trajga_ros.planning.joint_space.seeds` (not run when a seed's ``T`` is
   already within :data:`GOOD_ENOUGH` of the straight line's), within a share
   :data:`GA_SHARE` of the budget; its best certified candidate is polished by the compass
   search;
3. when no goal gave a path, RRT-Connect (:mod:`~trajga_ros.planning.joint_space.connect`)
   searches the joint space with the rest of the budget; its polyline is shortened by full
   shortcuts, then partial ones (one joint at a time); the shortened polyline's waypoints
   become the interior points of a Hermite path (up to :data:`MAX_SEEDED_POINTS`), which the GA
   and the polish refine (``'seeded_ga'``, ``'rrt_connect_smoothed'``); when that smooth path
   cannot be certified, the polyline itself is reported (``'rrt_connect'``), as it is when the
   smooth path's ``T`` is over :data:`SMOOTH_PREMIUM` times the polyline's.

The GA stops once its feasible best is within :data:`GOOD_ENOUGH` of the straight line's
``T`` (``stop_reason`` ``'good_enough'``), the polish within :data:`POLISH_ENOUGH`, the
shortcuts within :data:`GOOD_ENOUGH`.

``path_source`` (:data:`JOINT_SPACE_SOURCES`, all in :data:`trajga_ros.planning.PATH_SOURCES`)
says what produced the path: ``'trivial'`` (start is goal), ``'straight_joint_motion'`` (step
1), ``'seed_polished'`` (a seed good enough that no GA ran, polished), ``'ga'`` (the GA ran),
``'rrt_connect_smoothed'`` (the Hermite path through RRT-Connect's waypoints, polished, no GA
ran), ``'seeded_ga'`` (the GA ran from it), ``'rrt_connect'`` (the certified polyline).

The budget (:mod:`~trajga_ros.planning.joint_space.budget`) is kept on every phase: the search
ends at ``1 -`` :data:`FINISH_SHARE` of it, no certificate chunk starts that would end after it
(TIMED_OUT then, unless a path was already certified).

Every reported ``joint_path`` is densely sampled and certified by ``robot.certify`` read as
straight segments in joint space, with the clearance plus an execution margin (for the
controller's interpolation between the points; at most half of the ends' spare clearance).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import GAConfig, GAResult, PRESETS, rank_order, run_ga
from trajga_ros.planning.joint_space.budget import Budget
from trajga_ros.planning.joint_space.connect import (
    EdgeChecker,
    partial_shortcut,
    REPORT_PIECE,
    rrt_connect,
    shortcut,
    spread_knots,
)
from trajga_ros.planning.joint_space.ends import check_ends
from trajga_ros.planning.joint_space.model import densify, HermiteJointModel
from trajga_ros.planning.joint_space.problem import JointSpaceProblem
from trajga_ros.planning.joint_space.report import finish, Found, report
from trajga_ros.planning.joint_space.seeds import initial_seeds, polish
from trajga_ros.planning.joint_space.settings import (  # noqa: F401 - the planner's names
    BARREN_GENERATIONS,
    FINISH_SHARE,
    GA_SHARE,
    GOOD_ENOUGH,
    JOINT_SPACE_CONFIG,
    JOINT_SPACE_SOURCES,
    MAX_SEEDED_POINTS,
    POLISH_ENOUGH,
    POLISH_SHARE,
    SEED_POPULATIONS,
    SHORTCUT_SHARE,
    SMOOTH_PREMIUM,
    STAGNATION,
)
from trajga_ros.planning.result import PlanResult

FloatArray = NDArray[np.float64]


class _Run:
    """The state one :func:`plan` call shares between its steps."""

    def __init__(self, problem: JointSpaceProblem, config: GAConfig, rng: np.random.Generator,
                 budget: Budget, should_stop: Callable[[], bool] | None,
                 on_generation: Callable[[int, float, bool, float], None] | None) -> None:
        self.problem, self.config, self.rng = problem, config, rng
        self.budget, self.should_stop, self.on_generation = budget, should_stop, on_generation
        self.deadline = budget.deadline
        self.ga: GAResult | None = None
        self.cancelled = False

    def stop(self) -> bool:
        if self.should_stop is not None and self.should_stop():
            self.cancelled = True
        return self.cancelled

    def certified(self, model: HermiteJointModel, path: FloatArray) -> bool:
        """Certify ``path`` ``(N, n)`` within the budget's limit (refused past it)."""
        return self.budget.certify(model.certify, path)

    def finish(self, model: HermiteJointModel, values: FloatArray, source: str,
               ga: GAResult | None) -> Found | None:
        """
        Return the dense Hermite path of ``values`` if certified, else its densified polyline.

        The polyline of ``m`` steps is what the GA certified; it is certified again as reported.
        """
        coarse = densify(model.sample(values[None, :])[0], self.problem.dense_factor)
        # Past the deadline only the GA's own (certified) polyline is tried, densified.
        late = not self.budget.searching() and source != 'straight_joint_motion'
        # The straight line's two readings are the same motion: one certificate.
        paths = (coarse,) if late else (model.dense(values),) \
            if source == 'straight_joint_motion' else (model.dense(values), coarse)
        for path in paths:
            if self.certified(model, path):
                return Found(path, float(self.problem.cost(path)), source,
                             model.interior(values), ga)
        return None

    def score_seeds(self, model: HermiteJointModel, seeds: FloatArray
                    ) -> tuple[FloatArray, FloatArray]:
        """
        Score seeds a population at a time (the rest count as infeasible, unscored).

        It stops at the deadline, or after a population holding a feasible seed whose ``T`` is
        within :data:`GOOD_ENOUGH` of the straight line's (no later seed can do much better).
        """
        cost = np.full(len(seeds), np.inf)
        violation = np.full(len(seeds), np.inf)
        size = self.config.population_size
        good_enough = model.lower_bound * GOOD_ENOUGH
        for first in range(0, len(seeds), size):
            if not self.budget.affords(self.budget.rate * size * model.problem.steps) or (
                    first and (not self.budget.searching()
                               or np.any((violation == 0) & (cost <= good_enough)))):
                break
            part = slice(first, first + size)
            began = self.budget.clock()
            cost[part], violation[part] = model.score(seeds[part])
            # A generation of the GA costs as much as a full population of seeds.
            self.budget.generation_done((self.budget.clock() - began) * size
                                        / len(seeds[part]))
        return cost, violation

    def evolve(self, model: HermiteJointModel, seeds: FloatArray, budget: float,
               source: str) -> Found | None:
        """GA from the best seeds within ``budget`` (s), then the polish of the best."""
        seeds = model.quantise(seeds, self.config.bits)
        cost, violation = self.score_seeds(model, seeds)
        order = rank_order(cost, violation)
        seeds, cost, violation = seeds[order], cost[order], violation[order]
        pool = [(float(c), s) for c, v, s in zip(cost, violation, seeds) if v == 0][:4]
        ga = None
        good_enough = model.lower_bound * GOOD_ENOUGH
        if not (pool and pool[0][0] <= good_enough) and budget > 0 and not self.stop() \
                and self.budget.another_generation():
            config = self.config.with_overrides(max_planning_time=budget,
                                                seed=int(self.rng.integers(2 ** 31)))
            barren, last, done = [0], [-1.0], [False]

            def progress(generation: int, best: float, feasible: bool, elapsed: float) -> None:
                barren[0] = 0 if feasible else generation
                done[0] = feasible and best <= good_enough
                now = self.budget.clock()
                if last[0] >= 0:  # the first generation is the seeds' (memoised, free)
                    self.budget.generation_done(now - last[0])
                last[0] = now
                if self.on_generation is not None:
                    self.on_generation(generation, best, feasible, elapsed)

            def stop() -> bool:
                # A feasible best within GOOD_ENOUGH of the straight line: no need for more.
                return self.stop() or barren[0] >= BARREN_GENERATIONS or done[0] \
                    or not self.budget.another_generation()

            ga = run_ga(model.score, model.lower, model.upper, config, self.rng,
                        should_stop=stop, on_generation=progress,
                        seeds=seeds[:config.population_size])
            if ga.stop_reason == 'cancelled' and not self.cancelled:
                ga.stop_reason = 'barren' if barren[0] >= BARREN_GENERATIONS \
                    else 'good_enough' if done[0] else 'time'
            self.ga = self.ga or ga
            feasible = ga.candidate_violations == 0
            pool += list(zip(ga.candidate_costs[feasible].tolist(), ga.candidates[feasible]))
        pool.sort(key=lambda entry: entry[0])
        if ga is None:  # no GA ran: the polished seed is what is reported
            source = {'ga': 'seed_polished', 'seeded_ga': 'rrt_connect_smoothed'}[source]
        for index, (cost_, values) in enumerate(pool[:3]):
            if index and not self.budget.searching():
                break
            if index == 0:
                now = self.budget.now()
                values, cost_ = polish(model, values, cost_,
                                       now + POLISH_SHARE * max(0.0, self.deadline - now),
                                       clock=self.budget.now, good_enough=POLISH_ENOUGH)
            found = self.finish(model, values, source, ga)
            if found is not None:
                return found
        return None

    def attempt(self, start: FloatArray, goal: FloatArray, margin: float,
                budget: float) -> Found | None:
        """Straight line, else seeds, GA and polish, for one goal configuration."""
        model = HermiteJointModel(self.problem, start, goal, self.problem.clearance + margin)
        straight = model.straight
        found = self.finish(model, straight, 'straight_joint_motion', None)
        if found is not None:
            return found
        seeds = initial_seeds(model, self.rng)[:SEED_POPULATIONS * self.config.population_size]
        return self.evolve(model, seeds, budget, 'ga')

    def fallback(self, start: FloatArray, goal: FloatArray, margin: float
                 ) -> tuple[Found | None, str]:
        """RRT-Connect, shortcut, then the smooth path through its waypoints (or itself)."""
        problem = self.problem
        clearance = problem.clearance + margin
        checker = EdgeChecker(problem.robot, problem.obstacles, clearance)
        box = HermiteJointModel(problem, start, goal, clearance).limits
        polyline, why = rrt_connect(checker, start, goal, box, problem.weights, self.rng,
                                    self.deadline, self.stop, clock=self.budget.now)
        if polyline is None:
            return None, why
        now = self.budget.now()
        good_enough = GOOD_ENOUGH * float(np.abs(goal - start) @ problem.weights)
        polyline = shortcut(checker, polyline, self.rng,
                            now + SHORTCUT_SHARE * max(0.0, self.deadline - now),
                            clock=self.budget.now, cost=problem.cost, good_enough=good_enough)
        now = self.budget.now()
        polyline = partial_shortcut(checker, polyline, self.rng,
                                    now + SHORTCUT_SHARE * max(0.0, self.deadline - now),
                                    problem.cost, good_enough, clock=self.budget.now)
        interior = spread_knots(polyline, MAX_SEEDED_POINTS)
        model = HermiteJointModel(problem, start, goal, clearance, len(interior))
        values = np.clip(interior.reshape(-1), model.lower, model.upper)
        remaining = max(0.0, self.deadline - self.budget.now())
        smooth = self.evolve(model, values[None, :], 0.5 * remaining, 'seeded_ga')
        pieces = [checker.pieces(a, b, REPORT_PIECE)[:-1]
                  for a, b in zip(polyline[:-1], polyline[1:])]
        path = np.concatenate(pieces + [polyline[-1:]])
        cost = float(problem.cost(path))
        if smooth is not None and smooth.cost <= SMOOTH_PREMIUM * cost:
            return smooth, ''
        if self.certified(model, path):
            return Found(path, cost, 'rrt_connect', polyline[1:-1], smooth and smooth.ga), ''
        if smooth is None and self.budget.refused:
            return None, 'time'
        return smooth, '' if smooth is not None else 'uncertified'


def plan(problem: JointSpaceProblem, config: GAConfig | str | None = None,
         should_stop: Callable[[], bool] | None = None,
         on_generation: Callable[[int, float, bool, float], None] | None = None,
         clock: Callable[[], float] | None = None) -> PlanResult:
    """
    Plan a certified, time-parameterised joint trajectory for a chain (module docstring).

    :param problem: the request.
    :param config: GA settings, a preset's name, or None for :data:`JOINT_SPACE_CONFIG` (1 s
        budget); its ``max_planning_time`` (s) bounds the whole plan, the timing excepted.
    :param should_stop: polled once per generation and per search step; True preempts.
    :param on_generation: progress callback of :func:`trajga_ros.ga.run_ga`.
    :param clock: monotonic clock (s) the budget is kept on (:mod:`.budget`); default
        :func:`time.perf_counter`.
    :return: the result; never raises for an infeasible or invalid request.
    """
    config = JOINT_SPACE_CONFIG if config is None else PRESETS[config] \
        if isinstance(config, str) else config
    seed = config.seed if config.seed is not None \
        else int(np.random.SeedSequence().generate_state(1)[0])
    config = config.with_overrides(seed=seed)
    n = problem.dof
    result = PlanResult(Outcome.SUCCEEDED, seed=seed, joint_path=np.zeros((0, n)),
                        ee_path=np.zeros((0, 3)), interior_points=np.zeros((0, n)))
    # The search stops early enough for the last dense certificates of the reported path.
    budget = Budget(config.max_planning_time, FINISH_SHARE, clock)
    deadline = budget.deadline
    run = _Run(problem, config, np.random.default_rng(seed), budget, should_stop,
               on_generation)
    try:
        ends = check_ends(problem, budget.deadline, budget.now)
    except (NotImplementedError, ValueError) as error:
        return finish(result, Outcome.INVALID_INPUT, str(error), budget)
    if ends.outcome is Outcome.GOAL_UNREACHABLE and not budget.searching():
        return finish(result, Outcome.TIMED_OUT, f'inverse kinematics was stopped by the '
                      f'deadline of max_planning_time {config.max_planning_time:g} s: '
                      f'{ends.reason}', budget)
    if ends.outcome is not Outcome.SUCCEEDED:
        return finish(result, ends.outcome, ends.reason, budget)
    if not budget.affords(0.0):  # the inverse kinematics took the whole budget
        return finish(result, Outcome.TIMED_OUT, f"the ends' checks (inverse kinematics) "
                      f'took the whole max_planning_time {config.max_planning_time:g} s', budget)
    start = problem.start
    margins = np.clip(0.5 * ends.spare, 0.0, problem.execution_margin)
    if np.max(np.abs(ends.goals[0] - start)) < 1e-12:
        return report(result, problem, Found(start[None, :].copy(), 0.0, 'trivial',
                                              np.zeros((0, n))), None, budget)
    best: Found | None = None
    for index, (goal, margin) in enumerate(zip(ends.goals, margins)):
        bound = float(np.abs(goal - start) @ problem.weights)
        if best is not None and bound >= best.cost:
            break
        remaining = deadline - budget.now()
        if remaining <= 0 or run.stop():
            break
        share = remaining * (GA_SHARE if best is None and index == 0 else 0.5)
        found = run.attempt(start, goal, margin, share)
        if found is not None and (best is None or found.cost < best.cost):
            best = found
    why = 'time' if not budget.searching() or budget.refused else ''
    if best is None and not run.cancelled and not why:
        best, why = run.fallback(start, ends.goals[0], margins[0])
    if best is not None:
        return report(result, problem, best, run.ga, budget)
    result.ga = run.ga
    generations = run.ga.generations if run.ga else 0
    if run.cancelled or why == 'cancelled':
        return finish(result, Outcome.PREEMPTED,
                       'preempted before a collision-free path was found', budget)
    if why == 'time':
        return finish(result, Outcome.TIMED_OUT,
                       f'no collision-free path within max_planning_time '
                       f'{config.max_planning_time:g} s ({generations} generations, then '
                       f'RRT-Connect)', budget)
    detail = {'nodes': 'RRT-Connect found none within its node budget',
              'uncertified': 'RRT-Connect found a path, but it could not be certified densely'}
    return finish(result, Outcome.NO_VALID_PATH,
                   f'no collision-free path found: the GA found none in {generations} '
                   f'generations; {detail.get(why, why)}', budget)
