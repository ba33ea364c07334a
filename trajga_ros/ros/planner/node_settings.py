"""
The planner node's settings in force: its parameters, with the arm of a URDF on top.

The parameters give everything; once ``robot_description`` brought an arm the planner accepts
(:mod:`trajga_ros.ros.planner.arm_description`), its joint names, link lengths, joint limits,
velocity limits and joint signs replace the parameters' (:meth:`PlannerSettings.with_arm`), also
after every later parameter change. A URDF that is refused leaves the settings as they were. The
parameter values are kept beside the settings: a typed request with a preset of its own is
built from them (:func:`trajga_ros.ros.requests.typed_messages.request_config`). No rclpy here.
"""

from __future__ import annotations

from collections.abc import Mapping
import threading
from typing import Any

from trajga_ros.io.urdf import ArmDescription
from trajga_ros.ros.support.parameters import PlannerSettings


class NodeSettings:
    """
    The settings in force and the parameter values they came from; thread-safe.

    :param settings: the parameters' settings.
    :param values: the parameter values, by name.
    """

    def __init__(self, settings: PlannerSettings, values: Mapping[str, Any]) -> None:
        self._lock = threading.Lock()
        self._parameters = settings
        self._values = dict(values)
        self._arm: ArmDescription | None = None
        self._settings = settings

    @property
    def settings(self) -> PlannerSettings:
        """The settings in force."""
        with self._lock:
            return self._settings

    @property
    def values(self) -> dict[str, Any]:
        """The parameter values, by name (a copy)."""
        with self._lock:
            return dict(self._values)

    def set_parameters(self, settings: PlannerSettings,
                       values: Mapping[str, Any]) -> tuple[PlannerSettings, str]:
        """
        Take new parameters; the URDF's arm, if any, stays on top.

        :return: the settings in force, and a warning ('' for none): when the URDF's arm no
            longer fits the parameters, the parameters' geometry is used until it does.
        """
        with self._lock:
            self._parameters, self._values = settings, dict(values)
            warning = ''
            if self._arm is not None:
                try:
                    settings = settings.with_arm(self._arm)
                except ValueError as exc:
                    warning = (f'the arm of robot_description does not fit the new parameters '
                               f"({exc}): planning with the parameters' geometry")
            self._settings = settings
            return settings, warning

    def set_arm(self, description: ArmDescription) -> PlannerSettings:
        """
        Take the arm of a URDF on top of the parameters.

        :return: the settings in force.
        :raises ValueError: when the settings refuse the arm; nothing changes then.
        """
        with self._lock:
            self._settings = self._parameters.with_arm(description)
            self._arm = description
            return self._settings
