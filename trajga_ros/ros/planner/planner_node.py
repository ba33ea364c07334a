"""
The planner node ``trajga_planner``: plans on request in a worker thread, publishes the plan.

Interfaces (docs/ros.md): the input topics of :mod:`trajga_ros.ros.requests.inputs`
(``start_pose``, ``target_pose``, ``obstacles``, ``joint_states``) and ``robot_description``;
services ``plan`` (nav_msgs/GetPlan) and ``plan_latest`` (std_srvs/Trigger); the typed
interface of :mod:`trajga_ros.ros.planner.typed_interface` (action ``plan_trajectory``, service
``compute_trajectory``); the publishers of :mod:`trajga_ros.ros.planner.publishers`:
``joint_trajectory``, ``planned_path``, ``plan_status`` (every request's outcome, reason and
figures), ``planner_markers`` and ``/diagnostics`` (progress every :data:`PROGRESS_PERIOD` s
while the GA runs, the outcome when a request ends).

This module is the shell: every entry point goes through the one request path of
:mod:`trajga_ros.ros.planner.request_path` (a typed
:class:`~trajga_ros.ros.requests.request.Request`, refused at once when its inputs are bad, planned
by the worker thread, sent unless plan only, answered). The settings in force are the parameters
with the arm of ``robot_description`` on top (:mod:`trajga_ros.ros.planner.node_settings`).

Threads. The GA runs in one owned worker thread that the node starts, and stops and joins in
:meth:`PlannerNode.destroy_node`. A service callback or an action goal reads its request,
submits it and waits on the job's event with a bound (``max_planning_time`` plus
``ANSWER_GRACE``); a goal then follows its execution, waiting on an event too. They are in a
reentrant callback group, so a newer request gets a thread of the multi-threaded executor
while an older caller waits, and preempts it (the GA polls the cancel flag between generations;
the older caller is answered PREEMPTED). The subscriptions only store messages (and feed the
execution followed) in their own mutually exclusive group, and the watchdog timer has its own
group, so neither queues behind a waiting caller; the parameter services stay in the node's
default group. An exception while reading a request or planning it is answered
INTERNAL_ERROR, and the node goes on.
"""

from __future__ import annotations

from collections.abc import Callable
import sys
from typing import Any

from geometry_msgs.msg import PoseStamped
from nav_msgs.srv import GetPlan
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from trajga_ros import fast
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.serialize import summary_line
from trajga_ros.io.urdf import ArmDescription
from trajga_ros.planning import plan, PlanResult, warm
from trajga_ros.robot.chain.reach import reach_region
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.planner.arm_description import RobotDescriptionSubscriber
from trajga_ros.ros.planner.chain_input import ChainInput
from trajga_ros.ros.planner.node_settings import NodeSettings
from trajga_ros.ros.planner.request_path import RequestPath
from trajga_ros.ros.planner.typed_interface import TypedInterface
from trajga_ros.ros.requests.chain_request import read_chain_pose
from trajga_ros.ros.requests.inputs import Snapshot
from trajga_ros.ros.requests.progress import PROGRESS_PERIOD
from trajga_ros.ros.requests.request import read_get_plan, read_latest, Request, RequestRefused
from trajga_ros.ros.requests.scene_inputs import SceneInputs
from trajga_ros.ros.requests.worker import PlanFunction
from trajga_ros.ros.support.executor import ThreadedExecutor
from trajga_ros.ros.support.node_support import (
    declare_parameters,
    parameter_values,
    spin_node,
    watch_parameters,
)
from trajga_ros.ros.support.parameters import PLANNER_PARAMETERS, PlannerSettings

#: Threads of the executor: each caller waiting for its plan (or a goal following its
#: execution) holds one (a preempted caller is answered within a generation, so rarely more
#: than two wait at once); subscriptions, the watchdog and the parameter services must still
#: find a free one.
EXECUTOR_THREADS = 8
#: Period (s) of the watchdog timer.
WATCHDOG_PERIOD = 0.1
#: The watchdog cancels a plan this long (s) after its max_planning_time.
WATCHDOG_GRACE = 0.5


