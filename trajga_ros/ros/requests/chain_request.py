"""
A typed request for a serial arm read into a joint-space problem (docs/ros.md, "Serial arms").

:func:`read_chain_typed` fills a :class:`~trajga_ros.ros.requests.request.Request` from a
``plan_trajectory`` goal or a ``compute_trajectory`` request when the node plans for a chain
(:mod:`trajga_ros.ros.requests.chain_arm`):

- the start: ``start_joints`` when it is non-empty and ``use_current_state`` is false, else the
  latest ``joint_states``; joints are picked by name (any order, other joints ignored); a
  missing planned joint, no message, or one older than ``max_joint_state_age`` is
  START_STATE_STALE with the reason. Held joints (movable, not planned) take their latest
  ``joint_states`` value, else 0 (:meth:`ChainArm.holding`).
- the goal: ``goal_joints`` when non-empty (every planned joint by name), else ``goal`` as a
  ``tip_link`` pose in the planning frame (frame ``''`` or ``frame_id``, else INVALID_INPUT),
  3-D, its orientation counted unless ``position_only``.
- the obstacles: :func:`chain_obstacles` (the one place they are assembled).

The problem is a :class:`~trajga_ros.planning.joint_space.JointSpaceProblem`, planned by
:func:`trajga_ros.planning.joint_space.plan`; its GA settings are the chain planner's
(:func:`chain_config`). No node here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
import dataclasses
import math
from types import SimpleNamespace
from typing import Any

from geometry_msgs.msg import Point, PoseArray, PoseStamped
import numpy as np
from sensor_msgs.msg import JointState
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.planning.joint_space import JOINT_SPACE_CONFIG, JointSpaceProblem
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.protocol import PoseGoal
from trajga_ros.ros.requests.chain_arm import ChainArm
from trajga_ros.ros.requests.inputs import Snapshot
from trajga_ros.ros.requests.request import FloatArray, Request, RequestRefused
from trajga_ros.ros.requests.typed_messages import request_config
from trajga_ros.ros.support.parameters import GA_OVERRIDES, PlannerSettings

#: A quaternion whose norm is farther than this from 1 is refused (not normalised silently).
QUATERNION_TOLERANCE = 1e-3

#: The scene inputs' obstacles of one request (m, planning frame): called with the request's own
#: ``collision_objects`` and its ``ignore_obstacles_topic``, it returns the ``collision_objects``
#: topic's objects with the request's applied, and the reduced ``obstacle_cloud`` (only the
#: request's objects when it ignores the topics); raises ValueError naming a malformed object.
#: :meth:`trajga_ros.ros.requests.scene_inputs.SceneInputs.with_goal` is one.
SceneSnapshot = Callable[[Sequence[Any], bool], Obstacles]


def chain_config(settings: PlannerSettings, values: Mapping[str, Any], preset: str,
                 max_planning_time: float) -> GAConfig:
    """
    Return a chain request's GA settings: the chain planner's base, the GA parameters on top.

    The base is :data:`~trajga_ros.planning.joint_space.JOINT_SPACE_CONFIG` for the ``default``
    preset (as ``trajga plan CHAIN.yaml``), else the named preset; then the node's GA
    parameters that are set, its ``seed`` and the budget (the request's, else the node's
    ``max_planning_time``, s).

    :raises RequestRefused: INVALID_INPUT for an unknown preset, a bad budget, or GA parameters
        the base does not take.
    """
    request_config(settings, values, preset, max_planning_time)  # the same refusals
    name = preset.strip() or settings.preset
    base = JOINT_SPACE_CONFIG if name == 'default' else PRESETS[name]
    overrides = {key: values[key] for key, sentinel in GA_OVERRIDES.items()
                 if key in values and values[key] != sentinel}
    try:
        return base.with_overrides(max_planning_time=max_planning_time or
                                   settings.max_planning_time, seed=settings.ga.seed,
                                   **overrides)
    except ValueError as exc:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'the GA parameters do not fit the chain planner: {exc}') from None


def pick_joints(msg: JointState, names: Sequence[str], what: str,
                missing: Outcome) -> dict[str, float]:
    """
    Read the positions of ``names`` (rad or m) from a JointState by name, with every other joint.

    :param what: the message's name in a refusal, e.g. ``the latest joint_states``.
    :param missing: the outcome when a joint of ``names`` is not in it.
    :return: every named position of the message, by name.
    :raises RequestRefused: ``missing`` naming the absent joints; INVALID_INPUT for a message
        whose names and positions differ in number, a name given twice or a non-finite value.
    """
    given = list(msg.name)
    if len(given) != len(msg.position):
        raise RequestRefused(Outcome.INVALID_INPUT, f'{what} has {len(given)} names but '
                                                    f'{len(msg.position)} positions')
    twice = sorted({name for name in given if given.count(name) > 1})
    if twice:
        raise RequestRefused(Outcome.INVALID_INPUT, f'{what} names joint(s) {twice} twice')
    absent = [name for name in names if name not in given]
    if absent:
        raise RequestRefused(missing, f'{what} lacks the planned joint(s) {absent} (it has '
                                      f'{given}; planned: {list(names)})')
    values = dict(zip(given, (float(v) for v in msg.position)))
    bad = [name for name in names if not math.isfinite(values[name])]
    if bad:
        raise RequestRefused(Outcome.INVALID_INPUT, f'{what} has non-finite position(s) for '
                                                    f'{bad}')
    return values


def latest_joints(inputs: Snapshot, settings: PlannerSettings, names: Sequence[str],
                  why: str) -> dict[str, float]:
    """
    Read the latest ``joint_states`` by name, refusing a missing or old one (START_STATE_STALE).

    :param why: why the start is the arm's state, for the reason when there is none.
    """
    msg, age = inputs.joint_state, inputs.joint_state_age
    if msg is None:
        raise RequestRefused(Outcome.START_STATE_STALE,
                             f'no start: {why} and no joint_states message has been received')
    limit = settings.max_joint_state_age
    if limit > 0 and age is not None and age > limit:
        raise RequestRefused(Outcome.START_STATE_STALE,
                             f'the latest joint_states was received {age:.2f} s ago, longer '
                             f'than max_joint_state_age {limit:g} s: is the arm driver '
                             f'publishing?')
    return pick_joints(msg, names, 'the latest joint_states', Outcome.START_STATE_STALE)


def pose_goal(msg: PoseStamped, settings: PlannerSettings, position_only: bool) -> PoseGoal:
    """
    Read a ``tip_link`` pose goal in the planning frame (m; a unit quaternion x, y, z, w).

    :raises RequestRefused: INVALID_INPUT for another frame, a non-finite value or (unless
        ``position_only``) an orientation that is not a unit quaternion.
    """
    frame = msg.header.frame_id.strip().lstrip('/')
    if frame and frame != settings.frame_id:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'goal is in frame {frame!r} but the planner plans in '
                             f'{settings.frame_id!r} (there is no tf lookup: send poses in the '
                             f'planning frame)')
    p, o = msg.pose.position, msg.pose.orientation
    position = np.array([p.x, p.y, p.z], dtype=float)
    if not np.all(np.isfinite(position)):
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'goal has a non-finite position {position.tolist()}')
    if position_only:
        return PoseGoal(position)
    quaternion = np.array([o.x, o.y, o.z, o.w], dtype=float)
    norm = float(np.linalg.norm(quaternion))
    if not np.all(np.isfinite(quaternion)) or abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'goal orientation {quaternion.tolist()} is not a unit quaternion '
                             f'(norm {norm:.4g}); set position_only to ignore it')
    return PoseGoal(position, quaternion / norm)


def points_xyz(points: Sequence[Point], what: str) -> FloatArray:
    """
    Read point obstacles (m), shape ``(n, 3)``.

    :raises RequestRefused: INVALID_INPUT naming the first point with a NaN or inf.
    """
    xyz = np.array([[p.x, p.y, p.z] for p in points], dtype=float).reshape(-1, 3)
    bad = ~np.all(np.isfinite(xyz), axis=1)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise RequestRefused(Outcome.INVALID_INPUT, f'{what}: obstacle {i} has a non-finite '
                                                    f'value (NaN or inf): {xyz[i].tolist()}')
    return xyz


def topic_points(msg: PoseArray | None, settings: PlannerSettings) -> FloatArray:
    """Read the ``obstacles`` topic's positions (m), ``(n, 3)``; none received: none."""
    if msg is None:
        return np.zeros((0, 3))
    frame = msg.header.frame_id.strip().lstrip('/')
    if frame and frame != settings.frame_id:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'the obstacles are in frame {frame!r} but the planner plans in '
                             f'{settings.frame_id!r} (there is no tf lookup)')
    return points_xyz([pose.position for pose in msg.poses], 'obstacles')


