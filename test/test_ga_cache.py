"""The GA's evaluation cache: each distinct chromosome scored once, right after it was emptied."""

import numpy as np
from numpy.testing import assert_array_equal
import pytest
from trajga_ros.ga import cache, PRESETS, run_ga
from trajga_ros.ga.cache import EvaluationCache


class Counting:
    """A cost that is the decoded value itself; counts the rows it scores."""

    def __init__(self) -> None:
        self.rows = 0

    def __call__(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.rows += len(values)
        return values[:, 0].copy(), (values[:, 0] > 200).astype(float)


def _decode(bits: np.ndarray) -> np.ndarray:
    return (bits.astype(float) @ (1 << np.arange(bits.shape[1])[::-1]))[:, None]


def _chromosomes(values: list[int], length: int = 8) -> np.ndarray:
    return ((np.array(values)[:, None] >> np.arange(length)[::-1]) & 1).astype(np.uint8)


def test_each_distinct_chromosome_is_scored_once():
    evaluate = Counting()
    scores = EvaluationCache(evaluate, _decode)
    cost, violation = scores(_chromosomes([3, 3, 7, 250]))
    assert_array_equal(cost, [3, 3, 7, 250])
    assert_array_equal(violation, [0, 0, 0, 1])
    cost, _ = scores(_chromosomes([7, 3, 9]))
    assert_array_equal(cost, [7, 3, 9])
    assert evaluate.rows == 4 and scores.unique == 4


def test_a_chromosome_seen_before_the_cache_was_emptied_is_scored_again():
    """
    Regression: once full, the cache was emptied after it had decided what was new.

    A chromosome it had seen before then had no score and raised KeyError: a generation of 5
    with 3 new chromosomes on a cache of 6 holding 4 reached it.
    """
    evaluate = Counting()
    scores = EvaluationCache(evaluate, _decode, max_entries=6)
    scores(_chromosomes([1, 2, 3, 4]))
    cost, violation = scores(_chromosomes([1, 2, 10, 11, 12, 10]))     # 4 + 3 > 6: emptied
    assert_array_equal(cost, [1, 2, 10, 11, 12, 10])
    assert_array_equal(violation, 0)
    assert evaluate.rows == 4 + 5 and len(scores.index) == 5
    cost, _ = scores(_chromosomes([12, 1]))                           # both known again
    assert_array_equal(cost, [12, 1])
    assert evaluate.rows == 9


def test_a_generation_larger_than_the_cache_is_scored():
    scores = EvaluationCache(Counting(), _decode, max_entries=3)
    values = list(range(20))
    assert_array_equal(scores(_chromosomes(values))[0], values)
    assert_array_equal(scores(_chromosomes(values[::-1]))[0], values[::-1])


def _bowl(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.sum((values - 0.3) ** 2, axis=1), np.zeros(len(values))


@pytest.mark.parametrize('preset', ['paper', 'default'])
def test_a_run_that_fills_the_cache_gives_the_same_result(monkeypatch, preset):
    """A large population fills the cache within a few generations: the run is unchanged."""
    config = PRESETS[preset].with_overrides(seed=4, generations=40, population_size=60,
                                            stagnation_generations=0)
    unlimited = run_ga(_bowl, [-1.0, -1.0, -1.0], [1.0, 1.0, 1.0], config)
    monkeypatch.setattr(cache, 'MAX_ENTRIES', 100)
    limited = run_ga(_bowl, [-1.0, -1.0, -1.0], [1.0, 1.0, 1.0], config)
    assert limited.unique_evaluations > unlimited.unique_evaluations  # it was emptied
    assert limited.best_history == unlimited.best_history
    assert_array_equal(limited.best, unlimited.best)