#: A failed chain plan's path: none.
_EMPTY = PlanResult(Outcome.NO_VALID_PATH, joint_path=np.zeros((0, 1)), ee_path=np.zeros((0, 3)))


def target_pose(inputs: Snapshot) -> PoseStamped | None:
    """Return the latest ``target_pose`` (a serial arm's ``plan_latest`` and ``auto_plan``)."""
    return inputs.target_pose


class PlannerNode(Node):
    """
    Plan collision-free trajectories of the two-link arm on request (see the module docstring).

    :param node_name: the node's name.
    :param plan_function: the planner run by the worker (default
        :func:`trajga_ros.planning.plan`; injectable for tests), called with the keywords
        ``should_stop`` and ``on_generation``.
    :param kwargs: passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``...).
    :raises ConfigurationError: when a parameter is refused; the error is logged first.
    """

    def __init__(self, node_name: str = 'trajga_planner', *,
                 plan_function: PlanFunction = plan, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._path: RequestPath | None = None
        self._typed: TypedInterface | None = None
        self._chain: ChainInput | None = None
        self._settings = NodeSettings(
            declare_parameters(self, PLANNER_PARAMETERS, PlannerSettings.from_values),
            parameter_values(self, PLANNER_PARAMETERS))
        watch_parameters(self, PLANNER_PARAMETERS, PlannerSettings.from_values,
                         self._apply_settings)
        self._path = path = RequestPath(self, lambda: self._settings.settings, plan_function,
                                        PROGRESS_PERIOD)
        # Before any subscription or service: no request waits for a compilation.
        self._load_kernels()

        # The subscriptions only store messages (a new target may submit an auto_plan; a joint
        # state feeds the execution being followed).
        inputs = MutuallyExclusiveCallbackGroup()
        path.inputs.subscribe(self, self._on_target_pose, inputs, path.executions.on_joint_state,
                              path.executions.on_obstacles)
        # A URDF that is not the two-link form is read as a serial arm, whose model is built
        # off the executor (chain_input); its SRDF comes on robot_description_semantic.
        self._chain = ChainInput(self, lambda: self.settings,
                                 lambda: self.settings.planning_joints, self._joint_positions,
                                 callback_group=inputs)
        # A URDF read after a parameter change is read with the new frame_id and tip_link.
        self._robot_description = RobotDescriptionSubscriber(
            self, base_frame=lambda: self.settings.frame_id,
            tip_link=lambda: self.settings.tip_link, on_arm=self._on_arm,
            callback_group=inputs, on_chain=self._chain.on_urdf)
        services = ReentrantCallbackGroup()
        self.create_service(GetPlan, 'plan', self._on_plan, callback_group=services)
        self.create_service(Trigger, 'plan_latest', self._on_plan_latest,
                            callback_group=services)
        self._typed = TypedInterface(self, path, lambda: self._settings.values, services,
                                     chain=self._chain)
        # collision_objects and obstacle_cloud (a serial arm's scene, in the planning frame):
        # every change wakes the replanning of an executing goal, as an obstacles message does.
        self._scene = SceneInputs(lambda: self.settings.frame_id, logger=self.get_logger(),
                                  region=self._cloud_region, on_change=lambda version, received:
                                  path.executions.on_obstacles(None, received))
        self._scene.subscribe(self)
        self._typed.scene = self._scene.with_goal
        path.chain_markers = path.outputs.publish_chain_markers
        self.create_timer(WATCHDOG_PERIOD, self._on_watchdog,
                          callback_group=MutuallyExclusiveCallbackGroup())
        path.worker.start()
        self.get_logger().info(f'ready: {self.settings.describe()}')

    def _load_kernels(self) -> None:
        """Load the compiled kernels (on a fresh machine: compile them, once) and say how."""
        log = self.get_logger()
        # A node that cannot load its kernels still serves (slower), and says why once.
        if fast.choose(log.warning) is not fast.Backend.COMPILED:
            log.warning(f'planning with the {fast.status()}, several times slower')
            return
        seconds = warm.warm_up(log=log.info)
        log.info(f'compiled kernels ready in {seconds:.2f} s')

    @property
    def settings(self) -> PlannerSettings:
        """The validated parameters in force (with the arm of robot_description, if any)."""
        return self._settings.settings

    @property
    def arm_summary(self) -> str:
        """Which arm is planned for, in one line (the heartbeat's ``arm``)."""
        chain = self._chain.describe() if self._chain is not None else ''
        if chain:
            return f'serial arm {chain}'
        return (f'two-link arm: joints {list(self.settings.joint_names)}, L = '
                f'{self.settings.arm.link_lengths.tolist()} m, tip {self.settings.tip_link!r}')

    @property
    def chain_arm(self) -> Any:
        """The serial arm planned for when its model is ready (a ``ChainArm``), else None."""
        return self._chain.arm if self._chain is not None and self._chain.active else None

    def _cloud_region(self) -> Any:
        """
        Return the ball (centre, radius, m) beyond which no cloud point can touch the arm.

        None (the whole cloud is kept) while no serial arm is ready: the two-link arm takes no
        cloud. Cloud points outside it are dropped before the reduction.
        """
        arm = self.chain_arm
        if arm is None:
            return None
        return reach_region(arm.robot, self.settings.clearance)

    def _joint_positions(self) -> dict[str, float]:
        """Return the latest joint_states positions by name (rad or m); empty without one."""
        msg = self._path.inputs.snapshot().joint_state if self._path is not None else None
        if msg is None or len(msg.name) != len(msg.position):
            return {}
        return {name: float(value) for name, value in zip(msg.name, msg.position)}

    def _or_chain(self, read: Any, goal: Callable[[Snapshot], PoseStamped | None]) -> Any:
        """
        Read a ``plan``, ``plan_latest`` or ``auto_plan`` request for the arm planned for.

        The two-link arm: with ``read``. A serial arm: as a ``tip_link`` pose goal (``goal`` of
        the inputs, orientation counted) from the arm's joint_states.
        """
        def either(call: Request, inputs: Snapshot) -> None:
            if not self._chain.active:
                read(call, inputs)
                return
            read_chain_pose(call, goal(inputs), inputs, self._settings.values,
                            self._chain.arm_for_request(), self._typed.scene)
        return either

    @property
    def planning(self) -> bool:
        """True while the worker thread runs a plan."""
        return self._path is not None and self._path.worker.running is not None

    @property
    def replan_events(self) -> list[Any]:
        """Return the latest stops of replanning goals (``replan_stop.ReplanEvent``)."""
        return list(self._typed.replan_events) if self._typed is not None else []

    def _apply_settings(self, settings: PlannerSettings, parameters: list[Parameter]) -> None:
        _, warning = self._settings.set_parameters(
            settings, parameter_values(self, PLANNER_PARAMETERS))
        changed = ', '.join(f'{p.name}={p.value!r}' for p in parameters)
        self.get_logger().info(f'parameters changed, used from the next request: {changed}')
        if warning:
            self.get_logger().warning(warning)
        chain = {'frame_id', 'tip_link', 'planning_joints'} & {p.name for p in parameters}
        if chain and self._chain.active:
            self._chain.reload(f'parameters {sorted(chain)} changed')

    def _on_arm(self, description: ArmDescription) -> None:
        """Plan with the arm of robot_description from the next request on."""
        try:
            settings = self._settings.set_arm(description)
        except ValueError as exc:
            self.get_logger().warning(f'robot_description cannot be used ({exc}): keeping the '
                                      f'arm from {self.settings.geometry_source}')
            return
        if self._chain.active:
            self.get_logger().info('robot_description: a two-link arm replaces the serial arm')
        self._chain.drop()
        self.get_logger().info(f'arm from {settings.geometry_source}: {settings.describe()}')

    # --- entry points -------------------------------------------------------------------------

    def _on_target_pose(self, msg: PoseStamped) -> None:
        if self.settings.auto_plan:
            self._path.handle('auto_plan', self._or_chain(read_latest, target_pose),
                              wait=False)

    def _on_plan(self, request: GetPlan.Request, response: GetPlan.Response
                 ) -> GetPlan.Response:
        """Plan from ``start`` (the arm's state when its frame_id is empty) to ``goal``."""
        def read(call: Request, inputs: Snapshot) -> None:
            read_get_plan(call, request.goal, request.start, inputs)

        def goal(inputs: Snapshot) -> PoseStamped:
            if request.start.header.frame_id.strip():
                raise RequestRefused(Outcome.INVALID_INPUT, 'a serial arm starts from its '
                                     "joint_states: leave start's frame_id empty")
            return request.goal

        call, result = self._path.handle('plan', self._or_chain(read, goal),
                                         stamp=request.goal.header.stamp)
        succeeded = result.outcome is Outcome.SUCCEEDED
        if call.chain is not None:
            response.plan = call.tip_path(result if succeeded else _EMPTY,
                                          self.get_clock().now().to_msg())
            return response
        response.plan = conversions.ee_path_to_path(
            result.ee_path if succeeded else np.zeros((0, 2)), call.settings.frame_id,
            self.get_clock().now().to_msg(), result.joint_path.sum(axis=1) if succeeded else None)
        return response

    def _on_plan_latest(self, request: Trigger.Request, response: Trigger.Response
                        ) -> Trigger.Response:
        """Plan from the latest start (or the arm's state) to the latest target."""
        call, result = self._path.handle('plan_latest',
                                         self._or_chain(read_latest, target_pose))
        response.success = result.outcome is Outcome.SUCCEEDED
        response.message = f'{summary_line(result)} [request {call.number}]'
        return response

    def _on_watchdog(self) -> None:
        self._path.draw_pending()  # a serial arm's picture, once planner_markers is subscribed
        job = self._path.worker.enforce_deadline(WATCHDOG_GRACE)
        if job is not None:
            self.get_logger().warning(
                f'request {job.number}: still planning {WATCHDOG_GRACE:g} s past '
                f'max_planning_time {job.request.config.max_planning_time:g} s: cancelled by '
                f'the watchdog')

    # --- lifecycle ----------------------------------------------------------------------------

    def stop_planning(self, timeout: float = 10.0) -> None:
        """Cancel every plan and execution followed (answered PREEMPTED); join the worker."""
        if self._path is not None and not self._path.stop(timeout):
            self.get_logger().error(f'the planning thread did not end within {timeout:g} s')

    def destroy_node(self) -> None:
        """Stop and join the worker thread, then destroy the node."""
        self.stop_planning()
        if getattr(self, '_chain', None) is not None:
            self._chain.stop()
        if self._typed is not None:
            self._typed.destroy()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """
    Run the planner node until interrupted (the ``planner_node`` executable).

    :param args: command-line arguments (default: ``sys.argv``), e.g. ``--ros-args
        --params-file config/planner.yaml``.
    :return: the exit status: 0, or 1 when a parameter was refused at start-up.
    """
    # Service callbacks wait for their plan, so they need threads of their own (see
    # EXECUTOR_THREADS); ThreadedExecutor is rclpy's MultiThreadedExecutor without its
    # duplicate dispatch (ros2/rclpy#1452), which delays callbacks by seconds here.
    return spin_node(PlannerNode, args, lambda: ThreadedExecutor(EXECUTOR_THREADS))


if __name__ == '__main__':
    sys.exit(main())
