"""
The one set of field validators: every entry point checks its values with these functions.

Each validator takes the value and the name of its field, and returns the value normalised (a
``float``, an ``int``, a float array of a fixed shape...) or raises :class:`FieldError`. The
name is the caller's: the scenario loader passes a key path (``'arm.link_lengths'``), the ROS
parameters a parameter name (``'link_lengths'``), the core constructors their argument's name
(``'link_lengths'``), so one rule gives one message everywhere, e.g.
``clearance must be a finite number >= 0, got -1``. Items of a list are named by index:
``arm.link_lengths[1] must be a finite number > 0, got -1.0``.

``bool`` is never a number nor an integer (``true`` is not ``1``); an integer field refuses
``2.0``. Numbers are finite unless a validator says otherwise. Sequences are lists, tuples or
numpy arrays (never strings); arrays are checked vectorised, with the same message as a list.

API (``field`` is always the field's name; ``low``/``high`` optional bounds, closed unless
``open_low``/``open_high``)::

    number(value, field, *, low=None, high=None, open_low=False, open_high=False,
           allow_inf=False) -> float
    positive(value, field) -> float                   # finite, > 0
    non_negative(value, field) -> float               # finite, >= 0
    probability(value, field) -> float                # in [0, 1]
    integer(value, field, *, low=None, high=None, allow_none=False) -> int | None
    boolean(value, field) -> bool
    choice(value, field, choices) -> str
    text(value, field) -> str                         # a non-empty string
    sequence(value, field, length=None, what='a list') -> list
    numbers(value, field, length, *, low=None, high=None, open_low=False, open_high=False,
            finite=True, what=None) -> FloatArray                # shape (length,)
    pair(value, field, *, finite=True) -> FloatArray            # an [x, y] position, (2,)
    ordered_pair(value, field) -> FloatArray                    # [lower, upper], lower < upper
    ordered_pairs(value, field, count, what=None) -> FloatArray  # (count, 2), e.g. joint limits
    per_joint(value, field, count, *, low=0.0, open_low=True) -> FloatArray
                                                  # one value for all joints, or one per joint
    points(value, field) -> FloatArray            # a list of [x, y] positions, (n, 2)
    joint_axis_first(value, field, joints) -> FloatArray   # an array (joints, ..., samples)
    show(value) -> str                            # a value as the message shows it

Callers that have their own error type convert: ``except FieldError as exc`` gives
``exc.field`` (the name), ``exc.rule`` (``'must be ...'``), ``exc.value`` and ``exc.problem``
(``'must be ..., got ...'``), e.g. the scenario loader's ``ScenarioError(exc.field,
exc.problem)``.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
import numbers as _numbers
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class FieldError(ValueError):
    """
    A field's value that breaks its rule; the message is ``'<field> <rule>, got <value>'``.

    :param field: the field's name (a key path, a parameter name, an argument's name).
    :param rule: what the value must be, starting with ``'must'``.
    :param value: the value refused.
    """

    def __init__(self, field: str, rule: str, value: Any) -> None:
        self.field = field
        self.rule = rule
        self.value = value
        self.problem = f'{rule}, got {show(value)}'
        super().__init__(f'{field} {self.problem}')


def show(value: Any) -> str:
    """Show a value as a user wrote it: YAML spelling of booleans and null, lists as lists."""
    if isinstance(value, (bool, np.bool_)):
        return 'true' if value else 'false'
    if value is None:
        return 'null'
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, _Shape):
        return str(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(show(item) for item in value) + ']'
    if isinstance(value, np.generic):
        value = value.item()
    return str(value)


def _real(value: Any) -> Any:
    """Return a plain Python number for a real (not bool) value, None otherwise."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, _numbers.Real):
        return None
    return value


def _range(low: float | None, high: float | None, open_low: bool, open_high: bool) -> str:
    if low is not None and high is not None:
        left, right = '(' if open_low else '[', ')' if open_high else ']'
        return f' in {left}{low:g}, {high:g}{right}'
    if low is not None:
        return f' {">" if open_low else ">="} {low:g}'
    if high is not None:
        return f' {"<" if open_high else "<="} {high:g}'
    return ''


def _number_rule(low: float | None, high: float | None, open_low: bool, open_high: bool,
                 allow_inf: bool = False) -> str:
    kind = 'a number' if allow_inf or (low is not None and high is not None) \
        else 'a finite number'
    return f'{kind}{_range(low, high, open_low, open_high)}'


