"""Helpers of navgrasp_cli's system tests: the installed `ros2` command and a live sim bridge.

Every session stays on loopback with its own ROS_DOMAIN_ID (unless one is set), like
test/ros_harness.py. The command is run with NAVGRASP_CLI_OWN=1, so these verbs are the
ones tested even where the real ros2cli is installed.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from typing import Callable, Dict, List, Optional

from ament_index_python.packages import get_package_prefix

# the project's system-test harness (test/ros_harness.py): domain, loopback, the bridge process
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "..", "test"))
import ros_harness  # noqa: E402

BRIDGE_START_TIMEOUT_S = 60.0
COMMAND_TIMEOUT_S = 30.0
OWN_VERBS = {"NAVGRASP_CLI_OWN": "1"}  # test these verbs even where ros2cli is installed


def ros_env() -> Dict[str, str]:
    """The harness environment (loopback, this session's domain) with our verbs forced."""
    return {**ros_harness.ros_env(), **OWN_VERBS}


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


class Bridge(ros_harness.BridgeProcess):
    """The sim bridge in realtime mode, started with `ros2 run` in its own process."""

    def __init__(self) -> None:
        super().__init__({"mode": "realtime"}, launcher=[ROS2, "run", "sim_bridge", "sim_bridge_node"],
                         env=OWN_VERBS)
