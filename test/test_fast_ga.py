"""
The compiled GA loop against the numpy engine.

The loop is trajga_ros.fast.ga_kernel and ga_loop, driven by trajga_ros.ga.compiled.

It draws another random stream, so runs are not compared bit for bit: its operators are held
against the reference's with the same random numbers (or, where the draws differ in kind, the
same selection frequencies), its runs against the model's own scores, and its outcomes on the
paper's cases against the reference's over the same seeds.
"""

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from support.kernels import COMPILED
from trajga_ros import fast
from trajga_ros.ga import compiled, operators, PRESETS
from trajga_ros.ga.coding import decode
from trajga_ros.ga.engine import _HallOfFame, run_ga, run_ga_reference

from benchmarks.speedup import paper_case

pytestmark = COMPILED
if not fast.disabled():
    from trajga_ros.fast import ga_kernel as op
    from trajga_ros.fast import ga_loop


def _case(name, preset='paper'):
    return paper_case(name, preset)[1:]


def test_roulette_picks_the_reference_slots_for_the_same_spins():
    weights = operators.rank_weights(120, 4.0)
    expected = operators.roulette_select(np.random.default_rng(5), weights, 5000)
    cumulative = np.cumsum(weights)
    spins = np.random.default_rng(5).random(5000) * cumulative[-1]
    assert_array_equal([op.pick_roulette(cumulative, s) for s in spins], expected)
    assert op.pick_roulette(cumulative, cumulative[-1]) == 119
    guide = op.roulette_guide(cumulative, 480)
    edges = np.concatenate([cumulative, np.nextafter(cumulative, 0), [0.0]])
    for spin in np.concatenate([spins, edges]):
        assert op.pick_guided(cumulative, guide, spin) == op.pick_roulette(cumulative, spin)


def test_single_point_crossover_matches_the_reference_for_the_same_cuts():
    rng = np.random.default_rng(2)
    parents = rng.integers(0, 2, (40, 48), dtype=np.uint8)
    expected = operators.single_point_crossover(np.random.default_rng(9), parents, 1.0)
    draws = np.random.default_rng(9)
    draws.random(20)
    cuts = draws.integers(1, 48, size=20)
    children = parents.copy()
    for p, cut in enumerate(cuts):
        op.cross_single_point(children[2 * p], children[2 * p + 1], cut)
    assert_array_equal(children, expected)


@pytest.mark.parametrize('gray', [False, True])
def test_decoding_matches_the_reference(gray):
    rng = np.random.default_rng(1)
    lower, upper = np.array([-2.0, 0.5, 0.0, -1.0]), np.array([2.0, 1.5, 3.0, 1.0])
    bits = rng.integers(0, 2, (50, 48), dtype=np.uint8)
    scale = (upper - lower) / 4095.0
    out = np.empty(4)
    for row, expected in zip(bits, decode(bits, 12, lower, upper, gray)):
        op.decode_row(row, 12, gray, lower, scale, out)
        assert_array_equal(out, expected)


def test_rank_order_matches_the_reference_with_ties_and_nan():
    rng = np.random.default_rng(3)
    for _ in range(20):
        cost = rng.choice([0.5, 1.0, 2.0, np.nan], 120) + rng.choice([0.0, 0.1], 120)
        violation = rng.choice([0.0, 0.0, 1.0, 3.0], 120)
        order = np.empty(120, dtype=np.int64)
        op.rank_order(cost, violation, order)
        assert_array_equal(order, operators.rank_order(cost, violation))


def test_hall_of_fame_matches_the_reference():
    rng = np.random.default_rng(4)
    reference = _HallOfFame(8)
    bits, words = np.zeros((8, 12), dtype=np.uint8), np.zeros((8, 1), dtype=np.uint64)
    scores, counters = np.zeros((8, 2)), np.zeros(5, dtype=np.int64)
    for _ in range(30):
        population = rng.integers(0, 2, (30, 12), dtype=np.uint8)
        cost = rng.choice([1.0, 2.0, 3.0], 30)
        violation = rng.choice([0.0, 1.0], 30)
        order = operators.rank_order(cost, violation)
        packed = np.zeros((30, 1), dtype=np.uint64)
        for i in range(30):
            ga_loop.pack(population[i], packed[i])
        reference.offer(population, cost, violation, order)
        ga_loop.offer(population, packed, np.arange(30), cost, violation, order, bits, words,
                      scores, counters)
        ranked = reference.ranked()
        assert counters[op.FAME_COUNT] == len(ranked)
        assert_array_equal(bits[:len(ranked)], [entry[2] for entry in ranked])
        assert_array_equal(scores[:len(ranked)], [entry[:2] for entry in ranked])


