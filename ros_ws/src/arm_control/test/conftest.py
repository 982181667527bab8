"""Test setup: the package is importable from its source tree; the robot and a table.

Pure: no simulator. The robot is the fixture copy of the URDF the simulator publishes on
/robot_description (``data/robot.urdf``; the top-level test_arm_kinematics.py checks it
equals ``sim_bridge.core.robot_model.build_urdf()``).
"""
import pathlib
import sys

import pytest

SRC = pathlib.Path(__file__).resolve().parents[2]  # ros_ws/src
for pkg in ("arm_control", "navgrasp_common"):
    path = str(SRC / pkg)
    if path not in sys.path:
        sys.path.insert(0, path)

from navgrasp_common.core.pose import Pose2D  # noqa: E402
from navgrasp_common.core.semantic_map import Table  # noqa: E402

from arm_fixtures import URDF_PATH, make_table  # noqa: E402


@pytest.fixture(scope="session")
def urdf_text() -> str:
    return URDF_PATH.read_text()


@pytest.fixture(scope="session")
def arm(urdf_text):
    from arm_control.core.arm import make_arm
    return make_arm(urdf_text)


@pytest.fixture(scope="session")
def chain(arm):
    return arm.chain


@pytest.fixture(scope="session")
def table() -> Table:
    return make_table(Pose2D(0.5, -0.3, 2.2))
