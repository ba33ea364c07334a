"""The binary-coded GA engine: decoding (eq. 5), operators and runs, seeded."""

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from trajga_ros.ga import GAConfig, PRESETS, run_ga
from trajga_ros.ga.coding import decode, gene_integers, gray_to_binary
from trajga_ros.ga.operators import (
    bit_flip_mutation,
    rank_order,
    rank_weights,
    roulette_select,
    single_point_crossover,
    tournament_select,
    uniform_crossover,
)


@pytest.mark.parametrize('bits', [1, 12, 30])
@pytest.mark.parametrize('gray', [False, True])
def test_decoding_maps_the_extremes_to_min_and_max(bits, gray):
    lower, upper = np.array([-2.0, 0.5]), np.array([2.0, 1.5])
    zeros = np.zeros((1, 2 * bits), dtype=np.uint8)
    # All ones is 2^L - 1 in plain binary; in Gray code that value is 1 followed by zeros.
    top = np.ones(bits, dtype=np.uint8)
    if gray:
        top = np.zeros(bits, dtype=np.uint8)
        top[0] = 1
    ones = np.tile(top, 2)[None, :]
    assert_allclose(decode(zeros, bits, lower, upper, gray), [lower])
    assert_allclose(decode(ones, bits, lower, upper, gray), [upper])


def test_decoding_by_hand():
    bits = np.array([[0, 1, 1, 1, 0, 0]], dtype=np.uint8)          # genes 011 = 3, 100 = 4
    assert_array_equal(gene_integers(bits, 3), [[3, 4]])
    assert_allclose(decode(bits, 3, [0.0, 0.0], [7.0, 14.0]), [[3.0, 8.0]])


def test_gray_code_neighbours_differ_by_one_bit():
    values = np.arange(16)
    gray = values ^ (values >> 1)
    bits = ((gray[:, None] >> np.arange(3, -1, -1)) & 1).astype(np.uint8)
    assert_array_equal(gene_integers(bits, 4, gray_code=True)[:, 0], values)
    assert np.all(np.sum(bits[1:] != bits[:-1], axis=1) == 1)
    assert_array_equal(gray_to_binary([[1, 1, 0]]), [[1, 0, 0]])


def test_rank_order_puts_feasible_first():
    cost = np.array([5.0, 1.0, 3.0, 0.5])
    violation = np.array([0.0, 2.0, 0.0, 1.0])
    assert_array_equal(rank_order(cost, violation), [2, 0, 3, 1])


def test_roulette_favours_lower_ranks():
    rng = np.random.default_rng(0)
    weights = rank_weights(10, 4.0)
    counts = np.bincount(roulette_select(rng, weights, 200_000), minlength=10)
    assert np.all(np.diff(counts) < 0)
    assert_allclose(counts / counts.sum(), weights / weights.sum(), atol=0.005)
    assert weights[0] / weights[-1] == pytest.approx(np.exp(4.0))


def test_tournament_favours_lower_ranks():
    rng = np.random.default_rng(1)
    winners = tournament_select(rng, np.arange(10), 100_000, 2)
    counts = np.bincount(winners, minlength=10)
    assert np.all(np.diff(counts) < 0)
    # With two entrants, rank i wins with probability (2 (n - i) - 1) / n^2.
    assert_allclose(counts / 100_000, (2 * (10 - np.arange(10)) - 1) / 100, atol=0.005)


def test_single_point_crossover_rate_and_shape():
    rng = np.random.default_rng(2)
    parents = np.tile(np.array([[0] * 24, [1] * 24], dtype=np.uint8), (5000, 1))
    children = single_point_crossover(rng, parents, 0.3)
    crossed = np.any(children[0::2] != parents[0::2], axis=1)
    assert crossed.mean() == pytest.approx(0.3, abs=0.02)
    # A crossed child is a prefix of one parent and the suffix of the other: one switch.
    switches = np.sum(np.diff(children[0::2][crossed].astype(int), axis=1) != 0, axis=1)
    assert np.all(switches == 1)
    assert_array_equal(np.sort(children.sum(axis=0)), np.sort(parents.sum(axis=0)))


def test_uniform_crossover_swaps_about_half_the_bits():
    rng = np.random.default_rng(3)
    parents = np.tile(np.array([[0] * 40, [1] * 40], dtype=np.uint8), (2000, 1))
    children = uniform_crossover(rng, parents, 1.0)
    assert children[0::2].mean() == pytest.approx(0.5, abs=0.01)


def test_mutation_rate_matches_its_probability():
    rng = np.random.default_rng(4)
    population = np.zeros((5000, 72), dtype=np.uint8)
    assert bit_flip_mutation(rng, population, 0.005).mean() == pytest.approx(0.005, rel=0.1)
    assert bit_flip_mutation(rng, population, 0.0).sum() == 0


def _sphere(values):
    """Score a bowl with its minimum at (0.3, -0.2); points with x > 0.8 are 'infeasible'."""
    cost = np.sum((values - [0.3, -0.2]) ** 2, axis=1)
    return cost, (values[:, 0] > 0.8).astype(float)


