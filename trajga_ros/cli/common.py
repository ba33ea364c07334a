"""
What the ``trajga`` subcommands share: argument types, the one-line errors, the plan's status.

Errors are one line on stderr and nothing on stdout, so a script reading ``--json`` never sees
a partial object: ``trajga: error: <reason>`` for bad input (exit status 2) and
``trajga: internal error: <reason>`` for a failure of the planner itself (exit status 3, see
:mod:`trajga_ros.io.exit_codes`).
"""

from __future__ import annotations

import argparse
import math
import sys

from trajga_ros.ga import PRESETS
from trajga_ros.io.exit_codes import EXIT_BAD_INPUT, EXIT_INTERNAL_ERROR, is_internal_error
from trajga_ros.planning import PlanResult


def non_negative_int(text: str) -> int:
    """Parse an integer >= 0 (a seed: any size)."""
    value = int(text) if text.lstrip('-').isdigit() else None
    if value is None or value < 0:
        raise argparse.ArgumentTypeError(f'must be an integer >= 0, got {text!r}')
    return value


def positive_int(text: str) -> int:
    """Parse an integer >= 1."""
    value = non_negative_int(text)
    if value == 0:
        raise argparse.ArgumentTypeError(f'must be an integer >= 1, got {text!r}')
    return value


def finite_float(text: str) -> float:
    """Parse a finite number."""
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'must be a finite number, got {text!r}')
    return value


def positive_float(text: str) -> float:
    """Parse a finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text!r}')
    return value


def file_name(text: str) -> str:
    """Parse a file name that is not empty or blank."""
    # An empty name would make matplotlib write a hidden '.png' in the working directory.
    if not text.strip():
        raise argparse.ArgumentTypeError('needs a file name, got an empty one')
    return text


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """Add what ``plan`` and ``plot`` share: the scenario file, ``--seed`` and ``--preset``."""
    parser.add_argument('scenario', metavar='SCENARIO.yaml', help='the scenario file')
    parser.add_argument('--seed', type=non_negative_int,
                        help="GA seed (overrides the scenario's ga.seed)")
    parser.add_argument('--preset', choices=sorted(PRESETS), default='default',
                        help='GA preset the scenario overrides apply to (default: default)')


def error(message: str) -> int:
    """
    Report bad input: one line ``trajga: error: <message>`` on stderr.

    :return: :data:`~trajga_ros.io.exit_codes.EXIT_BAD_INPUT`.
    """
    print(f'trajga: error: {" ".join(message.splitlines())}', file=sys.stderr)
    return EXIT_BAD_INPUT


def unplannable(source: str, result: PlanResult) -> int | None:
    """
    Report a plan that failed before any search: bad input, or an internal error.

    :param source: the scenario file planned (named in the message).
    :param result: the plan.
    :return: the exit status after printing the one-line error, or None for a plan whose
        search ran (successful or not), which the caller reports itself.
    """
    if is_internal_error(result.outcome):
        print(f'trajga: internal error: {source}: {" ".join(result.reason.splitlines())}',
              file=sys.stderr)
        return EXIT_INTERNAL_ERROR
    if result.outcome.is_input_error:
        return error(f'{source}: {result.outcome.value}: {result.reason}')
    return None
