# Outcome of one planning (and, for the action, execution) request of the trajga planner.
# `code` is one of the constants below: SUCCEEDED (> 0) or a failure (< 0).

int32 SUCCEEDED=1
int32 INVALID_INPUT=-1          # a malformed request (NaN, unknown preset, bad frame, ...)
int32 START_UNREACHABLE=-2      # the start lies outside the arm's workspace or joint limits
int32 GOAL_UNREACHABLE=-3       # the goal lies outside the arm's workspace or joint limits
int32 START_IN_COLLISION=-4     # every arm configuration at the start touches an obstacle
int32 GOAL_IN_COLLISION=-5      # every arm configuration at the goal touches an obstacle
int32 NO_VALID_PATH=-6          # the search ended without a collision-free path
int32 TIMED_OUT=-7              # max_planning_time (s) ran out before a feasible path was found
int32 PREEMPTED=-8              # a newer goal replaced this one (action status ABORTED)
int32 CANCELED=-9               # the client canceled the goal (action status CANCELED)
int32 START_STATE_STALE=-10     # use_current_state, but joint_states is missing or too old
int32 CONTROL_FAILED=-11        # execute: the arm did not reach the last point, at rest
int32 INTERNAL_ERROR=-99        # a bug: the reason says what failed

int32 code
string name            # the constant's name, e.g. 'GOAL_IN_COLLISION'
string reason          # one line a person understands; empty on success
