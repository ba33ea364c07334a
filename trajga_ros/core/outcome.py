"""
The one vocabulary of planning outcomes, shared by the core, the command line and the nodes.

Modelled on MoveIt's error codes and Nav2's planner errors: a request ends in exactly one of
these, with a human-readable reason beside it. The names are those of the constants of
``trajga_interfaces/msg/PlanOutcome``, which the typed ROS interface reports.
"""

from __future__ import annotations

import enum


class Outcome(enum.Enum):
    """How a planning request ended."""

    SUCCEEDED = 'succeeded'
    INVALID_INPUT = 'invalid_input'
    START_UNREACHABLE = 'start_unreachable'
    GOAL_UNREACHABLE = 'goal_unreachable'
    START_IN_COLLISION = 'start_in_collision'
    GOAL_IN_COLLISION = 'goal_in_collision'
    NO_VALID_PATH = 'no_valid_path'
    TIMED_OUT = 'timed_out'
    PREEMPTED = 'preempted'
    #: The client canceled the request (the typed interface's cancel).
    CANCELED = 'canceled'
    #: The request was to start from the arm's state, but the latest joint_states is missing
    #: or older than ``max_joint_state_age``.
    START_STATE_STALE = 'start_state_stale'
    #: The plan was sent to the arm, which did not execute it: it did not start moving, or did
    #: not reach the last point (within the goal tolerance, at rest) in time.
    CONTROL_FAILED = 'control_failed'
    #: The planner failed with an exception (a bug, not the request's fault); the reason holds
    #: the exception's text.
    INTERNAL_ERROR = 'internal_error'

    @property
    def is_input_error(self) -> bool:
        """True for outcomes caused by the request itself rather than by the search."""
        return self in _INPUT_ERRORS


_INPUT_ERRORS = frozenset({
    Outcome.INVALID_INPUT, Outcome.START_UNREACHABLE, Outcome.GOAL_UNREACHABLE,
    Outcome.START_IN_COLLISION, Outcome.GOAL_IN_COLLISION,
})
