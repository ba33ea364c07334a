"""
Node executables run as child processes: started, logged to a file, stopped like Ctrl-C.

Used by ``trajga demo``, the load script and the tests, so that every child node is stopped the
same way: SIGINT (the node's ``main`` shuts down cleanly and exits 0), then SIGKILL if it hangs;
:func:`isolate_ros_graph` keeps the demo's and the load's graphs on this machine.
No ROS here: the child joins the graph, this process only owns it.
"""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys

from trajga_ros.ros.dependencies import NODE_MODULES


def isolate_ros_graph() -> None:
    """
    Keep this process and its children on this machine, in a DDS domain of their own.

    Sets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, and a ``ROS_DOMAIN_ID`` from the PID
    (10..99) unless the caller set one; child processes inherit both.
    """
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if not os.environ.get('ROS_DOMAIN_ID', '').strip():
        os.environ['ROS_DOMAIN_ID'] = str(os.getpid() % 90 + 10)


class NodeProcess:
    """
    A node executable run as a child process, its output (stdout and stderr) in a log file.

    :param executable: ``planner_node`` or ``fake_arm_node``; the console script next to this
        Python is used, else ``python -m`` its module.
    :param args: its arguments, e.g. ``['--ros-args', '--params-file', ...]``.
    :param log_dir: where ``<executable>.log`` goes (created when missing).
    :param launcher: a command to run the executable through (it receives the executable's
        path and arguments after its own), e.g. to tie the child's life to this process.
    :param log_name: the log file's name without ``.log`` (default: the executable's), e.g.
        ``arm1_planner_node`` when two planners log into one folder.
    """

    def __init__(self, executable: str, args: list[str], log_dir: Path,
                 launcher: list[str] | None = None, *, log_name: str | None = None) -> None:
        self.name = executable
        script = Path(sys.executable).parent / executable
        if script.is_file():
            command = [*(launcher or []), str(script)]
        elif launcher is None:
            command = [sys.executable, '-m', NODE_MODULES[executable]]
        else:
            raise FileNotFoundError(f'{script} is not installed (pip install -e .)')
        log_dir.mkdir(parents=True, exist_ok=True)
        self.log_path = log_dir / f'{log_name or executable}.log'
        with open(self.log_path, 'wb') as log:
            self.process = subprocess.Popen([*command, *args], stdout=log,
                                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.pid = self.process.pid

    def alive(self) -> bool:
        """Tell whether the process still runs."""
        return self.process.poll() is None

    def output(self) -> str:
        """Return everything it printed so far."""
        return self.log_path.read_text(errors='replace')

    def stop(self, timeout: float = 10.0) -> int:
        """Send SIGINT (Ctrl-C), wait, SIGKILL if it hangs; return its exit status."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout)
        return self.process.returncode
