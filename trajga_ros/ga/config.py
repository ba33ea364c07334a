"""
The settings of the genetic algorithm and the named presets.

Every setting is checked by :mod:`trajga_ros.core.validate`, so a bad value raises
:class:`~trajga_ros.core.validate.FieldError` naming the setting (``bits must be an integer in
1..30, got 0``), the message the scenario loader and the ROS parameters show too.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
import math

from trajga_ros.core import validate
from trajga_ros.core.hermite import PATH_SPACES

#: Selection operators (:mod:`trajga_ros.ga.operators`).
SELECTIONS = ('roulette', 'tournament')
#: Crossover operators (:mod:`trajga_ros.ga.operators`).
CROSSOVERS = ('single_point', 'uniform')


@dataclass(frozen=True)
class GAConfig:
    """
    Settings of the genetic algorithm; see :data:`PRESETS` for the named sets.

    :param population_size: individuals per generation (>= 2).
    :param bits: bits per gene ``L`` (1..30).
    :param crossover_rate: probability that a pair of parents is crossed (0..1).
    :param mutation_rate: probability that a bit is flipped (0..1).
    :param generations: evaluated generations, the initial one included (>= 1).
    :param selection: ``'roulette'`` (rank-weighted wheel) or ``'tournament'``.
    :param selection_pressure: for the roulette, ``s`` in the slot widths ``exp(-s i/(n-1))``
        (0..20; 0 gives every rank the same chance).
    :param tournament_size: for the tournament, candidates drawn per selection (>= 2).
    :param crossover: ``'single_point'`` (the paper) or ``'uniform'`` (a mask of fair coins).
    :param elitism: best individuals copied unchanged into the next generation (>= 0).
    :param gray_code: read genes as Gray code, so that neighbouring values differ by one bit.
    :param stagnation_generations: stop when the best feasible cost has not improved by more
        than :data:`trajga_ros.ga.engine.STAGNATION_TOLERANCE` for this many generations
        (0: never).
    :param max_planning_time: wall-time budget (s) for the whole run, checked every generation.
    :param seed: seed of the random generator (None: fresh entropy).
    :param path_space: how the planner turns a chromosome's points into a path (the genetic
        coding's phenotype, read by the planner, not by the engine): the Hermite cubic in
        ``'cartesian'`` coordinates (the paper) or ``'polar'`` ones (see
        :func:`trajga_ros.core.hermite.sample_path`). It is tuned with the GA, in the presets.
    :param memetic: how the planner runs the GA (read by the planner, not by the engine):
        True makes it a memetic search (:mod:`trajga_ros.planning.attempt`,
        :mod:`trajga_ros.planning.memetic`): a free straight joint motion is reported after one
        generation, the first population is seeded with detours of the straight joint motion,
        the coarse joint-space grid runs up front only where the smooth model is weak (else as
        a restart when the GA finds nothing), and the best few candidates are polished by a
        local search (:func:`trajga_ros.planning.refine.polish`). False: the GA seeded with the
        straight joint motion and the grid's path, its best polished by a compass search.
    """

    population_size: int = 120
    bits: int = 12
    crossover_rate: float = 0.3
    mutation_rate: float = 0.005
    generations: int = 500
    selection: str = 'roulette'
    selection_pressure: float = 4.0
    tournament_size: int = 2
    crossover: str = 'single_point'
    elitism: int = 0
    gray_code: bool = False
    stagnation_generations: int = 0
    max_planning_time: float = math.inf
    seed: int | None = None
    path_space: str = 'cartesian'
    memetic: bool = False

    def __post_init__(self) -> None:
        population = validate.integer(self.population_size, 'population_size', low=2)
        checked = {
            'population_size': population,
            'bits': validate.integer(self.bits, 'bits', low=1, high=30),
            'crossover_rate': validate.probability(self.crossover_rate, 'crossover_rate'),
            'mutation_rate': validate.probability(self.mutation_rate, 'mutation_rate'),
            'generations': validate.integer(self.generations, 'generations', low=1),
            'selection': validate.choice(self.selection, 'selection', SELECTIONS),
            'selection_pressure': validate.number(self.selection_pressure,
                                                  'selection_pressure', low=0.0, high=20.0),
            'tournament_size': validate.integer(self.tournament_size, 'tournament_size', low=2),
            'crossover': validate.choice(self.crossover, 'crossover', CROSSOVERS),
            'elitism': validate.integer(self.elitism, 'elitism', low=0, high=population - 1),
            'gray_code': validate.boolean(self.gray_code, 'gray_code'),
            'stagnation_generations': validate.integer(self.stagnation_generations,
                                                       'stagnation_generations', low=0),
            'max_planning_time': validate.number(self.max_planning_time, 'max_planning_time',
                                                 low=0.0, open_low=True, allow_inf=True),
            'seed': validate.integer(self.seed, 'seed', low=0, allow_none=True),
            'path_space': validate.choice(self.path_space, 'path_space', PATH_SPACES),
            'memetic': validate.boolean(self.memetic, 'memetic'),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def with_overrides(self, **overrides: object) -> 'GAConfig':
        """
        Return a copy with some settings changed.

        :raises ValueError: for an unknown name.
        :raises trajga_ros.core.validate.FieldError: for a bad value.
        """
        known = {f.name for f in fields(self)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ValueError(f'unknown GA setting(s): {", ".join(unknown)}; '
                             f'known: {", ".join(sorted(known))}')
        return replace(self, **overrides)


#: ``paper``: the settings of Tian & Collins (2004), section 5. ``default``: our tuned memetic
#: search (see the README's benchmark): a small GA (tournament selection, elitism, Gray code,
#: uniform crossover, a per-chromosome mutation rate near one bit, early stop on stagnation, a
#: time budget, paths written in polar coordinates about the base) as the global search,
#: seeded with detours of the straight joint motion, its best few polished locally.
PRESETS: dict[str, GAConfig] = {
    'paper': GAConfig(max_planning_time=60.0),
    'default': GAConfig(
        population_size=24, bits=12, crossover_rate=0.9, mutation_rate=0.03,
        generations=30, selection='tournament', tournament_size=2, crossover='uniform',
        elitism=2, gray_code=True, stagnation_generations=6, max_planning_time=5.0,
        path_space='polar', memetic=True),
}