def merge_obstacles(*sets: Obstacles) -> Obstacles:
    """Join obstacle sets (m) into one, kind by kind."""
    return Obstacles(**{f.name: np.concatenate([getattr(s, f.name) for s in sets])
                        for f in dataclasses.fields(Obstacles)})


def chain_obstacles(request: Request, msg: Any, inputs: Snapshot,
                    scene: SceneSnapshot | None = None) -> Obstacles:
    """
    Assemble a chain request's obstacles (m, planning frame): THE ONE PLACE THEY ARE JOINED.

    The request's ``obstacles`` points, plus the ``obstacles`` topic's positions unless
    ``ignore_obstacles_topic``, plus what ``scene`` returns for the request's own
    ``collision_objects`` (the topics' collision objects and point cloud with the request's
    objects applied, or the request's objects alone with ``ignore_obstacles_topic``). Without
    ``scene`` (a node without the scene inputs), a request that brings collision objects is
    refused rather than planned without them.

    :raises RequestRefused: INVALID_INPUT for a point, object or frame the planner cannot use.
    """
    sets = [Obstacles(points=points_xyz(msg.obstacles, 'goal obstacles'))]
    ignore = bool(msg.ignore_obstacles_topic)
    if not ignore:
        sets.append(Obstacles(points=topic_points(inputs.obstacles, request.settings)))
    objects = list(getattr(msg, 'collision_objects', ()))
    if scene is not None:
        try:
            sets.append(scene(objects, ignore))
        except ValueError as exc:
            raise RequestRefused(Outcome.INVALID_INPUT, str(exc)) from None
    elif objects:
        raise RequestRefused(Outcome.INVALID_INPUT, 'collision_objects were given, but this '
                             'planner has no scene inputs to read them')
    return merge_obstacles(*sets)


