"""
The joint-space planner's settings for chains: its GA, its shares of the budget, its thresholds.

The figures in the comments were measured on the shared Panda problems (docs/arms.md).
"""

from __future__ import annotations

from trajga_ros.ga import GAConfig

#: Generations without a better best that stop the chains' GA (on the Panda it rarely improves
#: on its best seed after two, the polish does; a generation costs 15-25 ms).
STAGNATION = 2
#: The GA settings for chains: a small memetic GA, 1 s budget.
JOINT_SPACE_CONFIG = GAConfig(
    population_size=16, bits=12, crossover_rate=0.9, mutation_rate=0.01, generations=40,
    selection='tournament', tournament_size=2, crossover='uniform', elitism=2, gray_code=True,
    stagnation_generations=STAGNATION, max_planning_time=1.0, memetic=True)
#: Share of the budget kept for the final dense certificate and the report.
FINISH_SHARE = 0.15
#: Share of the remaining budget the GA of the first goal gets before the fallback search.
GA_SHARE = 0.4
#: A seed whose ``T`` is within this factor of the straight line's is polished without a GA.
GOOD_ENOUGH = 1.005
#: The polish stops once ``T`` is within this factor of the straight line's.
POLISH_ENOUGH = 1.002
#: Share of the search time left that the polish may take.
POLISH_SHARE = 0.5
#: The GA gives way to the fallback search after this many generations without a feasible path.
#: The first generation is the seeds' (scored already, free): with 1 the GA goes on only from a
#: feasible seed. On the Panda a generation costs 0.1-0.3 s of certificates, while RRT-Connect
#: finds most paths in 0.1-0.5 s.
BARREN_GENERATIONS = 1
#: Seeds scored before the GA, in populations (the most promising first).
SEED_POPULATIONS = 2
#: Share of the time left after RRT-Connect that its shortcuts may take.
SHORTCUT_SHARE = 0.3
#: Most interior points of a Hermite path seeded from the fallback's polyline.
MAX_SEEDED_POINTS = 8
#: The smooth path seeded from the fallback's polyline is reported unless its ``T`` exceeds the
#: polyline's by more than this factor.
SMOOTH_PREMIUM = 1.5
#: What produced a chain's reported path (``PlanResult.path_source``).
JOINT_SPACE_SOURCES = ('trivial', 'straight_joint_motion', 'seed_polished', 'ga',
                       'rrt_connect', 'rrt_connect_smoothed', 'seeded_ga')
