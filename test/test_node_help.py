"""`--help` of every node executable prints its usage and parameters and exits 0, instead
of starting the node (`ros2 run sim_bridge sim_bridge_node --help` used to start a
simulation). A node that starts instead never exits by itself: the timeout fails it."""
import subprocess

import pytest
from navgrasp_common.launch import executable, ros_env

HELP_TIMEOUT_S = 60.0
NODES = [  # (package, executable, node name)
    ("sim_bridge", "sim_bridge_node", "sim_bridge"),
    ("localization", "particle_filter_node", "particle_filter"),
    ("perception", "perception_node", "perception"),
    ("planner", "planner_node", "planner"),
    ("fsm", "fsm_node", "fsm"),
    ("arm_control", "arm_control_node", "arm_control"),
    ("navgrasp_bag", "recorder_node", "recorder"),
    ("navgrasp_eval", "referee", "referee"),
]


@pytest.mark.parametrize("package,exe,node", NODES, ids=[n[1] for n in NODES])
def test_help_prints_usage_and_exits_0(package, exe, node):
    for flag in ("--help", "-h"):
        result = subprocess.run([executable(package, exe), flag, "--ros-args", "-p", "seed:=3"],
                                env=ros_env(), capture_output=True, text=True,
                                timeout=HELP_TIMEOUT_S)
        assert result.returncode == 0, result.stderr
        assert result.stdout.startswith(f"usage: {exe} [-h] [--ros-args"), result.stdout
        assert f"\nparameters of node '{node}' (default):\n" in result.stdout

