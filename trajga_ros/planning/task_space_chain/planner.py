"""
The paper's task-space planner for planar chains: a GA over the tip's path and the redundancy.

:func:`plan` takes the joint-space planner's request and signature
(:func:`trajga_ros.planning.joint_space.plan`) and returns the same outcomes. Steps:

1. the robot is read as a planar chain (:class:`~.geometry.PlanarChain`; INVALID_INPUT when it is
   not one, or for a goal with an orientation), the ends are judged (limits, clearance, a
   position goal out of the chain's reach), and the pairs of joints the inverse kinematics may
   solve are listed with their branches (:mod:`~.ends`: a path keeps its pair's branch, so a
   pair on whose branch a joint goal differs from the start is left out; NO_VALID_PATH when
   none is left, where the joint-space form is not so bound);
2. for the first :data:`MAX_PAIRS` pairs a population of the seeds of :mod:`~.search` is
   scored, and the pairs are taken best seed first; for each, until one gives a path: the
   rest of its seeds are scored, and the GA (:func:`trajga_ros.ga.run_ga`) runs from the best
   of them over the genes of :class:`~.model.TaskSpaceModel` until a share :data:`GA_SHARE` of
   the search time left, or until :data:`BARREN_GENERATIONS` generations found nothing
   feasible (then the next pair; round after round, each GA from a fresh random stream, until
   the deadline);
3. its best certified candidates (and the seeds') are polished by the compass search, and the
   first whose dense path (``m * dense_factor`` steps, the same inverse kinematics) is within
   the joint limits and certified by ``robot.certify`` with the clearance and the execution
   margin is reported; else its ``m``-step joint polyline, densified (the motion the GA
   certified), certified again.

Every reported ``joint_path`` is certified, read as straight segments in joint space. The search
ends at ``1 -`` :data:`FINISH_SHARE` of ``max_planning_time``; a certificate that starts later
than the budget is not run (TIMED_OUT then). ``path_source`` is ``'task_space_ga'`` when the GA
ran, ``'task_space_seed_polished'`` when the seeds held a path within 0.5 % of the straight
joint line's ``T`` and no GA ran, ``'trivial'`` when the start is the goal.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.ga import GAConfig, GAResult, PRESETS, rank_order, run_ga
from trajga_ros.planning.joint_space.problem import JointSpaceProblem
from trajga_ros.planning.result import PlanResult, success_note
from trajga_ros.planning.task_space_chain.ends import check_ends, Ends
from trajga_ros.planning.task_space_chain.model import TaskSpaceModel
from trajga_ros.planning.task_space_chain.search import initial_seeds, polish

FloatArray = NDArray[np.float64]

#: The GA settings of the task-space form: a small memetic GA, 2 s budget.
TASK_SPACE_CONFIG = GAConfig(
    population_size=24, bits=12, crossover_rate=0.9, mutation_rate=0.02, generations=400,
    selection='tournament', tournament_size=2, crossover='uniform', elitism=2, gray_code=True,
    stagnation_generations=8, max_planning_time=2.0, memetic=True)
#: Share of the budget kept for the final certificate and the report.
FINISH_SHARE = 0.1
#: Share of the search time the GA may take (the polish gets the rest).
GA_SHARE = 0.6
#: A seed whose ``T`` is within this factor of the straight joint line's is polished, no GA.
GOOD_ENOUGH = 1.005
#: Seeds scored before the GA, in populations.
SEED_POPULATIONS = 3
#: A GA that found nothing feasible in this many generations gives way to the next pair.
BARREN_GENERATIONS = 150
#: Search the absolute-angle redundancy first when it is on the start's branch.
ABSOLUTE_FIRST = True
#: Most pairs of joints (solved in closed form) tried, those with the ends farthest from
#: stretched or folded first.
MAX_PAIRS = 4
#: What produced a task-space path (``PlanResult.path_source``).
TASK_SPACE_SOURCES = ('trivial', 'task_space_ga', 'task_space_seed_polished')
#: The note of a success, by the path's source.
NOTES = {'task_space_ga': "the GA over the tip's Hermite path and the redundant link angles",
         'task_space_seed_polished': "a seed within 0.5 % of the straight joint line's T, "
                                     'polished (no GA ran)'}


def _densify(path: FloatArray, factor: int) -> FloatArray:
    """Split every segment of a joint polyline ``(N, n)`` into ``factor`` (the same motion)."""
    if factor <= 1 or len(path) < 2:
        return path.copy()
    s = np.arange(factor) / factor
    pieces = path[:-1, None, :] + s[None, :, None] * np.diff(path, axis=0)[:, None, :]
    return np.concatenate([pieces.reshape(-1, path.shape[1]), path[-1:]])


class _Run:
    """What one :func:`plan` call shares between its steps."""

    def __init__(self, problem: JointSpaceProblem, config: GAConfig, clock: Callable[[], float],
                 should_stop: Callable[[], bool] | None,
                 on_generation: Callable[[int, float, bool, float], None] | None) -> None:
        self.problem, self.config, self.clock = problem, config, clock
        self.should_stop, self.on_generation = should_stop, on_generation
        self.started = clock()
        budget = config.max_planning_time
        self.deadline = self.started + budget * (1.0 - FINISH_SHARE)
        self.limit = self.started + budget
        self.rng = np.random.default_rng(config.seed)
        self.cancelled = self.refused = False
        self.ga: GAResult | None = None
        #: The GA of the last search, None when it ran none.
        self.ran: GAResult | None = None

    def stop(self) -> bool:
        if self.should_stop is not None and self.should_stop():
            self.cancelled = True
        return self.cancelled

    def certified(self, model: TaskSpaceModel, path: FloatArray) -> bool:
        """Certify a joint path ``(N, n)`` unless the budget's limit has passed."""
        if self.clock() > self.limit:
            self.refused = True
            return False
        return bool(np.all(model.certify(path[None, :, :])))

    def seeds(self, model: TaskSpaceModel) -> FloatArray:
        """Build the model's seeds ``(s, genes)`` on the GA's grid, most promising first."""
        seeds = model.quantise(initial_seeds(model, self.rng), self.config.bits)
        return seeds[:SEED_POPULATIONS * self.config.population_size]

    def score_seeds(self, model: TaskSpaceModel, seeds: FloatArray, populations: int = 0
                    ) -> tuple[FloatArray, FloatArray]:
        """
        Score seeds a population at a time until the deadline or a good enough one.

        :param populations: at most this many populations (0: all); the rest count as
            infeasible, unscored.
        """
        cost = np.full(len(seeds), np.inf)
        violation = np.full(len(seeds), np.inf)
        size = self.config.population_size
        good = model.lower_bound * GOOD_ENOUGH
        for first in range(0, len(seeds) if not populations else populations * size, size):
            if first and (self.clock() > self.deadline
                          or np.any((violation == 0) & (cost <= good))):
                break
            part = slice(first, first + size)
            cost[part], violation[part] = model.score(seeds[part])
        return cost, violation

    def search(self, model: TaskSpaceModel, seeds: FloatArray
               ) -> tuple[FloatArray, float, str, FloatArray] | None:
        """Seeds, GA, polish: the certified (dense or densified) best path, T, source, genes."""
        self.ran = None
        if self.stop():
            return None
        cost, violation = self.score_seeds(model, seeds)
        order = rank_order(cost, violation)
        seeds, cost, violation = seeds[order], cost[order], violation[order]
        pool = [(float(c), s) for c, v, s in zip(cost, violation, seeds) if v == 0][:4]
        source = 'task_space_seed_polished'
        if not (pool and pool[0][0] <= model.lower_bound * GOOD_ENOUGH) and not self.stop():
            budget = GA_SHARE * max(0.0, self.deadline - self.clock())
            config = self.config.with_overrides(max_planning_time=max(budget, 1e-3),
                                                seed=int(self.rng.integers(2 ** 31)))
            barren = [0]

            def progress(generation: int, best: float, feasible: bool, elapsed: float) -> None:
                barren[0] = 0 if feasible else generation
                if self.on_generation is not None:
                    self.on_generation(generation, best, feasible, elapsed)

            self.ga = run_ga(model.score, model.lower, model.upper, config, self.rng,
                             should_stop=lambda: self.stop() or self.clock() > self.deadline
                             or barren[0] >= BARREN_GENERATIONS,
                             on_generation=progress, seeds=seeds[:config.population_size])
            self.ran = self.ga
            feasible = self.ga.candidate_violations == 0
            pool += list(zip(self.ga.candidate_costs[feasible].tolist(),
                             self.ga.candidates[feasible]))
            source = 'task_space_ga'
        pool.sort(key=lambda entry: entry[0])
        for index, (best, values) in enumerate(pool[:3]):
            if index and self.clock() > self.deadline:
                break
            if index == 0:
                values, best = polish(model, values, best, self.deadline, clock=self.clock)
            coarse = model.joint_paths(values[None, :])[0][0]
            for path in (model.dense(values), _densify(coarse, self.problem.dense_factor)):
                # The dense samples between the GA's may leave the joint limits.
                if np.all(self.problem.robot.within_limits(path)) \
                        and self.certified(model, path):
                    return path, float(self.problem.cost(path)), source, values
        return None

    def finish(self, result: PlanResult, outcome: Outcome, reason: str) -> PlanResult:
        result.outcome, result.reason = outcome, reason
        result.ga = self.ga
        result.plan_time_s = self.clock() - self.started
        return result

    def report(self, result: PlanResult, path: FloatArray, source: str,
               interior: FloatArray) -> PlanResult:
        problem = self.problem
        result.outcome, result.reason, result.path_source = Outcome.SUCCEEDED, '', source
        result.joint_path = path
        result.ee_path = np.asarray(problem.robot.tip_position(path), dtype=float)
        result.cost = float(problem.cost(path)) if len(path) > 1 else 0.0
        result.interior_points = interior
        result.ga = self.ga
        result.plan_time_s = self.clock() - self.started
        began = self.clock()
        result.trajectory = time_parameterise(path, problem.max_velocity,
                                              problem.max_acceleration)
        result.timing_time_s = self.clock() - began
        result.note = success_note(NOTES.get(source, ''), self.ga)
        return result