def read_chain_typed(request: Request, msg: Any, inputs: Snapshot, values: Mapping[str, Any],
                     arm: ChainArm, scene: SceneSnapshot | None = None) -> None:
    """
    Read an action goal or a ``compute_trajectory`` request for a chain (module docstring).

    Sets the request's ``chain`` (the arm, its held joints at their latest values), ``ga``,
    ``start_joints`` (rad or m, chain order), ``start_source``, ``start`` and ``target`` (tip
    positions, m, for the log), ``chain_obstacles`` and ``problem``.

    :raises RequestRefused: with the outcome and reason of a bad input.
    """
    settings = request.settings
    names = arm.joint_names
    request.ga = chain_config(settings, values, msg.preset, msg.max_planning_time)
    state = {} if inputs.joint_state is None else _all_positions(inputs.joint_state)
    if msg.start_joints.name and not msg.use_current_state:
        given = pick_joints(msg.start_joints, names, 'start_joints', Outcome.INVALID_INPUT)
        request.start_source = 'request'
        state.update(given)
    else:
        why = 'use_current_state is true' if msg.use_current_state else 'start_joints is empty'
        state.update(latest_joints(inputs, settings, names, why))
        request.start_source = 'joint_states'
    try:
        arm = arm.holding(state)
    except ValueError as exc:
        raise RequestRefused(Outcome.START_UNREACHABLE, f'a held joint: {exc}') from None
    request.chain = arm
    request.start_joints = np.array([state[name] for name in names], dtype=float)
    if msg.goal_joints.name:
        goal = pick_joints(msg.goal_joints, names, 'goal_joints', Outcome.INVALID_INPUT)
        target: Any = np.array([goal[name] for name in names], dtype=float)
        request.target = arm.robot.tip_position(target)
    else:
        target = pose_goal(msg.goal, settings, msg.position_only)
        request.target = target.position
    request.start = arm.robot.tip_position(request.start_joints)
    request.chain_obstacles = chain_obstacles(request, msg, inputs, scene)
    request.problem = chain_problem(request, target)


def chain_problem(request: Request, goal: Any) -> JointSpaceProblem:
    """
    Build the joint-space problem of a chain request from its start (``start_joints``).

    Clearance is the node's; the path sizes, velocity limits (the URDF's) and acceleration
    limits (the velocity limit in 0.5 s) are the chain planner's defaults.

    :raises RequestRefused: INVALID_INPUT when the core refuses a value.
    """
    try:
        return JointSpaceProblem(robot=request.chain.robot, obstacles=request.chain_obstacles,
                                 start=request.start_joints, goal=goal,
                                 clearance=request.settings.clearance)
    except ValueError as exc:
        raise RequestRefused(Outcome.INVALID_INPUT, str(exc)) from None


def restart_chain(request: Request, q_start: FloatArray) -> None:
    """Move a chain request's start to ``q_start`` (rad or m): where the arm's stop ends."""
    request.start_joints = np.asarray(q_start, dtype=float).copy()
    request.start = request.chain.robot.tip_position(request.start_joints)
    request.problem = chain_problem(request, request.problem.goal)


def _all_positions(msg: JointState) -> dict[str, float]:
    """Every finite position of a JointState by name (for the held joints)."""
    if len(msg.name) != len(msg.position):
        return {}
    return {name: float(value) for name, value in zip(msg.name, msg.position)
            if math.isfinite(value)}


def read_chain_pose(request: Request, goal: PoseStamped | None, inputs: Snapshot,
                    values: Mapping[str, Any], arm: ChainArm,
                    scene: SceneSnapshot | None = None) -> None:
    """
    Read a ``tip_link`` pose goal of ``plan``, ``plan_latest`` or ``auto_plan`` for a chain.

    From the arm's latest ``joint_states``, to ``goal`` with its orientation, among the
    ``obstacles`` topic (and ``scene``), with the node's GA settings: as
    :func:`read_chain_typed` reads such a typed request.

    :param goal: the goal pose (``plan``'s goal, the latest ``target_pose``); None: none
        received (INVALID_INPUT).
    :raises RequestRefused: with the outcome and reason of a bad input.
    """
    if goal is None:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             'no target: nothing has been received on target_pose')
    typed = SimpleNamespace(preset='', max_planning_time=0.0, use_current_state=True,
                            start_joints=JointState(), goal_joints=JointState(), goal=goal,
                            position_only=False, obstacles=[], ignore_obstacles_topic=False)
    read_chain_typed(request, typed, inputs, values, arm, scene)
