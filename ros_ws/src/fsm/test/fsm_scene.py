"""The scene the FSM unit tests step through (not a test module): a table 3 m ahead, the
room's walls, the robot at the origin, the target on the table and arm_control's base
pose for it."""
import math

from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Table, Walls

from fsm.core.config import FsmConfig

NS = 1_000_000_000
CFG = FsmConfig()
TABLE = Table(Pose2D(3.0, 1.0, 0.0), (1.5, 0.8), 0.625, 0.05, 0.06, ())
WALLS = Walls(-5.0, 5.0, -5.0, 5.0)
POSE = Pose2D(0.0, 0.0, 0.0)
TARGET = (3.2, 0.9, 0.685)
BASE_GOAL = Pose2D(3.2, 0.0, math.pi / 2)