def number(value: Any, field: str, *, low: float | None = None, high: float | None = None,
           open_low: bool = False, open_high: bool = False, allow_inf: bool = False) -> float:
    """
    Check a real number (never NaN; infinite only with ``allow_inf``) within optional bounds.

    :return: the value as a ``float``.
    :raises FieldError: e.g. ``mu must be a number in (0, 1), got 1.0``.
    """
    real = _real(value)
    ok = real is not None and not math.isnan(real) and (allow_inf or math.isfinite(real))
    if ok and low is not None:
        ok = real > low if open_low else real >= low
    if ok and high is not None:
        ok = real < high if open_high else real <= high
    if not ok:
        rule = _number_rule(low, high, open_low, open_high, allow_inf)
        raise FieldError(field, f'must be {rule}', value)
    return float(real)


def positive(value: Any, field: str) -> float:
    """Check a finite number ``> 0``."""
    return number(value, field, low=0.0, open_low=True)


def non_negative(value: Any, field: str) -> float:
    """Check a finite number ``>= 0``."""
    return number(value, field, low=0.0)


def probability(value: Any, field: str) -> float:
    """Check a probability, a number in ``[0, 1]``."""
    return number(value, field, low=0.0, high=1.0)


def integer(value: Any, field: str, *, low: int | None = None, high: int | None = None,
            allow_none: bool = False) -> int | None:
    """
    Check an integer (not a bool, not ``2.0``) within optional closed bounds.

    :param allow_none: accept None too (returned as is), e.g. a seed that may be left unset.
    :return: the value as an ``int`` (or None).
    :raises FieldError: e.g. ``bits must be an integer in 1..30, got 0``.
    """
    if value is None and allow_none:
        return None
    ok = isinstance(value, _numbers.Integral) and not isinstance(value, (bool, np.bool_))
    if ok and low is not None:
        ok = value >= low
    if ok and high is not None:
        ok = value <= high
    if not ok:
        if low is not None and high is not None:
            rule = f'an integer in {low}..{high}'
        elif low is not None:
            rule = f'an integer >= {low}'
        elif high is not None:
            rule = f'an integer <= {high}'
        else:
            rule = 'an integer'
        raise FieldError(field, f'must be {rule}{" or null" if allow_none else ""}', value)
    return int(value)


def boolean(value: Any, field: str) -> bool:
    """Check ``True`` or ``False`` (not 0 or 1)."""
    if not isinstance(value, (bool, np.bool_)):
        raise FieldError(field, 'must be true or false', value)
    return bool(value)


