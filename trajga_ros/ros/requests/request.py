"""
One request to the planner node, typed: where it came from, its inputs as read, its problem.

A service call (``plan``, ``plan_latest``, ``compute_trajectory``), a goal of the
``plan_trajectory`` action or a new target with ``auto_plan`` becomes a :class:`Request`: the
settings in force when it arrived, what is done with a plan (sent to the arm or not, its
execution followed or not), its start (and where the start came from), target and obstacles as
read from the messages, then the planning problem. The readers here refuse a bad input with
:class:`RequestRefused` (an outcome and a reason) before anything is planned; those of the
typed interface are in :mod:`trajga_ros.ros.typed_request`. The inputs themselves are kept by
:class:`trajga_ros.ros.requests.inputs.LatestInputs`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseArray, PoseStamped
import numpy as np
from numpy.typing import NDArray
from sensor_msgs.msg import JointState
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import GAConfig
from trajga_ros.planning import check_endpoint, PlanningProblem
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.messages.tip_path import tip_path_to_path
from trajga_ros.ros.requests.inputs import Snapshot
from trajga_ros.ros.requests.progress import Progress
from trajga_ros.ros.support.parameters import PlannerSettings

FloatArray = NDArray[np.float64]

#: Largest difference (rad) between the arm's joint state and the inverse kinematics of its
#: end-effector position for the state to be a start (same elbow branch, inside the limits).
JOINT_STATE_TOLERANCE = 1e-4


class RequestRefused(Exception):
    """
    A request that fails validation, answered without planning.

    :param outcome: the outcome reported.
    :param reason: why, for a human.
    """

    def __init__(self, outcome: Outcome, reason: str) -> None:
        super().__init__(reason)
        self.outcome = outcome
        self.reason = reason


@dataclass
class Request:
    """
    One request to the planner node, filled in as its inputs are read.

    :ivar number: the request's number (from 1), in the log and the statuses; the typed
        interface's ``request_id``.
    :ivar source: the service, action or trigger: ``plan``, ``plan_latest``,
        ``compute_trajectory``, ``plan_trajectory`` or ``auto_plan``.
    :ivar settings: the node's parameters when the request arrived.
    :ivar stamp: the goal's ``header.stamp``, which identifies a GetPlan call's statuses.
    :ivar send: True when a successful plan is sent on ``joint_trajectory``.
    :ivar follow: True when its execution is followed (the action with ``execute``).
    :ivar ga: the request's own GA settings (a preset or budget of its own), None for the
        parameters'.
    :ivar on_progress: called in the worker thread with the GA's progress, a few times a
        second (the action's feedback), None for nothing.
    :ivar follower: the execution being followed once the plan was sent (``follow``), an
        :class:`~trajga_ros.ros.execution.execution.ExecutionFollower`.
    :ivar start: end-effector start (m), shape ``(2,)``, once read.
    :ivar start_source: ``request``, ``start_pose`` or ``joint_states``.
    :ivar start_joints: the arm's joint angles (rad, planner signs) at the start when the start
        is its joint state, else None: the plan starts from exactly that configuration (on
        joint 1's turn the arm is in, not one the inverse kinematics picks).
    :ivar target: end-effector target (m), shape ``(2,)``, once read.
    :ivar obstacles: point obstacles (m), shape ``(n, 2)``, once read.
    :ivar start_msg: the ``start_pose`` message used, if any (it is used until a plan from it
        succeeds).
    :ivar problem: the planning problem, once built (a
        :class:`~trajga_ros.planning.joint_space.JointSpaceProblem` for a chain).
    :ivar chain: the serial arm planned for
        (:class:`~trajga_ros.ros.requests.chain_arm.ChainArm`), None for the two-link arm;
        its start and target are then the tip's positions (m, 3-D), ``start_joints`` the
        planned joints' (chain order) and ``obstacles`` None.
    :ivar chain_obstacles: a chain request's :class:`~trajga_ros.robot.obstacles.Obstacles`.
    """

    number: int
    source: str
    settings: PlannerSettings
    stamp: Time | None = None
    start: FloatArray | None = None
    start_source: str = ''
    start_joints: FloatArray | None = None
    target: FloatArray | None = None
    obstacles: FloatArray | None = None
    start_msg: PoseStamped | None = None
    problem: PlanningProblem | None = None
    send: bool = True
    follow: bool = False
    ga: GAConfig | None = None
    on_progress: Callable[[Progress], None] | None = None
    follower: Any = None
    chain: Any = None
    chain_obstacles: Any = None

    @property
    def config(self) -> GAConfig:
        """The GA settings; ``max_planning_time`` is the request's budget."""
        return self.ga if self.ga is not None else self.settings.ga

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The planned joints, in the trajectory's column order."""
        return self.chain.joint_names if self.chain is not None else self.settings.joint_names

    @property
    def joint_signs(self) -> tuple[int, ...]:
        """Per joint: planner value = sign * joint_states position (all +1 for a chain)."""
        if self.chain is not None:
            return (1,) * len(self.chain.joint_names)
        return self.settings.joint_signs

    def tip_poses(self, result: Any) -> FloatArray:
        """Return a chain plan's tip poses ``(n, 7)``: position (m), quaternion (x, y, z, w)."""
        if not len(result.joint_path):
            return np.zeros((0, 7))
        return np.hstack([result.ee_path, self.chain.robot.tip_pose(result.joint_path)[1]])

    def tip_path(self, result: Any, stamp: Time | None) -> Any:
        """Return a chain plan's ``nav_msgs/Path``: the tip's 3-D positions and orientations."""
        poses = self.tip_poses(result)
        return tip_path_to_path(poses[:, :3], self.settings.frame_id, stamp, poses[:, 3:])

    def build_problem(self) -> PlanningProblem:
        """
        Build the planning problem from the inputs read, and check its start and target.

        :raises RequestRefused: when the start or the target is unreachable or in collision.
        :raises ValueError: when the core refuses a value.
        """
        if self.chain is not None:  # read and built by the chain reader (chain_request)
            return self.problem
        problem = self.settings.problem(self.start, self.target, self.obstacles,
                                        start_joints=self.start_joints)
        for which in ('start', 'target'):
            outcome, reason, _ = check_endpoint(problem.arm, problem.scene,
                                                getattr(self, which), which)
            if outcome is not Outcome.SUCCEEDED:
                raise RequestRefused(outcome, reason)
        self.problem = problem
        return problem


def pose_xy(msg: PoseStamped, what: str, settings: PlannerSettings) -> FloatArray:
    """
    Read a pose in the planning frame (an empty frame is the planning frame).

    :param what: the pose's name in a refusal, e.g. ``goal``.
    :raises RequestRefused: INVALID_INPUT for another frame or a non-finite value.
    """
    frame = msg.header.frame_id.strip().lstrip('/')
    if frame and frame != settings.frame_id:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'{what} is in frame {frame!r} but the planner plans in '
                             f'{settings.frame_id!r} (there is no tf lookup: send poses '
                             f'in the planning frame)')
    try:
        return conversions.pose_to_xy(msg.pose, what)
    except ValueError as exc:
        raise RequestRefused(Outcome.INVALID_INPUT, str(exc)) from None


def read_current_start(request: Request, inputs: Snapshot,
                       missing: Outcome = Outcome.INVALID_INPUT,
                       why: str = "no start pose was given (an empty frame_id means the arm's "
                                  'current state)') -> None:
    """
    Take the request's start from the arm's latest joint state.

    :param missing: the outcome when no joint state was received (the typed interface
        reports START_STATE_STALE, the older services INVALID_INPUT).
    :param why: why the start is the arm's state, for the reason when there is none.
    :raises RequestRefused: when there is no joint state, it is older than
        ``max_joint_state_age`` (START_STATE_STALE), or it is not a start the planner can use
        (outside the limits, on the other elbow branch).
    """
    settings = request.settings
    request.start_source = 'joint_states'
    msg, age = inputs.joint_state, inputs.joint_state_age
    if msg is None:
        raise RequestRefused(missing, f'no start: {why} and no joint_states message has been '
                                      f'received')
    limit = settings.max_joint_state_age
    if limit > 0 and age is not None and age > limit:
        raise RequestRefused(Outcome.START_STATE_STALE,
                             f'the latest joint_states was received {age:.2f} s ago, longer '
                             f'than max_joint_state_age {limit:g} s: is the arm driver '
                             f'publishing?')
    try:
        q, _ = conversions.joint_state_positions(msg, settings.joint_names,
                                                 settings.joint_signs)
    except ValueError as exc:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'the latest joint_states cannot be used: {exc}') from None
    arm = settings.arm
    request.start = arm.forward(q)
    # Joint 1 may be on any turn within its limits (the plan starts from that turn); only
    # joint 2 must be on the elbow branch the planner's inverse kinematics uses.
    elbow = arm.inverse(request.start)[1]
    if not arm.within_limits(q) or not abs(elbow - q[1]) <= JOINT_STATE_TOLERANCE:
        raise RequestRefused(Outcome.START_UNREACHABLE,
                             f"the arm's current joint state "
                             f'{np.degrees(q).round(2).tolist()} deg is outside the joint '
                             f'limits or not on the elbow-{arm.elbow} branch the planner uses')
    request.start_joints = np.asarray(q, dtype=float)


