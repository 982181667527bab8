"""Helpers of navgrasp_cli's system tests: the installed `ros2` command and a live sim bridge.

Every session stays on loopback with its own ROS_DOMAIN_ID (unless one is set), like
test/ros_harness.py. The command is run with NAVGRASP_CLI_OWN=1, so these verbs are the
ones tested even where the real ros2cli is installed.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from typing import Callable, Dict, List, Optional

from ament_index_python.packages import get_package_prefix

DOMAIN_ID_SPAN = 100          # ROS_DOMAIN_ID default: 1 + pid % span
BRIDGE_START_TIMEOUT_S = 60.0
BRIDGE_STOP_TIMEOUT_S = 10.0
COMMAND_TIMEOUT_S = 30.0


def ros_env() -> Dict[str, str]:
    """This process's environment, on loopback, in this session's domain, our verbs."""
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % DOMAIN_ID_SPAN))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env["NAVGRASP_CLI_OWN"] = "1"
    return env


os.environ.setdefault("ROS_DOMAIN_ID", ros_env()["ROS_DOMAIN_ID"])
ROS2 = os.path.join(get_package_prefix("navgrasp_cli"), "lib", "navgrasp_cli", "ros2")


def ros2(*args: str, timeout: float = COMMAND_TIMEOUT_S,
         env: Optional[Dict[str, str]] = None) -> subprocess.CompletedProcess:
    """Run the installed `ros2` command; stdout and stderr as text."""
    return subprocess.run([ROS2, *args], env=env or ros_env(), capture_output=True, text=True,
                          timeout=timeout)


def ros2_until(args: List[str], done: Callable[[subprocess.CompletedProcess], bool],
               timeout: float) -> subprocess.CompletedProcess:
    """Re-run a command until done(result) (discovery is random), at most timeout seconds."""
    deadline = time.monotonic() + timeout
    while True:
        result = ros2(*args)
        if done(result) or time.monotonic() > deadline:
            return result


class Bridge:
    """The sim bridge in realtime mode, started with `ros2 run` in its own process."""

    def __init__(self, workdir: str) -> None:
        self.log_path = os.path.join(workdir, "sim_bridge.log")
        map_path = os.path.join(workdir, "initial_map.json")
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [ROS2, "run", "sim_bridge", "sim_bridge_node", "--ros-args", "-p", "mode:=realtime",
             "-p", f"initial_map_path:={map_path}"],
            env=ros_env(), stdout=self._log, stderr=subprocess.STDOUT)

    def log(self) -> str:
        """What the bridge has logged so far."""
        self._log.flush()
        with open(self.log_path) as fh:
            return fh.read()

    def stop(self) -> None:
        """SIGINT, then kill if it does not end in time."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(BRIDGE_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()
