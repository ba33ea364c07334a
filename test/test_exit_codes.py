"""Tests of trajga_ros.io.exit_codes: every outcome has its status, an internal error its own."""

from __future__ import annotations

import pytest
from trajga_ros.core.outcome import Outcome
from trajga_ros.io import exit_codes

INPUT_ERRORS = {Outcome.INVALID_INPUT, Outcome.START_UNREACHABLE, Outcome.GOAL_UNREACHABLE,
                Outcome.START_IN_COLLISION, Outcome.GOAL_IN_COLLISION}


@pytest.mark.parametrize('outcome', list(Outcome), ids=[o.name for o in Outcome])
def test_every_outcome_maps_to_one_status(outcome: Outcome) -> None:
    status = exit_codes.exit_code(outcome)
    if outcome is Outcome.SUCCEEDED:
        assert status == exit_codes.EXIT_SUCCEEDED == 0
    elif outcome is Outcome.INTERNAL_ERROR:
        assert status == exit_codes.EXIT_INTERNAL_ERROR == 3  # a bug is never bad input
    elif outcome in INPUT_ERRORS:
        assert status == exit_codes.EXIT_BAD_INPUT == 2
    else:
        assert status == exit_codes.EXIT_NO_PATH == 1


def test_the_statuses_are_distinct() -> None:
    statuses = [exit_codes.EXIT_SUCCEEDED, exit_codes.EXIT_NO_PATH, exit_codes.EXIT_BAD_INPUT,
                exit_codes.EXIT_INTERNAL_ERROR, exit_codes.EXIT_BROKEN_PIPE]
    assert len(set(statuses)) == len(statuses)
    assert exit_codes.is_internal_error(Outcome.INTERNAL_ERROR)
    assert not exit_codes.is_internal_error(Outcome.NO_VALID_PATH)
