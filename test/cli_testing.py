"""Helpers of the `ros2` command's system tests: the installed command and a live sim bridge.

Every session stays on loopback with its own ROS_DOMAIN_ID (unless one is set), like
the other system tests. The command is run with NAVGRASP_CLI_OWN=1, so these verbs are the ones
tested even where the real ros2cli is installed.
"""
from __future__ import annotations

import subprocess
import time
from typing import Callable, Dict, List, Optional

from navgrasp_common.launch import executable
from navgrasp_common.launch import ros_env as harness_env
from navgrasp_eval.harness import BridgeProcess

BRIDGE_START_TIMEOUT_S = 60.0
COMMAND_TIMEOUT_S = 30.0
OWN_VERBS = {"NAVGRASP_CLI_OWN": "1"}  # test these verbs even where ros2cli is installed


def ros_env() -> Dict[str, str]:
    """The harness environment (loopback, this session's domain) with our verbs forced."""
    return {**harness_env(), **OWN_VERBS}


ROS2 = executable("navgrasp_cli", "ros2")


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


def stop_daemon() -> None:
    """Stop the graph daemon the listings of this session's domain started (if any)."""
    ros2("daemon", "stop")


class Bridge(BridgeProcess):
    """The sim bridge in realtime mode, started with `ros2 run` in its own process."""

    def __init__(self) -> None:
        super().__init__({"mode": "realtime"}, launcher=[ROS2, "run", "sim_bridge", "sim_bridge_node"],
                         env=OWN_VERBS)
