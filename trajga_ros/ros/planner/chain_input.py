"""
The planner node's serial arm: a chain URDF of ``robot_description``, its SRDF, its model.

``robot_description`` URDFs that are not the planar two-link form
(:mod:`trajga_ros.ros.planner.arm_description`) come here: one with a serial chain from
``frame_id`` to ``tip_link`` is read at once
(:func:`~trajga_ros.ros.requests.chain_arm.read_chain`, with ``planning_joints``) and its
model built in the background
(:class:`~trajga_ros.ros.planner.chain_loader.ChainLoader`); from then on the node plans for
it, and refuses its requests until the model is ready. One without such a chain is refused
with the reason and the arm in use stays. ``robot_description_semantic`` (std_msgs/String, an
SRDF, reliable + transient_local as MoveIt publishes it) gives the disabled self-collision
pairs; an SRDF after the URDF rebuilds the model. A two-link URDF later takes over again
(:meth:`ChainInput.drop`). The log says which arm is planned for; :meth:`ChainInput.describe`
is the heartbeat's ``arm``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
import threading

from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from std_msgs.msg import String
from trajga_ros.core.outcome import Outcome
from trajga_ros.robot.chain.urdf import read_srdf_disabled
from trajga_ros.ros.planner.chain_loader import ChainLoader
from trajga_ros.ros.requests.chain_arm import ChainArm, ChainSource, read_chain, xml_text
from trajga_ros.ros.requests.request import RequestRefused
from trajga_ros.ros.support.node_support import LATCHED_QOS
from trajga_ros.ros.support.parameters import PlannerSettings

#: The SRDF's topic (relative), MoveIt's name.
SEMANTIC_TOPIC = 'robot_description_semantic'


class ChainInput:
    """
    Hold the node's serial arm, if it plans for one (see the module docstring).

    :param node: the planner node (its logger; the SRDF subscription).
    :param settings: returns the settings in force (``frame_id``, ``tip_link``).
    :param planning_joints: returns the ``planning_joints`` parameter.
    :param held: returns the latest ``joint_states`` positions by name (rad or m).
    :param callback_group: the SRDF subscription's group.
    """

    def __init__(self, node: Node, settings: Callable[[], PlannerSettings],
                 planning_joints: Callable[[], Sequence[str]],
                 held: Callable[[], Mapping[str, float]],
                 callback_group: CallbackGroup | None = None) -> None:
        self._log = node.get_logger()
        self._settings = settings
        self._planning_joints = planning_joints
        self._lock = threading.Lock()
        self._active = False
        self._urdf: str | None = None
        self._srdf: str | None = None
        #: URDFs (or SRDFs) refused, and chain models that could not be built.
        self.refused = 0
        #: Chain models built.
        self.built = 0
        self._loader = ChainLoader(self._on_ready, self._on_failed, held)
        self.subscription = node.create_subscription(
            String, SEMANTIC_TOPIC, self._on_srdf, LATCHED_QOS, callback_group=callback_group)

    @property
    def active(self) -> bool:
        """True while the node plans for a chain (its model may still be being built)."""
        with self._lock:
            return self._active

    @property
    def arm(self) -> ChainArm | None:
        """The chain's model when it is ready (and not being rebuilt), else None."""
        return None if self._loader.pending is not None else self._loader.arm

    def describe(self) -> str:
        """Say which chain is planned for and whether it is ready ('' for the two-link arm)."""
        if not self.active:
            return ''
        pending = self._loader.pending
        if pending is not None:
            return f'{pending.summary()} (building its collision model)'
        arm = self._loader.arm
        return '' if arm is None else arm.summary()

    def arm_for_request(self) -> ChainArm:
        """
        Return the chain to plan a request for.

        :raises RequestRefused: INVALID_INPUT while its model is being built.
        """
        pending = self._loader.pending
        if pending is not None:
            raise RequestRefused(Outcome.INVALID_INPUT,
                                 f'the robot model of robot_description ({pending.summary()}) '
                                 f'is still being built (covering its collision meshes, up to '
                                 f'a few minutes the first time for a new mesh set): try '
                                 f'again when the log or the heartbeat says it is ready')
        arm = self._loader.arm
        if arm is None:
            raise RequestRefused(Outcome.INVALID_INPUT, 'no serial arm is ready to plan for')
        return arm

    def on_urdf(self, xml: str, not_two_link: str) -> None:
        """Read a URDF that is not the two-link form as a chain; refuse it with the reason."""
        settings = self._settings()
        try:
            source = read_chain(xml, settings.frame_id, settings.tip_link,
                                tuple(self._planning_joints()), self._srdf)
        except ValueError as exc:
            self._log.error(f'robot_description: URDF refused, keeping the arm in use: it is '
                            f'not the planar two-link form ({not_two_link}) and not a serial '
                            f'chain the planner can use: {exc}')
            self.refused += 1
            return
        with self._lock:
            self._urdf, self._active = xml, True
        self._start(source, 'robot_description')

    def reload(self, why: str) -> None:
        """Read the chain URDF in use again (``frame_id``, ``tip_link`` or joints changed)."""
        with self._lock:
            urdf, srdf = self._urdf, self._srdf
        if urdf is None:
            return
        settings = self._settings()
        try:
            source = read_chain(urdf, settings.frame_id, settings.tip_link,
                                tuple(self._planning_joints()), srdf)
        except ValueError as exc:
            self._log.error(f'{why}: the serial arm cannot be read with it ({exc}): keeping '
                            f'the arm in use')
            self.refused += 1
            return
        self._start(source, why)

    def drop(self) -> None:
        """Forget the chain: a two-link URDF took over."""
        with self._lock:
            self._active, self._urdf = False, None
        self._loader.drop()

    def stop(self) -> None:
        """Drop a build still running (the node is being destroyed)."""
        self._loader.stop()

    def _start(self, source: ChainSource, why: str) -> None:
        self._log.info(f'{why}: serial arm {source.summary()}, held joints '
                       f'{list(source.held_joints)}: building its collision model (from the '
                       f'covering cache, or a few minutes the first time for a new mesh set); '
                       f'its requests are refused until it is ready')
        self._loader.load(source)

    def _on_srdf(self, msg: String) -> None:
        try:
            read_srdf_disabled(xml_text(msg.data, SEMANTIC_TOPIC))
        except ValueError as exc:
            self._log.error(f'{SEMANTIC_TOPIC}: SRDF refused, keeping the one in use: {exc}')
            self.refused += 1
            return
        with self._lock:
            self._srdf, urdf = msg.data, self._urdf
        if urdf is None:
            self._log.info(f'{SEMANTIC_TOPIC}: SRDF received: applied to the next chain URDF')
            return
        settings = self._settings()
        try:
            source = read_chain(urdf, settings.frame_id, settings.tip_link,
                                tuple(self._planning_joints()), msg.data)
        except ValueError as exc:
            self._log.error(f'{SEMANTIC_TOPIC}: the chain cannot be rebuilt with it ({exc}): '
                            f'keeping the arm in use')
            return
        self._start(source, f'{SEMANTIC_TOPIC}: SRDF received')

    def _on_ready(self, arm: ChainArm, seconds: float) -> None:
        self._log.info(f'planning for the serial arm {arm.summary()} (collision model of '
                       f'{len(arm.robot.spheres.radii)} spheres built in {seconds:.1f} s)')
        self.built += 1

    def _on_failed(self, source: ChainSource, reason: str) -> None:
        previous = self._loader.arm
        with self._lock:
            if previous is None:
                self._active, self._urdf = False, None
        keeping = previous.summary() if previous is not None else 'the two-link arm in use'
        self._log.error(f'robot_description: the model of {source.summary()} could not be '
                        f'built, keeping {keeping}: {reason}')
        self.refused += 1