def plan(problem: JointSpaceProblem, config: GAConfig | str | None = None,
         should_stop: Callable[[], bool] | None = None,
         on_generation: Callable[[int, float, bool, float], None] | None = None,
         clock: Callable[[], float] | None = None) -> PlanResult:
    """
    Plan a certified, time-parameterised joint trajectory of a planar chain in task space.

    :param problem: the request (as for the joint-space planner).
    :param config: GA settings, a preset's name, or None for :data:`TASK_SPACE_CONFIG` (2 s);
        its ``max_planning_time`` (s) bounds the plan, the timing excepted.
    :param should_stop: polled once per generation; True preempts.
    :param on_generation: progress callback of :func:`trajga_ros.ga.run_ga`.
    :param clock: monotonic clock (s); default :func:`time.perf_counter`.
    :return: the result (module docstring); never raises for an infeasible or invalid request.
    """
    config = TASK_SPACE_CONFIG if config is None else PRESETS[config] \
        if isinstance(config, str) else config
    seed = config.seed if config.seed is not None \
        else int(np.random.SeedSequence().generate_state(1)[0])
    config = config.with_overrides(seed=seed)
    n = problem.dof
    result = PlanResult(Outcome.SUCCEEDED, seed=seed, joint_path=np.zeros((0, n)),
                        ee_path=np.zeros((0, 3)), interior_points=np.zeros((0, n)))
    run = _Run(problem, config, time.perf_counter if clock is None else clock, should_stop,
               on_generation)
    ends: Ends = check_ends(problem)
    if ends.outcome is not Outcome.SUCCEEDED:
        return run.finish(result, ends.outcome, ends.reason)
    start = problem.start
    if ends.goal.shape == start.shape and np.max(np.abs(ends.goal - start)) < 1e-12:
        return run.report(result, start[None, :].copy(), 'trivial', np.zeros((0, n)))
    margin = float(np.clip(0.5 * ends.spare, 0.0, problem.execution_margin))
    models = [TaskSpaceModel(problem, ends.chain, start, ends.goal, pair, branch,
                             problem.clearance + margin, absolute=absolute)
              for pair, branch, absolute in ends.pairs[:MAX_PAIRS]]
    seeds = [run.seeds(model) for model in models]
    # Each pair's first population of seeds decides the order the pairs are searched in.
    firsts = [run.score_seeds(model, values, populations=1)
              for model, values in zip(models, seeds)]
    keys = [(float(np.min(v)), float(np.min(np.where(v == 0, c, np.inf)))) for c, v in firsts]
    tried: list[TaskSpaceModel] = []
    order = sorted(range(len(models)), key=lambda i: keys[i])
    # Round after round over the pairs (a barren GA gives way), each GA from a fresh stream.
    while not tried or (run.clock() <= run.deadline and not run.cancelled):
        index = order[len(tried) % len(order)]
        model = models[index]
        tried.append(model)
        found = run.search(model, seeds[index])
        if found is not None:
            path, _, source, values = found
            return run.report(result, path, source, model.interior(values))
        if run.ran is None or run.ran.generations >= run.config.generations:
            break  # no GA ran (seeds only), or a full run found nothing: no round again
    if run.cancelled:
        return run.finish(result, Outcome.PREEMPTED,
                          'preempted before a collision-free path was found')
    generations = run.ga.generations if run.ga else 0
    if run.refused or run.clock() > run.deadline:
        return run.finish(result, Outcome.TIMED_OUT,
                          f'no collision-free path within max_planning_time '
                          f'{config.max_planning_time:g} s (task space, {generations} '
                          f'generations)')
    names = ', '.join(dict.fromkeys(f'{m.pair[0] + 1}-{m.pair[1] + 1}'
                                    + (' (absolute)' if m.absolute else '') for m in tried))
    return run.finish(result, Outcome.NO_VALID_PATH,
                      f'no collision-free path found in task space: the GA found none '
                      f'({generations} generations in the last search) with joints {names} '
                      f'solved in closed form')
