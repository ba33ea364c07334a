"""
The planning problem: an arm, a scene, the two ends, and the options of the search.

The options are the objective's weight ``mu`` (eq. 6), the path space searched (``k`` interior
points, ``m`` steps), the margins (``path_tolerance`` while the GA scores coarse paths,
``execution_margin`` in the final dense check, ``dense_factor``; both scale with the arm's
reach), the search box of the
interior points and the trajectory's joint limits. The GA's own settings, with the time budget,
are :class:`trajga_ros.ga.GAConfig`. Every value is checked by :mod:`trajga_ros.core.validate`;
whether the ends are usable is not a matter of validation but an outcome
(:func:`check_endpoint`).

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core import validate
from trajga_ros.core.objective import joint_weights
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import per_joint_limits
from trajga_ros.robot.two_link.collision import in_collision, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

FloatArray = NDArray[np.float64]

#: Extra distance from the obstacles in the final, dense check, as a fraction of the arm's reach
#: ``L1 + L2`` (1 mm for the paper's 2 m arm). A controller interpolates between the
#: trajectory's points with splines, not straight lines: on the paper's cases that strays up to
#: 0.5 mm (end-effector) from the checked polyline; this margin covers it. A fixed length would
#: be 10 % of the reach of an arm of 1 cm links.
EXECUTION_MARGIN_FRACTION = 5e-4
#: The default ``path_tolerance``, as a fraction of the reach (2 mm for the paper's arm).
PATH_TOLERANCE_FRACTION = 1e-3
#: How far (as a fraction of the reach) ``start_joints`` may put the end-effector from ``start``.
START_JOINTS_TOLERANCE = 1e-6


@dataclass(frozen=True)
class PlanningProblem:
    """
    One planning request: an arm, a scene, a start and a target for the end-effector.

    :param arm: the arm model.
    :param scene: point obstacles and clearance.
    :param start: end-effector start (m), shape ``(2,)``; NaN or infinite values are accepted
        here and reported by the planner as :attr:`Outcome.INVALID_INPUT`.
    :param target: end-effector target (m), shape ``(2,)``; likewise.
    :param mu: weight of joint 1 in ``T`` (eq. 6), ``0 <= mu <= 1``.
    :param interior_points: number ``k >= 0`` of interior points searched.
    :param steps: number ``m >= 1`` of steps the GA samples along a path.
    :param dense_factor: the reported path has ``steps * dense_factor`` steps (``>= 1``).
    :param path_tolerance: extra distance (m, ``>= 0``) from obstacles while the GA scores
        coarse paths, so that the dense path reported later still keeps
        :attr:`execution_margin`; default (None): :data:`PATH_TOLERANCE_FRACTION` of the reach.
    :param max_velocity: joint velocity limits (rad/s) for the trajectory: one for all joints
        or one per joint, positive.
    :param max_acceleration: joint acceleration limits (rad/s^2) for the trajectory, likewise.
    :param search_bounds: ``[[x_min, x_max], [y_min, y_max]]`` (m) of the interior points
        (eq. 5's Min and Max); default: the bounding box of the reachable workspace.
    :param start_joints: the arm's joint angles (rad) at the start, when known (e.g. from
        ``joint_states``): plans then start there. Default (None): the planner chooses among
        the configurations that reach ``start`` (:meth:`TwoLinkArm.representatives`: a joint 1
        whose range spans more than a turn reaches it in several ways). NaN is accepted here
        and reported as :attr:`Outcome.INVALID_INPUT`, like a start that does not match.
    """

    arm: TwoLinkArm
    scene: Scene
    start: FloatArray
    target: FloatArray
    mu: float = 0.5
    interior_points: int = 2
    steps: int = 40
    dense_factor: int = 4
    path_tolerance: float | None = None
    max_velocity: FloatArray = field(default_factory=lambda: np.array([1.0, 1.0]))
    max_acceleration: FloatArray = field(default_factory=lambda: np.array([2.0, 2.0]))
    search_bounds: FloatArray | None = None
    start_joints: FloatArray | None = None

    def __post_init__(self) -> None:
        checked = {}
        for name in ('start', 'target'):
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                value = value.reshape(-1)
            checked[name] = validate.pair(value, name, finite=False)
        checked['mu'] = float(joint_weights(self.mu, self.arm.dof)[0])
        checked['interior_points'] = validate.integer(self.interior_points, 'interior_points',
                                                      low=0)
        checked['steps'] = validate.integer(self.steps, 'steps', low=1)
        checked['dense_factor'] = validate.integer(self.dense_factor, 'dense_factor', low=1)
        checked['path_tolerance'] = PATH_TOLERANCE_FRACTION * self.arm.outer_radius \
            if self.path_tolerance is None \
            else validate.non_negative(self.path_tolerance, 'path_tolerance')
        for name in ('max_velocity', 'max_acceleration'):
            checked[name] = per_joint_limits(getattr(self, name), self.arm.dof, name)
        if self.search_bounds is not None:
            checked['search_bounds'] = validate.ordered_pairs(
                self.search_bounds, 'search_bounds', 2, '[[x_min, x_max], [y_min, y_max]] (m)')
        if self.start_joints is not None:
            value = self.start_joints
            checked['start_joints'] = validate.pair(
                value.reshape(-1) if isinstance(value, np.ndarray) else value, 'start_joints',
                finite=False)
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def execution_margin(self) -> float:
        """Extra distance (m) the final dense check keeps: a fraction of the reach."""
        return EXECUTION_MARGIN_FRACTION * self.arm.outer_radius

    @property
    def endpoint_margin(self) -> float:
        """Extra distance (m) an end must keep: no accepted path could leave a closer one."""
        return max(self.path_tolerance, self.execution_margin)


def check_endpoint(arm: TwoLinkArm, scene: Scene, xy: FloatArray, which: str,
                   margin: float = 0.0) -> tuple[Outcome, str, FloatArray | None]:
    """
    Check a start or target: finite, reachable within the limits, not in collision.

    :param which: ``'start'`` or ``'target'`` (names the outcome and the message).
    :param margin: extra distance (m) the planner keeps beyond the clearance: an end closer
        than that could never be left or reached by a path the planner accepts.
    :return: ``(outcome, reason, joint angles)``; the outcome is SUCCEEDED when valid.
    """
    is_start = which == 'start'
    if not np.all(np.isfinite(xy)):
        return Outcome.INVALID_INPUT, f'{which} {xy.tolist()} is not finite', None
    q = arm.inverse(xy)
    unreachable = Outcome.START_UNREACHABLE if is_start else Outcome.GOAL_UNREACHABLE
    radius = float(np.hypot(*xy))
    if np.isnan(q).any():
        return unreachable, (f'{which} ({xy[0]:.3f}, {xy[1]:.3f}) is {radius:.3f} m from the '
                             f'base, outside the reachable annulus [{arm.inner_radius:.3f}, '
                             f'{arm.outer_radius:.3f}] m'), None
    if not arm.within_limits(q):
        return unreachable, (f'{which} ({xy[0]:.3f}, {xy[1]:.3f}) needs joint angles '
                             f'{np.degrees(q).round(1).tolist()} deg, outside the joint '
                             f'limits'), None
    if in_collision(q, arm.link_lengths, Scene(scene.obstacles, scene.clearance + margin)):
        outcome = Outcome.START_IN_COLLISION if is_start else Outcome.GOAL_IN_COLLISION
        extra = f' plus the planning margin {margin * 1000:.3g} mm' if margin else ''
        return outcome, (f'{which} ({xy[0]:.3f}, {xy[1]:.3f}) puts the arm within the '
                         f'clearance {scene.clearance:.3f} m{extra} of an obstacle'), None
    return Outcome.SUCCEEDED, '', q


def end_configurations(problem: PlanningProblem
                       ) -> tuple[Outcome, str, FloatArray, FloatArray]:
    """
    Check both ends and list the configurations a plan may start and end at.

    Each end is checked by :func:`check_endpoint` with :attr:`PlanningProblem.endpoint_margin`;
    every turn of joint 1 that reaches it inside the limits is a candidate
    (:meth:`TwoLinkArm.representatives`), except that ``start_joints``, when given, is the
    start.

    :return: ``(outcome, reason, starts (s, 2), targets (t, 2))``, the outcome SUCCEEDED when
        both ends are usable (then ``s, t >= 1``).
    """
    arm, none = problem.arm, np.zeros((0, 2))
    found = []
    for which, xy in (('start', problem.start), ('target', problem.target)):
        outcome, reason, q = check_endpoint(arm, problem.scene, xy, which,
                                            problem.endpoint_margin)
        if outcome is not Outcome.SUCCEEDED:
            return outcome, reason, none, none
        found.append(arm.representatives(q))
    joints = problem.start_joints
    if joints is not None:
        if not np.all(np.isfinite(joints)):
            return Outcome.INVALID_INPUT, f'start_joints {joints.tolist()} is not finite', \
                none, none
        shown = np.degrees(joints).round(3).tolist()
        if not arm.within_limits(joints):
            return Outcome.START_UNREACHABLE, (f'start_joints {shown} deg is outside the joint '
                                               f'limits'), none, none
        offset = float(np.linalg.norm(arm.forward(joints) - problem.start))
        if offset > START_JOINTS_TOLERANCE * arm.outer_radius:
            return Outcome.INVALID_INPUT, (f'start_joints {shown} deg puts the end-effector '
                                           f'{offset:.3g} m from the start'), none, none
        branch = arm.inverse(problem.start)[1]
        if abs(joints[1] - branch) > 1e-6:
            return Outcome.START_UNREACHABLE, (f'start_joints {shown} deg is not on the '
                                               f'elbow-{arm.elbow} branch the planner uses'), \
                none, none
        found[0] = _closest(arm.representatives(joints), joints)
    return Outcome.SUCCEEDED, '', found[0], found[1]


def _closest(candidates: FloatArray, q: FloatArray) -> FloatArray:
    """Pick the candidate nearest ``q`` (the snapped copy of ``q`` itself), shape ``(1, 2)``."""
    return candidates[[int(np.argmin(np.abs(candidates - q).sum(axis=1)))]]