def read_obstacles(request: Request, msg: PoseArray | None) -> None:
    """
    Take the request's obstacles from the latest list (none received: no obstacles).

    :raises RequestRefused: INVALID_INPUT for another frame or a non-finite value.
    """
    settings = request.settings
    if msg is None:
        request.obstacles = np.zeros((0, 2))
        return
    frame = msg.header.frame_id.strip().lstrip('/')
    if frame and frame != settings.frame_id:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'the obstacles are in frame {frame!r} but the planner plans '
                             f'in {settings.frame_id!r} (there is no tf lookup)')
    try:
        request.obstacles = conversions.pose_array_to_points(msg)
    except ValueError as exc:
        raise RequestRefused(Outcome.INVALID_INPUT, f'obstacles: {exc}') from None


def read_get_plan(request: Request, goal: PoseStamped, start: PoseStamped,
                  inputs: Snapshot) -> None:
    """Read a GetPlan call: from ``start`` (the arm's state when its frame is empty) to goal."""
    request.target = pose_xy(goal, 'goal', request.settings)
    if start.header.frame_id.strip():
        request.start = pose_xy(start, 'start', request.settings)
        request.start_source = 'request'
    else:
        read_current_start(request, inputs)
    read_obstacles(request, inputs.obstacles)


def read_latest(request: Request, inputs: Snapshot) -> None:
    """Read a request from the topics: the latest target, start pose (or arm state), obstacles."""
    if inputs.target_pose is None:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             'no target: nothing has been received on target_pose')
    request.target = pose_xy(inputs.target_pose, 'target_pose', request.settings)
    # A start pose is used until a plan from it succeeds: the arm then moves away from it, so
    # later plans start from the arm's joint state (or again from it, with no arm).
    start = inputs.start_pose
    if start is not None and (inputs.start_pose_fresh or inputs.joint_state is None):
        request.start = pose_xy(start, 'start_pose', request.settings)
        request.start_source = 'start_pose'
        request.start_msg = start
    else:
        read_current_start(request, inputs)
    read_obstacles(request, inputs.obstacles)


