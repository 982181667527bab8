"""Shared helpers of arm_control's unit tests: the robot's URDF fixture and a table like
the generated worlds' (pure: no simulator)."""
import math
import pathlib

from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Table

URDF_PATH = pathlib.Path(__file__).resolve().parent / "data" / "robot.urdf"
TABLE_SIZE = (1.5, 0.8)  # m, as the world generator's table
TABLE_HEIGHT = 0.625  # m
TABLE_TOP = 0.05  # m
TABLE_LEG = 0.06  # m
TABLE_LEG_INSET = 0.05  # m
TARGET_HEIGHT = 0.12  # m


def make_table(pose: Pose2D) -> Table:
    """A table like the generated worlds' (1.5 x 0.8 m, top at 0.625 m) at ``pose``."""
    lx, ly = TABLE_SIZE[0] / 2 - TABLE_LEG_INSET, TABLE_SIZE[1] / 2 - TABLE_LEG_INSET
    legs = tuple(pose.apply(sx * lx, sy * ly) for sx in (-1, 1) for sy in (-1, 1))
    return Table(pose, TABLE_SIZE, TABLE_HEIGHT, TABLE_TOP, TABLE_LEG, legs)


def target_on(table: Table, dx: float, dy: float):
    """Centre (map) of the cylinder standing on the table at table-frame (dx, dy)."""
    x, y = table.to_world(dx, dy)
    return (x, y, table.height + TARGET_HEIGHT / 2)


def approach_pose(table: Table, dx: float, dy: float) -> Pose2D:
    """The world generator's approach pose, rebuilt here (base 0.6 m from the target,
    front at least 8 cm from the long edge nearest it, facing the table)."""
    side = 1.0 if dy >= 0 else -1.0
    edge_to_target = TABLE_SIZE[1] / 2 - abs(dy)
    dist = TABLE_SIZE[1] / 2 + max(0.08 + 0.25, 0.60 - edge_to_target)
    x, y = table.to_world(dx, side * dist)
    yaw = math.atan2(math.sin(table.pose.yaw - side * math.pi / 2), math.cos(table.pose.yaw - side * math.pi / 2))
    return Pose2D(x, y, yaw)
