"""Search viewpoints and the head start toward the table."""
import math

import pytest

from navgrasp_common.core.pose import Pose2D, wrap_angle
from navgrasp_common.core.semantic_map import Table, Walls

from fsm.core.geometry import head_start, moved, search_viewpoints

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


@pytest.mark.parametrize("local, side", [((0.3, -0.2), -1.0), ((-0.5, 0.1), 1.0), ((1.2, 0.3), 1.0)])
def test_the_head_start_faces_the_long_edge_nearest_the_target(local, side):
    table = Table(Pose2D(-2.0, 1.0, math.radians(30)), (1.5, 0.8), 0.625, 0.05, 0.06, ())
    target = table.to_world(*local)
    p = head_start(table, target, 1.0)
    lx, ly = table.to_local(p.x, p.y)
    assert ly == pytest.approx(side * (0.4 + 1.0))
    assert lx == pytest.approx(max(-0.75, min(0.75, local[0])))  # level with it, within the edge
    ahead = p.apply(1.0, 0.0)  # 1 m ahead: the edge
    assert table.to_local(*ahead)[1] == pytest.approx(side * 0.4)


def test_moved_thresholds():
    a = Pose2D(0.0, 0.0, 0.0)
    assert not moved(a, Pose2D(0.04, 0.0, 0.04), 0.05, 0.05)
    assert moved(a, Pose2D(0.06, 0.0, 0.0), 0.05, 0.05)
    assert moved(a, Pose2D(0.0, 0.0, -0.06), 0.05, 0.05)
