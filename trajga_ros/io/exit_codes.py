"""
The exit statuses of every ``trajga`` command, defined once, and the outcome each stands for.

======  =========================  ========================================================
status  name                       meaning
======  =========================  ========================================================
0       ``EXIT_SUCCEEDED``         a collision-free path was found (``SUCCEEDED``)
1       ``EXIT_NO_PATH``           no path, or not executed: ``NO_VALID_PATH``,
                                   ``TIMED_OUT``, ``PREEMPTED``, ``CANCELED``,
                                   ``START_STATE_STALE``, ``CONTROL_FAILED`` and every
                                   other outcome that is not an input error;
                                   ``trajga bench``: a must-fail case reported feasible
2       ``EXIT_BAD_INPUT``         the request cannot be planned: a usage error, a bad
                                   scenario file, ``INVALID_INPUT``, ``START_UNREACHABLE``,
                                   ``GOAL_UNREACHABLE``, ``START_IN_COLLISION``,
                                   ``GOAL_IN_COLLISION`` (:attr:`Outcome.is_input_error`)
3       ``EXIT_INTERNAL_ERROR``    the planner failed on a bug (``INTERNAL_ERROR``: an
                                   exception inside planning, its text in the reason)
141     ``EXIT_BROKEN_PIPE``       stdout was closed early (``trajga plan ... | head``):
                                   ends quietly, as a program killed by SIGPIPE (128 + 13)
======  =========================  ========================================================

``trajga plan`` and ``trajga plot`` print one line ``trajga: error: <reason>`` on stderr for
status 2 and ``trajga: internal error: <reason>`` for status 3. ``trajga request`` and
``trajga demo`` (:mod:`trajga_ros.ros`) use the same statuses; this module imports nothing but
the outcomes, so the ROS client can use it without loading the rest of the command line.
"""

from __future__ import annotations

from trajga_ros.core.outcome import Outcome

EXIT_SUCCEEDED = 0
EXIT_NO_PATH = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL_ERROR = 3
#: stdout was closed before the output was written (``trajga plan ... | head``): 128 + SIGPIPE,
#: the status of a program the signal ends, without a traceback.
EXIT_BROKEN_PIPE = 141


def is_internal_error(outcome: Outcome) -> bool:
    """Tell whether an outcome reports a failure of the planner itself (a bug)."""
    return outcome is Outcome.INTERNAL_ERROR


def exit_code(outcome: Outcome) -> int:
    """
    Map a planning outcome to the exit status of the command that reports it.

    :param outcome: how the request ended.
    :return: 0 on success, 2 for a request that cannot be planned, 3 for an internal error,
        1 for any other failure.
    """
    if outcome is Outcome.SUCCEEDED:
        return EXIT_SUCCEEDED
    if is_internal_error(outcome):
        return EXIT_INTERNAL_ERROR
    if outcome.is_input_error:
        return EXIT_BAD_INPUT
    return EXIT_NO_PATH
