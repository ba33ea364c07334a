"""
What the package's nodes share: the QoS of their interfaces, parameters, ``main()``.

One definition of each QoS keeps a publisher and its subscribers compatible by construction
(the planner's ``joint_trajectory`` and the fake arm's subscription, latched inputs and their
readers). Parameter loading and changes (validated into settings before they are accepted) and
the Jazzy ``main()`` shape (init, spin, Ctrl-C, destroy, try_shutdown) are the same for every
node, with one exit status for refused parameters and for a missing run-time package
(:mod:`trajga_ros.ros.dependencies`: one line naming it, before the node is built).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol, TypeVar

from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajga_ros.ros import dependencies

#: Reliable and volatile: commands (a late joiner must never replay an old plan), inputs (any
#: publisher matches), joint states like joint_state_broadcaster's, diagnostics like
#: diagnostic_updater's. A depth of 10 keeps a burst from displacing an undelivered message.
RELIABLE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
#: Latched: a late subscriber gets the last message (like a map).
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


class ConfigurationError(ValueError):
    """The node's parameters cannot be used; the node refuses to start."""


class ParameterSpecLike(Protocol):
    """What :func:`declare_parameters` needs of a parameter specification."""

    name: str
    default: Any

    def descriptor(self) -> Any:
        """Return the ParameterDescriptor (description, ranges)."""


SettingsT = TypeVar('SettingsT')


def parameter_values(node: Node, specs: Sequence[ParameterSpecLike]) -> dict[str, Any]:
    """Return the current value of every declared parameter, by name."""
    return {spec.name: node.get_parameter(spec.name).value for spec in specs}


def declare_parameters(node: Node, specs: Sequence[ParameterSpecLike],
                       settings: Callable[[dict[str, Any]], SettingsT]) -> SettingsT:
    """
    Declare every parameter with its descriptor and validate their values into settings.

    :param node: the node, just constructed.
    :param specs: the parameter specifications.
    :param settings: builds the settings from the values; raises ValueError on a bad one.
    :return: the validated settings.
    :raises ConfigurationError: when a value is refused; the reason is logged and the node is
        destroyed first.
    """
    try:
        for spec in specs:
            node.declare_parameter(spec.name, spec.default, spec.descriptor())
        return settings(parameter_values(node, specs))
    except (ParameterException, ValueError) as exc:
        node.get_logger().fatal(f'refusing to start: {exc}')
        node.destroy_node()
        raise ConfigurationError(str(exc)) from None


def watch_parameters(node: Node, specs: Sequence[ParameterSpecLike],
                     settings: Callable[[dict[str, Any]], SettingsT],
                     apply: Callable[[SettingsT, list[Parameter]], None]) -> None:
    """
    Validate every parameter change into settings before it is accepted, then apply it.

    A change that ``settings`` refuses is refused with its reason (and a warning in the log);
    the node keeps the values it had. An accepted change is applied once set.

    :param node: the node, its parameters declared.
    :param specs: the parameter specifications.
    :param settings: builds the settings from the values; raises ValueError on a bad one.
    :param apply: receives the new settings and the parameters changed.
    """
    def check(parameters: list[Parameter]) -> SetParametersResult:
        values = parameter_values(node, specs)
        values.update({p.name: p.value for p in parameters if p.name in values})
        try:
            settings(values)
        except ValueError as exc:
            node.get_logger().warning(f'parameter change refused: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def after(parameters: list[Parameter]) -> None:
        apply(settings(parameter_values(node, specs)), parameters)

    node.add_on_set_parameters_callback(check)
    node.add_post_set_parameters_callback(after)


def program_of(make_node: Callable[[], Node]) -> str:
    """Return the executable of a node's class: its module's name (``planner_node``)."""
    return str(getattr(make_node, '__module__', '') or '').rpartition('.')[2] or 'node'


def spin_node(make_node: Callable[[], Node], args: list[str] | None = None,
              executor: Callable[[], Executor] | None = None, *,
              requires: Sequence[str] | None = None) -> int:
    """
    Run a node until interrupted: the body of every executable's ``main()``.

    First the packages the node needs at run time are checked: a missing one ends it at once,
    with one line on stderr (``planner_node: missing Python package scipy (pip install
    scipy)``) and exit status 1, before ``rclpy.init``.

    :param make_node: builds the node (after ``rclpy.init``); its module names the executable
        (``trajga_ros.ros.planner.planner_node``: ``planner_node``).
    :param args: command-line arguments (default: ``sys.argv``).
    :param executor: builds the executor (default: rclpy's single-threaded one).
    :param requires: the packages to check (default: the executable's in
        :data:`trajga_ros.ros.dependencies.NODE_REQUIREMENTS`).
    :return: the exit status: 0, or 1 when a package is missing or a parameter was refused at
        start-up.
    """
    if dependencies.check(program_of(make_node), requires):
        return 1
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        node = make_node()
        rclpy.spin(node, executor() if executor is not None else None)
    except ConfigurationError:
        status = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # Ctrl-C shuts the context down from the signal handler; when that lands while the
        # executor builds its wait set, rclpy raises this instead: a clean stop all the same.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status
