"""The field validators: one rule, one message, whatever the entry point and the value's type."""

import math

import numpy as np
from numpy.testing import assert_array_equal
import pytest
from trajga_ros.core import validate
from trajga_ros.core.validate import FieldError


def message(check, *args, **kwargs) -> str:
    with pytest.raises(FieldError) as caught:
        check(*args, **kwargs)
    assert isinstance(caught.value, ValueError)
    return str(caught.value)


def test_the_message_names_the_field_the_rule_and_the_value():
    with pytest.raises(FieldError) as caught:
        validate.non_negative(-1, 'clearance')
    error = caught.value
    assert str(error) == 'clearance must be a finite number >= 0, got -1'
    assert (error.field, error.rule, error.value) == ('clearance', 'must be a finite number >= 0',
                                                      -1)
    assert error.problem == 'must be a finite number >= 0, got -1'


@pytest.mark.parametrize(('kwargs', 'rule'), [
    ({}, 'a finite number'),
    ({'low': 0.0}, 'a finite number >= 0'),
    ({'low': 0.0, 'open_low': True}, 'a finite number > 0'),
    ({'high': 2.5}, 'a finite number <= 2.5'),
    ({'low': 0.0, 'high': 1.0, 'open_low': True, 'open_high': True}, 'a number in (0, 1)'),
    ({'low': 0.0, 'high': 20.0}, 'a number in [0, 20]'),
    ({'low': 0.0, 'open_low': True, 'allow_inf': True}, 'a number > 0'),
])
def test_number_rules(kwargs, rule):
    assert message(validate.number, 'x', 'f', **kwargs) == f"f must be {rule}, got 'x'"


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf, True, np.bool_(False), '1',
                                   None, [1.0]])
def test_a_number_is_finite_and_not_a_bool(value):
    assert message(validate.number, value, 'f').startswith('f must be a finite number, got ')


def test_numbers_are_normalised_to_float():
    for value in (3, np.int64(3), np.float32(3.0), np.array(3.0)):
        result = validate.number(value, 'f')
        assert result == 3.0 and type(result) is float
    assert validate.number(math.inf, 'f', low=0.0, open_low=True, allow_inf=True) == math.inf
    assert message(validate.number, math.nan, 'f', allow_inf=True).endswith('got nan')
    assert validate.positive(1e-9, 'f') == 1e-9 and validate.probability(1, 'p') == 1.0
    assert message(validate.probability, 1.5, 'p') == 'p must be a number in [0, 1], got 1.5'
    assert message(validate.positive, 0.0, 'f') == 'f must be a finite number > 0, got 0.0'


@pytest.mark.parametrize(('value', 'kwargs', 'text'), [
    (0, {'low': 1, 'high': 30}, 'bits must be an integer in 1..30, got 0'),
    (12.0, {'low': 1, 'high': 30}, 'bits must be an integer in 1..30, got 12.0'),
    (True, {'low': 0}, 'bits must be an integer >= 0, got true'),
    ('3', {}, "bits must be an integer, got '3'"),
    (-1, {'low': 0, 'allow_none': True}, 'bits must be an integer >= 0 or null, got -1'),
    (11, {'high': 10}, 'bits must be an integer <= 10, got 11'),
])
def test_integer_rules(value, kwargs, text):
    assert message(validate.integer, value, 'bits', **kwargs) == text


def test_integers_are_normalised_to_int():
    result = validate.integer(np.int64(7), 'n', low=0)
    assert result == 7 and type(result) is int
    assert validate.integer(None, 'seed', allow_none=True) is None
    assert validate.integer(2 ** 70, 'seed', low=0) == 2 ** 70


def test_booleans_choices_and_text():
    assert validate.boolean(np.bool_(True), 'b') is True
    assert message(validate.boolean, 1, 'gray_code') == 'gray_code must be true or false, got 1'
    assert validate.choice('up', 'elbow', ('down', 'up')) == 'up'
    assert message(validate.choice, 'side', 'elbow', ('down', 'up')) == \
        "elbow must be one of 'down', 'up', got 'side'"
    assert message(validate.choice, None, 'elbow', ('down',)) == \
        "elbow must be one of 'down', got null"
    assert validate.text('a', 'name') == 'a'
    assert message(validate.text, '  ', 'name') == "name must be a non-empty string, got '  '"