def choice(value: Any, field: str, choices: Sequence[str]) -> str:
    """Check one of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise FieldError(field, f'must be one of {", ".join(map(repr, choices))}', value)
    return value


def text(value: Any, field: str) -> str:
    """Check a string that is not empty nor blank."""
    if not isinstance(value, str) or not value.strip():
        raise FieldError(field, 'must be a non-empty string', value)
    return value


def sequence(value: Any, field: str, length: int | None = None,
             what: str = 'a list') -> list[Any]:
    """
    Check a list, tuple or (at least 1-D) array, optionally of a given length.

    :param what: the rule's wording, e.g. ``'an [x, y] pair of finite numbers'``.
    :return: its items, as a list.
    """
    ok = isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim >= 1)
    if not ok or (length is not None and len(value) != length):
        raise FieldError(field, f'must be {what}', value)
    return list(value)


def _numeric(value: Any) -> bool:
    return isinstance(value, np.ndarray) and value.dtype.kind in 'iuf'


def numbers(value: Any, field: str, length: int, *, low: float | None = None,
            high: float | None = None, open_low: bool = False, open_high: bool = False,
            finite: bool = True, what: str | None = None) -> FloatArray:
    """
    Check a list of ``length`` numbers, each finite and in bounds (any number, ``finite=False``).

    Items are named by index: ``link_lengths[1] must be a finite number > 0, got -1.0``.

    :param what: the rule's wording for a wrong length (default: ``'a list of N finite
        numbers'`` and the bounds).
    :return: a new float array of shape ``(length,)``.
    """
    if what is None:
        what = f'a list of {length} finite numbers{_range(low, high, open_low, open_high)}'
    if _numeric(value) and value.ndim == 1 and len(value) == length:
        array = value.astype(float)
        bad = ~np.isfinite(array) if finite else np.zeros(length, dtype=bool)
        if low is not None:
            bad |= (array <= low) if open_low else (array < low)
        if high is not None:
            bad |= (array >= high) if open_high else (array > high)
        if not bad.any():
            return array
    items = sequence(value, field, length, what)
    result = np.empty(length)
    for i, item in enumerate(items):
        real = _real(item)
        if not finite and real is not None and not math.isfinite(real):
            result[i] = real
        else:
            result[i] = number(item, f'{field}[{i}]', low=low, high=high, open_low=open_low,
                               open_high=open_high)
    return result


def pair(value: Any, field: str, *, finite: bool = True) -> FloatArray:
    """Check an ``[x, y]`` position (m): two finite numbers (or any, ``finite=False``)."""
    return numbers(value, field, 2, finite=finite,
                   what='an [x, y] pair of finite numbers' if finite else 'an [x, y] pair')


def ordered_pair(value: Any, field: str) -> FloatArray:
    """Check a ``[lower, upper]`` pair of finite numbers with ``lower < upper``."""
    bounds = numbers(value, field, 2, what='a [lower, upper] pair of finite numbers')
    if bounds[0] >= bounds[1]:
        raise FieldError(field, 'must have lower < upper', bounds)
    return bounds


def ordered_pairs(value: Any, field: str, count: int, what: str | None = None) -> FloatArray:
    """
    Check ``count`` ``[lower, upper]`` pairs (joint limits, search bounds), each ordered.

    Pair ``i`` is named ``field[i]``, its bounds ``field[i][0]`` and ``field[i][1]``.

    :param what: the rule's wording for a wrong count (default: ``'N [lower, upper] pairs'``).
    :return: a float array of shape ``(count, 2)``.
    """
    what = what or f'{count} [lower, upper] pairs of finite numbers'
    if _numeric(value) and value.shape == (count, 2):
        array = value.astype(float)
        if np.all(np.isfinite(array)) and np.all(array[:, 0] < array[:, 1]):
            return array
    items = sequence(value, field, count, what)
    return np.array([ordered_pair(item, f'{field}[{i}]') for i, item in enumerate(items)],
                    dtype=float).reshape(count, 2)


def per_joint(value: Any, field: str, count: int, *, low: float | None = 0.0,
              open_low: bool = True) -> FloatArray:
    """
    Check a limit given once for all joints (a number) or once per joint (``count`` numbers).

    :param low: the bound every value must keep (default: positive, ``> 0``).
    :return: a float array of shape ``(count,)``.
    """
    if _real(value) is not None:
        return np.full(count, number(value, field, low=low, open_low=open_low))
    bound = _range(low, None, open_low, False)
    return numbers(value, field, count, low=low, open_low=open_low,
                   what=f'a finite number{bound} or a list of {count} such numbers')


def points(value: Any, field: str) -> FloatArray:
    """
    Check a list of ``[x, y]`` positions (m), possibly empty; point ``i`` is ``field[i]``.

    :return: a float array of shape ``(n, 2)``.
    """
    if _numeric(value) and value.ndim == 2 and value.shape[1] == 2:
        array = value.astype(float)
        if np.all(np.isfinite(array)):
            return array
    items = sequence(value, field, what='a list of [x, y] pairs of finite numbers')
    result = np.empty((len(items), 2))
    for i, item in enumerate(items):
        result[i] = pair(item, f'{field}[{i}]')
    return result


def joint_axis_first(value: Any, field: str, joints: int) -> FloatArray:
    """
    Check an array of joint angles with the joint axis first, ``(joints, ..., samples)``.

    The hot paths take this layout (:mod:`trajga_ros.robot.two_link.collision`,
    :mod:`trajga_ros.core.objective`); an array with the joint axis last is refused, not
    misread. Its values are not checked (NaN marks an unreachable sample).

    :return: the value as a float array.
    :raises FieldError: with the shape as the value, e.g. ``got shape (41, 2)``.
    """
    array = np.asarray(value, dtype=float)
    if array.ndim < 2 or len(array) != joints:
        raise FieldError(field, f'must have the joint axis first, shape ({joints}, ..., '
                                f'samples)', _Shape(array.shape))
    return array


class _Shape(tuple):
    """An array's shape, shown as ``shape (41, 2)`` in a message."""

    def __str__(self) -> str:
        return f'shape {tuple(self)}'
