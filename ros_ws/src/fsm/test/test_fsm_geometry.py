"""Search viewpoints and the standoff before the approach."""
import math

import pytest

from navgrasp_common.core.pose import Pose2D, wrap_angle
from navgrasp_common.core.semantic_map import Table, Walls

from fsm.core.geometry import moved, search_viewpoints, standoff, standoff_distance

WALLS = Walls(-5.0, 5.0, -5.0, 5.0)


def test_viewpoints_face_the_table_from_inside_the_room_nearest_first():
    table = Table(Pose2D(-3.8, 0.5, math.radians(20)), (1.5, 0.8), 0.625, 0.05, 0.06, ())
    robot = Pose2D(0.0, 0.0, 0.0)
    views = search_viewpoints(table, WALLS, robot, 1.6, 0.6)
    assert (views[0].x, views[0].y) == (0.0, 0.0)
    for v in views:
        assert abs(wrap_angle(math.atan2(table.pose.y - v.y, table.pose.x - v.x) - v.yaw)) < 1e-9
        assert WALLS.contains(v.x, v.y, 0.6)
    sides = views[1:]
    assert len(sides) == 3  # the side towards the -x wall is left out
    dist = [math.hypot(v.x - robot.x, v.y - robot.y) for v in sides]
    assert dist == sorted(dist)
    assert all(math.isclose(math.hypot(v.x - table.pose.x, v.y - table.pose.y), 1.6) for v in sides)


def test_standoff_is_behind_the_goal_along_its_heading():
    s = standoff(Pose2D(1.0, 2.0, math.pi / 2), 0.4)
    assert math.isclose(s.x, 1.0, abs_tol=1e-12) and math.isclose(s.y, 1.6) and s.yaw == math.pi / 2


def test_moved_thresholds():
    a = Pose2D(0.0, 0.0, 0.0)
    assert not moved(a, Pose2D(0.04, 0.0, 0.04), 0.05, 0.05)
    assert moved(a, Pose2D(0.06, 0.0, 0.0), 0.05, 0.05)
    assert moved(a, Pose2D(0.0, 0.0, -0.06), 0.05, 0.05)


def test_the_standoff_shrinks_by_a_wall_and_vanishes_where_there_is_no_room():
    walls = Walls(-5.0, 5.0, -5.0, 5.0)
    open_goal = Pose2D(0.0, 0.0, math.pi / 2)
    assert standoff_distance(open_goal, walls, 0.6, 0.95) == pytest.approx(0.6)
    by_wall = Pose2D(0.0, -3.77, math.pi / 2)  # 1.23 m to the wall behind
    assert standoff_distance(by_wall, walls, 0.6, 0.95) == pytest.approx(0.28)
    cramped = Pose2D(0.0, -4.0, math.pi / 2)  # 1.0 m behind: 5 cm of standoff is none
    assert standoff_distance(cramped, walls, 0.6, 0.95) == 0.0