#: A trajectory that starts farther (rad, largest over the joints) from the arm's state may be
#: refused by a controller (MoveIt's default ``allowed_start_tolerance``): the planner warns, and
#: names the offset in a CONTROL_FAILED reason.
START_TOLERANCE = 0.01


def start_offset(msg: JointState | None, settings: PlannerSettings,
                 q_start: FloatArray, request: Request | None = None) -> float | None:
    """
    Return how far (rad, largest over the joints) a trajectory starts from the arm's state.

    :param msg: the arm's latest joint state.
    :param q_start: the trajectory's first configuration (rad).
    :param request: the request whose joints (and signs) count; None: the two-link arm's.
    :return: the offset, or None without a usable joint state.
    """
    if request is not None and request.chain is not None:
        try:
            q = None if msg is None else \
                conversions.joint_state_positions(msg, request.joint_names)[0]
        except ValueError:
            q = None
        return None if q is None else float(np.max(np.abs(q - q_start)))
    state = joint_state_or_none(msg, settings)
    return None if state is None else float(np.max(np.abs(state[0] - q_start)))


def joint_state_or_none(msg: JointState | None, settings: PlannerSettings
                        ) -> tuple[FloatArray, FloatArray | None] | None:
    """
    Read a joint state in the planner's signs: positions (rad) and velocities (rad/s).

    :return: None without a message, or for one the planner cannot use (see
        :func:`~trajga_ros.ros.messages.conversions.joint_state_positions`).
    """
    if msg is None:
        return None
    try:
        return conversions.joint_state_positions(msg, settings.joint_names,
                                                 settings.joint_signs)
    except ValueError:
        return None