@pytest.mark.parametrize('preset', ['paper', 'default'])
def test_run_ga_finds_the_minimum_of_a_bowl(preset):
    config = PRESETS[preset].with_overrides(seed=7, generations=200)
    result = run_ga(_sphere, [-1.0, -1.0], [1.0, 1.0], config)
    assert result.feasible
    assert_allclose(result.best, [0.3, -0.2], atol=0.02)
    history = np.array(result.best_history)
    assert np.all(np.diff(history[np.isfinite(history)]) <= 0)     # never gets worse
    assert result.evaluations == result.generations * config.population_size
    assert 0 < result.unique_evaluations <= result.evaluations


def test_equal_seeds_give_identical_runs():
    config = PRESETS['paper'].with_overrides(seed=11, generations=30)
    first = run_ga(_sphere, [-1.0, -1.0], [1.0, 1.0], config)
    second = run_ga(_sphere, [-1.0, -1.0], [1.0, 1.0], config)
    assert_array_equal(first.best, second.best)
    assert first.best_history == second.best_history
    other = run_ga(_sphere, [-1.0, -1.0], [1.0, 1.0], config.with_overrides(seed=12))
    assert other.best_history != first.best_history


def test_stop_conditions():
    config = PRESETS['default'].with_overrides(seed=1, generations=1000,
                                               stagnation_generations=5)
    assert run_ga(_sphere, [-1, -1], [1, 1], config).stop_reason == 'stagnation'
    calls = []
    result = run_ga(_sphere, [-1, -1], [1, 1], config.with_overrides(stagnation_generations=0),
                    should_stop=lambda: len(calls) >= 3,
                    on_generation=lambda *args: calls.append(args))
    assert result.stop_reason == 'cancelled' and result.generations == 3
    assert len(calls[0]) == 4


def test_no_genes_evaluates_the_one_candidate_once():
    result = run_ga(lambda v: (np.zeros(len(v)), np.zeros(len(v))), [], [],
                    PRESETS['paper'].with_overrides(seed=0))
    assert result.generations == 1 and result.evaluations == 1 and result.best.shape == (0,)


@pytest.mark.parametrize('field, value', [
    ('population_size', 1), ('bits', 0), ('bits', 31), ('crossover_rate', 1.5),
    ('mutation_rate', -0.1), ('generations', 0), ('selection', 'best'), ('elitism', 120),
    ('max_planning_time', 0.0), ('seed', -1), ('path_space', 'spherical'),
    ('population_size', True), ('bits', 12.0),
])
def test_bad_settings_are_refused(field, value):
    with pytest.raises(ValueError, match=field):
        GAConfig(**{field: value})


def test_unknown_override_is_refused():
    with pytest.raises(ValueError, match='populaton'):
        PRESETS['paper'].with_overrides(populaton=5)


def test_paper_preset_matches_the_paper():
    paper = PRESETS['paper']
    assert (paper.population_size, paper.bits, paper.crossover_rate, paper.mutation_rate,
            paper.generations, paper.elitism, paper.selection, paper.crossover) == \
        (120, 12, 0.3, 0.005, 500, 0, 'roulette', 'single_point')


def test_snapshots_record_the_best_so_far():
    config = PRESETS['paper'].with_overrides(seed=3, generations=30)
    result = run_ga(_sphere, [-1.0, -1.0], [1.0, 1.0], config, snapshot_generations=(1, 10, 30))
    assert sorted(result.snapshots) == [1, 10, 30]
    assert_array_equal(result.snapshots[30], result.best)
    cost = [_sphere(result.snapshots[g][None, :])[0][0] for g in (1, 10, 30)]
    assert cost[0] >= cost[1] >= cost[2]


@pytest.mark.parametrize('gray', [False, True])
def test_encoding_is_the_inverse_of_decoding(gray):
    from trajga_ros.ga.coding import encode

    rng = np.random.default_rng(0)
    lower, upper = np.array([-2.0, 0.5, 0.0]), np.array([2.0, 1.5, 3.0])
    bits = rng.integers(0, 2, (20, 36), dtype=np.uint8)
    values = decode(bits, 12, lower, upper, gray)
    assert_array_equal(encode(values, 12, lower, upper, gray), bits)
    # Any value is coded to the nearest gene value; outside the box, to a bound.
    step = (upper - lower) / 4095
    near = decode(encode(values + 0.3 * step, 12, lower, upper, gray), 12, lower, upper, gray)
    assert_allclose(near, values)
    assert_allclose(decode(encode([[9.0, -9.0, 1.0]], 12, lower, upper, gray), 12, lower,
                           upper, gray)[0, :2], [2.0, 0.5])


def test_seeds_enter_the_first_population():
    """A seed at the optimum is found at once, by a GA that would not find it by chance."""
    optimum = np.array([0.1234, -0.4321])

    def evaluate(values):
        return np.sum((values - optimum) ** 2, axis=1), np.zeros(len(values))

    config = PRESETS['default'].with_overrides(generations=1, seed=0)
    seeded = run_ga(evaluate, [-1.0, -1.0], [1.0, 1.0], config, seeds=[optimum])
    blind = run_ga(evaluate, [-1.0, -1.0], [1.0, 1.0], config)
    assert seeded.best_cost < 1e-6 < blind.best_cost