@pytest.mark.parametrize('selection', ['roulette', 'tournament'])
def test_selection_frequencies_match_the_reference(selection):
    """Over many generations, each rank is picked as often as the reference picks it."""
    n, trials = 40, 400
    config = PRESETS['paper'].with_overrides(population_size=n, selection=selection,
                                             crossover_rate=0.0, mutation_rate=0.0)
    order = np.random.default_rng(0).permutation(n)
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    weights = operators.rank_weights(n, config.selection_pressure)
    rng = np.random.default_rng(1)
    expected = np.zeros(n)
    compiled_counts = np.zeros(n)
    state = op.seed_state(7)
    run = compiled._Run(np.zeros((n, 16), dtype=np.uint8), config, np.zeros(2), np.ones(2),
                        8, 0)
    for _ in range(trials):
        picked = order[operators.roulette_select(rng, weights, n)] if selection == 'roulette' \
            else operators.tournament_select(rng, rank, n, 2)
        expected += np.bincount(rank[picked], minlength=n)
        # Every individual's bits say who it is: its index, in binary.
        population = ((np.arange(n)[:, None] >> np.arange(16)) & 1).astype(np.uint8)
        ga_loop.breed(state, population, run.children, order, run.cumulative,
                      op.roulette_guide(run.cumulative, 4 * n), run.ga_int,
                      run.ga_float, np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))
        who = population.astype(np.int64) @ (1 << np.arange(16))
        compiled_counts += np.bincount(rank[who], minlength=n)
    bands = np.add.reduceat(np.stack([expected, compiled_counts]), range(0, n, 5), axis=1)
    assert_allclose(bands[1], bands[0], rtol=0.12)


@pytest.mark.parametrize('rate', [0.005, 0.03, 0.4])
def test_mutation_flips_bits_independently_at_the_rate(rate):
    state = op.seed_state(3)
    flips = np.zeros((120, 48))
    for _ in range(200):
        population = np.zeros((120, 48), dtype=np.uint8)
        touched = np.zeros(120, dtype=np.int64)
        op.mutate(state, population, rate, touched)
        flips += population
        # Exactly the chromosomes with a flipped bit are marked changed.
        assert_array_equal(touched == -1, population.any(axis=1))
    expected = 200 * 120 * 48 * rate
    assert abs(flips.sum() - expected) < 5 * np.sqrt(expected)
    # No position is favoured: every column of bits flips about as often.
    columns = flips.sum(axis=0)
    assert columns.max() - columns.min() < 12 * np.sqrt(columns.mean()) + 5


def _compiled(model, lower, upper, config, **options):
    """Run the GA compiled: the model's kernel description given explicitly."""
    return run_ga(model.evaluate, lower, upper, config, kernel=model.kernel_spec(), **options)


def test_the_kernel_given_runs_compiled_and_none_the_reference():
    model, lower, upper, config = _case('paper_one_obstacle_pos')
    config = config.with_overrides(generations=20)
    assert _compiled(model, lower, upper, config).compiled
    # The same evaluator without a kernel: the numpy engine, whatever the function is called.
    assert not run_ga(model.evaluate, lower, upper, config).compiled


def test_the_loop_refuses_arrays_it_was_not_compiled_for():
    from trajga_ros.fast.ga_state import LoopState
    from trajga_ros.fast.interface import KernelArgumentError, ScoreSpec

    model, *_ = _case('paper_one_obstacle_pos')
    spec = model.kernel_spec()
    with pytest.raises(KernelArgumentError, match='ispec'):
        ScoreSpec.checked(*spec[:3], spec.ispec.astype(np.int32), *spec[4:],
                          len(spec.fspec), len(spec.ispec))
    with pytest.raises(KernelArgumentError, match='radii'):
        ScoreSpec.checked(*spec[:5], spec.radii[::2].copy() if len(spec.radii) > 1
                          else np.zeros(3), len(spec.fspec), len(spec.ispec))
    with pytest.raises(KernelArgumentError, match='C-contiguous'):
        ScoreSpec.checked(np.asfortranarray(np.zeros((5, 4))), np.zeros((5, 2)), *spec[2:],
                          len(spec.fspec), len(spec.ispec))
    with pytest.raises(TypeError, match='population'):
        LoopState(*([None] * 21))