@pytest.mark.parametrize('kind', [list, np.array])
def test_lists_and_arrays_give_the_same_answers(kind):
    lengths = validate.numbers(kind([1, 2]), 'link_lengths', 2, low=0.0, open_low=True)
    assert lengths.dtype == np.float64 and lengths.tolist() == [1.0, 2.0]
    assert message(validate.numbers, kind([1.0, -1.0]), 'link_lengths', 2, low=0.0,
                   open_low=True) == 'link_lengths[1] must be a finite number > 0, got -1.0'
    assert message(validate.numbers, kind([1.0, 1.0, 1.0]), 'link_lengths', 2, low=0.0,
                   open_low=True) == \
        'link_lengths must be a list of 2 finite numbers > 0, got [1.0, 1.0, 1.0]'
    assert message(validate.pair, kind([math.nan, 0.8]), 'start') == \
        'start[0] must be a finite number, got nan'
    assert message(validate.ordered_pairs, kind([[0.0, 3.0], [0.0, math.inf]]), 'limits', 2) \
        == 'limits[1][1] must be a finite number, got inf'
    assert message(validate.ordered_pairs, kind([[3.0, 0.0], [0.0, 3.0]]), 'limits', 2) == \
        'limits[0] must have lower < upper, got [3.0, 0.0]'
    assert message(validate.points, kind([[0.0, 1.0], [math.nan, 1.0]]), 'obstacles') == \
        'obstacles[1][0] must be a finite number, got nan'


def test_sequences_are_never_strings_nor_mappings():
    assert message(validate.pair, 'xy', 'start') == \
        "start must be an [x, y] pair of finite numbers, got 'xy'"
    assert message(validate.points, {'x': 1.0}, 'obstacles').startswith('obstacles must be a ')
    assert message(validate.sequence, None, 'ga', what='a list') == 'ga must be a list, got null'


def test_pairs_may_be_any_numbers_when_asked():
    assert np.isnan(validate.pair([math.nan, math.inf], 'start', finite=False)).tolist() == \
        [True, False]
    assert message(validate.pair, [True, 0.0], 'start', finite=False) == \
        'start[0] must be a finite number, got true'


def test_ordered_pairs_and_points_shapes():
    limits = validate.ordered_pairs([[0, 1], [-1, 1]], 'joint_limits', 2)
    assert limits.shape == (2, 2) and limits.dtype == np.float64
    assert message(validate.ordered_pairs, [[0.0, 1.0]], 'joint_limits', 2, 'two pairs') == \
        'joint_limits must be two pairs, got [[0.0, 1.0]]'
    assert validate.points([], 'obstacles').shape == (0, 2)
    assert validate.points(np.zeros((0, 2)), 'obstacles').shape == (0, 2)
    assert message(validate.points, [[1.0]], 'obstacles') == \
        'obstacles[0] must be an [x, y] pair of finite numbers, got [1.0]'


def test_per_joint_limits():
    assert_array_equal(validate.per_joint(2, 'max_velocity', 2), [2.0, 2.0])
    assert_array_equal(validate.per_joint([0.5, 0.8], 'max_velocity', 2), [0.5, 0.8])
    assert message(validate.per_joint, -2, 'max_velocity', 2) == \
        'max_velocity must be a finite number > 0, got -2'
    assert message(validate.per_joint, [1.0, 0.0], 'max_velocity', 2) == \
        'max_velocity[1] must be a finite number > 0, got 0.0'
    assert message(validate.per_joint, [1, 1, 1], 'max_velocity', 2) == \
        'max_velocity must be a finite number > 0 or a list of 2 such numbers, got [1, 1, 1]'


def test_show_spells_values_as_a_user_wrote_them():
    assert validate.show(True) == 'true' and validate.show(None) == 'null'
    assert validate.show('a') == "'a'" and validate.show(np.float64(1.5)) == '1.5'
    assert validate.show(np.array([1.0, 2.0])) == '[1.0, 2.0]'
    assert validate.show([np.float64(1.0), False]) == '[1.0, false]'


def test_joint_axis_first():
    q = validate.joint_axis_first([[0.0, 1.0], [0.5, np.nan]], 'q_path', 2)
    assert q.shape == (2, 2) and q.dtype == np.float64
    assert message(validate.joint_axis_first, np.zeros((41, 2)), 'q_path', 2) == \
        'q_path must have the joint axis first, shape (2, ..., samples), got shape (41, 2)'
    assert message(validate.joint_axis_first, np.zeros(2), 'q_path', 2).endswith('shape (2,)')
