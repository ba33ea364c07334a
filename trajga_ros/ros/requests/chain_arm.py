"""
A serial arm of ``robot_description`` the node plans for: its URDF, its chain, its robot model.

Any chain from the planning frame to ``tip_link`` that is not the planar two-link form
(:mod:`trajga_ros.io.urdf`) is planned as a :class:`~trajga_ros.robot.chain.robot.ChainRobot`
(docs/ros.md, "Serial arms"). Reading a URDF is split in two: :func:`read_chain` parses it and
cuts the chain (milliseconds; a URDF without such a chain is refused here, with the reason), and
:func:`build_arm` covers its collision geometry with spheres, which the first time for a new
mesh set takes ~100-200 s (cached on disk afterwards, :mod:`trajga_ros.robot.chain.cache`): the
node runs it off its executor threads. Movable joints that are not planned are *held*: the
model is built with their values (from ``joint_states``, else 0); :meth:`ChainArm.holding`
rebuilds it for other values from the cached coverings. No rclpy here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
import math

from trajga_ros.robot.chain import cache, collision, model, urdf
from trajga_ros.robot.chain.robot import ChainRobot

#: Held joint values (rad or m) closer than this to the model's need no rebuild.
HELD_TOLERANCE = 1e-6
#: Arms for other held values kept per arm (:meth:`ChainArm.holding`).
VARIANTS_KEPT = 4


@dataclass(frozen=True)
class ChainSource:
    """
    A URDF (and SRDF) read far enough to know its chain, before the robot model is built.

    :ivar description: the parsed URDF.
    :ivar chain: its chain ``base_link -> tip_link`` (held joints at 0).
    :ivar disabled: the SRDF's disabled self-collision pairs (empty without an SRDF).
    :ivar planning_joints: the planned joints asked for (empty: every movable joint).
    :ivar srdf_given: True when an SRDF was applied.
    """

    description: urdf.Description
    chain: model.ChainModel
    disabled: frozenset[frozenset[str]]
    planning_joints: tuple[str, ...]
    srdf_given: bool

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The planned joints, in chain order."""
        return self.chain.joint_names

    @property
    def held_joints(self) -> tuple[str, ...]:
        """Movable joints of the URDF that are not planned (held at a value), in file order."""
        planned = set(self.chain.joint_names)
        return tuple(name for name, joint in self.description.joints.items()
                     if joint.kind in urdf.MOVABLE and name not in planned)

    def summary(self) -> str:
        """One line for the log and the heartbeat: name, joints, tip."""
        srdf = ', SRDF applied' if self.srdf_given else ', no SRDF'
        return (f'{self.chain.name}: {len(self.joint_names)} joints '
                f'[{", ".join(self.joint_names)}] from {self.chain.base_link!r} to '
                f'{self.chain.tip_link!r}{srdf}')


def xml_text(text: str, what: str) -> str:
    """
    Check that a message's text is XML, never a file name (the readers take a path too).

    :raises trajga_ros.robot.chain.urdf.URDFError: naming ``what`` when it does not start
        with ``<``.
    """
    if not text.lstrip().startswith('<'):
        raise urdf.URDFError(f'{what} is not XML (it does not start with "<")')
    return text


def read_chain(xml: str, base_link: str, tip_link: str,
               planning_joints: Sequence[str] = (), srdf: str | None = None) -> ChainSource:
    """
    Parse a URDF (an XML string; mesh names ``file://``, ``package://`` or absolute) and its chain.

    :param base_link: the planning frame (the node's ``frame_id``).
    :param tip_link: the end effector.
    :param planning_joints: the planned joints; empty for every movable joint on the chain.
    :param srdf: the SRDF's XML, or None.
    :raises trajga_ros.robot.chain.urdf.URDFError: (a ValueError) with the reason: not XML,
        no chain to ``tip_link``, a floating or planar joint on it, an unknown planned joint,
        an SRDF that is not XML.
    """
    description = urdf.read_urdf(xml_text(xml, 'robot_description'))
    joints = tuple(planning_joints)
    chain = model.build(description, base_link, tip_link, list(joints) or None, {}, set())
    disabled = frozenset(urdf.read_srdf_disabled(
        None if srdf is None else xml_text(srdf, 'robot_description_semantic')))
    return ChainSource(description, chain, disabled, joints, srdf is not None)


@dataclass(frozen=True)
class ChainArm:
    """
    A chain ready to plan for: where it came from, the values it holds, its robot model.

    :ivar source: the URDF read (:func:`read_chain`).
    :ivar robot: the robot model, built with :attr:`held`.
    :ivar held: the values (rad or m) of the held joints given when it was built, by name
        (others at 0, mimic joints following their source).
    """

    source: ChainSource
    robot: ChainRobot
    held: Mapping[str, float] = field(default_factory=dict)
    #: The arms rebuilt from this one for other held values (the last :data:`VARIANTS_KEPT`).
    variants: dict[tuple, ChainArm] = field(default_factory=dict, compare=False, repr=False)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The planned joints, in chain order (the trajectory's columns)."""
        return self.robot.joint_names

    def summary(self) -> str:
        """One line: the robot's name, planned joints and tip (:meth:`ChainSource.summary`)."""
        return self.source.summary()

    def holding(self, values: Mapping[str, float]) -> ChainArm:
        """
        Return this arm with its held joints at ``values`` (rad or m), rebuilt when they differ.

        :param values: values of held joints by name (others are held at 0); names that are not
            held joints of this URDF are ignored.
        :raises trajga_ros.robot.chain.urdf.URDFError: when a value is outside its joint's limits.
        """
        wanted = held_values(self.source, values)
        names = set(wanted) | set(self.held)  # a joint not given is held at 0
        if all(math.isclose(wanted.get(name, 0.0), self.held.get(name, 0.0),
                            abs_tol=HELD_TOLERANCE) for name in names):
            return self
        # Rebuilding costs 0.1-1 s (the coverings come from the disk cache): keep a few.
        key = tuple(sorted((name, round(value / HELD_TOLERANCE))
                           for name, value in wanted.items()))
        arm = self.variants.get(key)
        if arm is None:
            arm = build_arm(self.source, wanted)
            if len(self.variants) >= VARIANTS_KEPT:
                self.variants.pop(next(iter(self.variants)))
            self.variants[key] = arm
        return arm


def held_values(source: ChainSource, values: Mapping[str, float]) -> dict[str, float]:
    """
    Pick the values (rad or m) of a source's held joints from ``values`` (e.g. joint_states).

    Mimic joints are left out: they follow their source joint.
    """
    joints = source.description.joints
    return {name: float(values[name]) for name in source.held_joints
            if name in values and joints[name].mimic is None}


def build_arm(source: ChainSource, held: Mapping[str, float] | None = None,
              compiled: bool | None = None) -> ChainArm:
    """
    Build the robot model of a chain: its covering (slow the first time: see the module).

    :param held: values (rad or m) of held joints, by name (others at 0).
    :param compiled: use the compiled kernels (None: when they are available).
    :raises trajga_ros.robot.chain.urdf.URDFError: a held value outside its limits, a mesh file
        that cannot be read.
    :raises OSError: when a mesh file cannot be opened.
    """
    held = dict(held or {})
    chain = model.build(source.description, source.chain.base_link, source.chain.tip_link,
                        list(source.planning_joints) or None, held, set(source.disabled))
    covers = [cache.cover_link(part, cache.MAX_SPHERES) for part in chain.links]
    robot = ChainRobot(chain, collision.build(chain, covers), compiled)
    return ChainArm(source, robot, held)