def test_equal_seeds_give_identical_runs_and_the_scores_are_the_models():
    model, lower, upper, config = _case('paper_four_obstacles')
    first = _compiled(model, lower, upper, config.with_overrides(seed=4))
    second = _compiled(model, lower, upper, config.with_overrides(seed=4))
    other = _compiled(model, lower, upper, config.with_overrides(seed=5))
    assert_array_equal(first.candidates, second.candidates)
    assert first.best_history == second.best_history
    assert other.best_history != first.best_history
    assert first.generations == 500 and first.evaluations == 500 * 120
    assert 0 < first.unique_evaluations < first.evaluations
    cost, violation = model.evaluate(first.candidates)
    assert_array_equal(violation, first.candidate_violations)
    assert_allclose(cost, first.candidate_costs, rtol=1e-12)
    history = np.array(first.best_history)
    assert np.all(np.diff(history[np.isfinite(history)]) <= 0)
    assert history[-1] == first.best_cost and first.feasible


def test_the_cache_grows_and_empties_without_changing_scores(monkeypatch):
    model, lower, upper, config = _case('paper_four_obstacles')
    config = config.with_overrides(mutation_rate=0.05, generations=120, seed=2)
    grown = _compiled(model, lower, upper, config)
    monkeypatch.setattr(compiled, 'MAX_ENTRIES', 500)
    emptied = _compiled(model, lower, upper, config)
    # The same run: the cache only saves work, and when emptied it scores chromosomes again.
    assert grown.best_history == emptied.best_history
    assert grown.unique_evaluations > 8192 // 2
    assert emptied.unique_evaluations > grown.unique_evaluations
    cost, violation = model.evaluate(emptied.candidates)
    assert_array_equal(violation, emptied.candidate_violations)


def test_callbacks_stops_and_snapshots():
    model, lower, upper, config = _case('paper_one_obstacle_neg')
    calls = []
    result = _compiled(model, lower, upper, config, snapshot_generations=(5, 100, 500),
                    on_generation=lambda *args: calls.append(args))
    assert [c[0] for c in calls] == list(range(1, 501))
    assert [c[1] for c in calls] == result.best_history
    assert all(c[2] == np.isfinite(c[1]) for c in calls)
    assert np.all(np.diff([c[3] for c in calls]) >= 0)
    assert sorted(result.snapshots) == [5, 100, 500]
    assert_array_equal(result.snapshots[500], result.best)
    snapshot_costs = model.evaluate(np.stack([result.snapshots[g] for g in (5, 100, 500)]))[0]
    assert snapshot_costs[0] >= snapshot_costs[1] >= snapshot_costs[2]
    polls = []
    cancelled = _compiled(model, lower, upper, config,
                       should_stop=lambda: polls.append(1) or len(polls) >= 3)
    assert cancelled.stop_reason == 'cancelled' and cancelled.generations < 500
    timed = _compiled(model, lower, upper, config.with_overrides(max_planning_time=1e-4))
    assert timed.stop_reason == 'time' and timed.generations < 500
    default = _case('paper_one_obstacle_neg', 'default')
    stagnated = _compiled(default[0], *default[1:3],
                       default[3].with_overrides(generations=1000))
    assert stagnated.compiled and stagnated.stop_reason == 'stagnation'


@pytest.mark.parametrize('name', ['paper_one_obstacle_pos', 'paper_four_obstacles'])
@pytest.mark.parametrize('preset', ['paper', 'default'])
def test_outcomes_match_the_reference_over_seeds(name, preset):
    """The same algorithm: over 8 seeds, the same success and about the same costs."""
    model, lower, upper, config = _case(name, preset)
    runs = {}
    for label, engine in (('compiled', _compiled), ('reference', run_ga_reference)):
        evaluator = model if label == 'compiled' else model.evaluate
        runs[label] = [engine(evaluator, lower, upper, config.with_overrides(seed=s))
                       for s in range(8)]
    assert all(r.compiled for r in runs['compiled'])
    assert not any(r.compiled for r in runs['reference'])
    for label in runs:
        assert all(r.feasible for r in runs[label]), label
    costs = {label: np.median([r.best_cost for r in runs[label]]) for label in runs}
    assert abs(costs['compiled'] - costs['reference']) <= 0.04 * costs['reference']
    unique = {label: np.mean([r.unique_evaluations for r in runs[label]]) for label in runs}
    assert abs(unique['compiled'] - unique['reference']) <= 0.25 * unique['reference']
    generations = {label: np.mean([r.generations for r in runs[label]]) for label in runs}
    assert abs(generations['compiled'] - generations['reference']) \
        <= 0.25 * generations['reference']


def test_a_long_run_keeps_every_generation():
    """The history grows past its first allocation (1024 generations)."""
    model, lower, upper, config = _case('paper_near_start')
    config = config.with_overrides(population_size=20, generations=1500, seed=1)
    calls = []
    result = _compiled(model, lower, upper, config,
                    on_generation=lambda *args: calls.append(args[0]))
    assert result.generations == 1500 == len(result.best_history) == len(calls)
    assert calls == list(range(1, 1501))
    assert np.all(np.isfinite(result.feasible_history))
