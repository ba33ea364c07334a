"""
How a node parameter is declared: a :class:`ParameterSpec`, and the checks every node shares.

A specification holds the name, the default (whose type is the parameter's), a description with
the unit, the rule in words and the range rclpy enforces for a scalar; its :meth:`descriptor`
is what the parameter is declared with. The helpers turn rclpy's values (``array.array`` for
number arrays) into what :mod:`trajga_ros.core.validate` checks, with its messages.
"""

from __future__ import annotations

import array
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from trajga_ros.core import validate

FloatArray = NDArray[np.float64]

#: Largest value of an int64 parameter.
INT_MAX = 2 ** 63 - 1


@dataclass(frozen=True)
class ParameterSpec:
    """
    One declared parameter: its name, default (whose type is the parameter's) and description.

    :param name: the parameter name.
    :param default: the default value; its type is the parameter's type.
    :param description: what it means, with its unit.
    :param constraints: the rule in words (``additional_constraints`` of the descriptor).
    :param floating_point_range: ``(from, to)`` enforced by rclpy for a double.
    :param integer_range: ``(from, to)`` enforced by rclpy for an integer.
    :param read_only: True when it can only be set at start-up.
    """

    name: str
    default: Any
    description: str
    constraints: str = ''
    floating_point_range: tuple[float, float] | None = None
    integer_range: tuple[int, int] | None = None
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        """Build the ``ParameterDescriptor`` this parameter is declared with."""
        descriptor = ParameterDescriptor(description=self.description,
                                         additional_constraints=self.constraints,
                                         read_only=self.read_only)
        if self.floating_point_range is not None:
            low, high = self.floating_point_range
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                                  to_value=float(high), step=0.0)]
        if self.integer_range is not None:
            low, high = self.integer_range
            descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high),
                                                     step=0)]
        return descriptor


def defaults(specs: Sequence[ParameterSpec]) -> dict[str, Any]:
    """Return the default value of every parameter, by name."""
    return {spec.name: spec.default for spec in specs}


def as_list(value: Any) -> Any:
    """Return an array parameter (rclpy gives ``array.array`` for numbers) as a list."""
    return list(value) if isinstance(value, (array.array, list, tuple)) else value


def names(value: Any, name: str, count: int | None) -> tuple[str, ...]:
    """Check ``count`` (any number, at least one, when None) distinct non-empty names."""
    what = f'a list of {count} names' if count is not None else 'a non-empty list of names'
    items = validate.sequence(as_list(value), name, count, what)
    if not items:
        raise validate.FieldError(name, f'must be {what}', items)
    result = tuple(validate.text(item, f'{name}[{i}]') for i, item in enumerate(items))
    if len(set(result)) != len(result):
        raise validate.FieldError(name, 'must be distinct names', items)
    return result


def per_joint(value: Any, name: str) -> FloatArray:
    """Check a positive limit given once for both joints or once per joint."""
    items = as_list(value)
    return validate.per_joint(items[0] if len(items) == 1 else items, name, 2)


def frame(value: Any, name: str) -> str:
    """Check a frame or link name; a leading ``/`` is dropped (tf2 names have none)."""
    result = validate.text(value, name).strip().lstrip('/')
    if not result:
        raise validate.FieldError(name, 'must name a frame', value)
    return result
