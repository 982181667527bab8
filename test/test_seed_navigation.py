"""The seed design's navigation baseline (navgrasp_eval.seed_navigation)."""
import math

import pytest
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Obstacle, Room, SemanticMap, Table, Walls
from navgrasp_eval import seed_navigation as seed


def world(table_xy=(4.0, -4.0), cubes=()):
    room = Room((10.0, 10.0, 10.0), Walls(-5.0, 5.0, -5.0, 5.0), 0.1)
    table = Table(Pose2D(*table_xy, 0.0), (1.5, 0.8), 0.625, 0.05, 0.06, ())
    obstacles = tuple(Obstacle(f"c{i}", "blue", Pose2D(x, y, 0.0), (0.4, 0.4, 0.4), 10.0)
                      for i, (x, y) in enumerate(cubes))
    return SemanticMap("map", 0, room, table, obstacles)


def test_a_clear_line_is_one_waypoint_and_the_farthest_obstacle_is_the_table():
    m = world(cubes=[(-3.0, 3.0)])
    radii = seed.obstacles_with_radii(m)
    assert sorted(r for _, _, r in radii) == [1.0, 2.0]
    assert max(radii, key=lambda o: o[2])[:2] == (4.0, -4.0)  # the table, farthest from the origin
    goal = Pose2D(1.0, 0.5, 0.3)
    assert seed.plan(m, Pose2D(0.0, 0.0, 0.0), goal) == [goal]


def test_one_bypass_waypoint_and_no_recheck_two_cubes_in_a_row_stay_blocked():
    m = world(table_xy=(4.0, 4.2), cubes=[(-1.0, 0.0), (1.0, 0.0)])
    start, goal = Pose2D(-3.0, 0.0, 0.0), Pose2D(3.0, 0.0, 0.0)
    wps = seed.plan(m, start, goal)
    assert len(wps) == 2 and wps[-1] == goal
    bypass = wps[0]
    obstacles = seed.obstacles_with_radii(m)
    # the bypass goes beside the cube nearest the midpoint, perpendicular to the line ...
    assert bypass.x in (pytest.approx(-1.0), pytest.approx(1.0)) and abs(bypass.y) == pytest.approx(1.5)
    # ... and the seed's own check still finds a leg blocked by the other cube (its flaw)
    legs = [((start.x, start.y), (bypass.x, bypass.y)), ((bypass.x, bypass.y), (goal.x, goal.y))]
    assert any(seed.line_blocked(a, b, obstacles) for a, b in legs)


def test_the_bypass_side_is_inside_the_room_with_the_most_wall_margin():
    m = world(table_xy=(-4.0, -4.2), cubes=[(0.0, 3.9)])
    wps = seed.plan(m, Pose2D(-3.0, 3.9, 0.0), Pose2D(3.0, 3.9, 0.0))
    assert wps[0].y < 3.9  # the other side would be outside the walls


def test_p_controller_speeds_are_clipped_to_the_wheels():
    wps = [Pose2D(2.0, 0.0, 0.0)]
    v, w, idx = seed.command(Pose2D(0.0, 0.0, 0.0), wps, 0)
    assert idx == 0 and w == 0.0 and v == pytest.approx(seed.MAX_WHEEL_RATE * seed.WHEEL_RADIUS)
    v, w, _ = seed.command(Pose2D(1.9, 0.0, 0.0), [Pose2D(2.0, 1.0, 0.0)], 0)  # 84 deg to the left
    err = math.atan2(1.0, 0.1)
    assert w / v == pytest.approx(seed.K_HEADING * err / min(seed.K_DISTANCE * math.hypot(0.1, 1.0), 5.0))
    right = (v + w * seed.WHEEL_TRACK / 2) / seed.WHEEL_RADIUS
    assert right == pytest.approx(seed.MAX_WHEEL_RATE)
    v, w, _ = seed.command(Pose2D(0.0, 0.0, 0.0), [Pose2D(0.3, 0.0, 0.0)], 0)
    assert v == pytest.approx(0.9) and w == 0.0  # 3 x 0.3 m


def test_waypoints_switch_at_the_radius_then_a_final_turn():
    wps = [Pose2D(1.0, 0.0, 0.0), Pose2D(2.0, 0.0, math.pi / 2)]
    assert seed.command(Pose2D(0.85, 0.0, 0.0), wps, 0)[2] == 1  # 0.15 m < 0.2 m
    v, w, idx = seed.command(Pose2D(1.9, 0.0, 0.0), wps, 1)
    assert idx == 2 and v == 0.0  # turning on the spot, as fast as the wheels allow
    assert w == pytest.approx(seed.MAX_WHEEL_RATE * seed.WHEEL_RADIUS / (seed.WHEEL_TRACK / 2))
    assert seed.command(Pose2D(1.9, 0.0, math.pi / 2 - 0.01), wps, 2) == (0.0, 0.0, 3)
    assert seed.command(Pose2D(0.0, 0.0, 0.0), wps, 3) == (0.0, 0.0, 3)
    # a tighter goal radius for the last waypoint, as a benchmark may ask
    assert seed.command(Pose2D(1.9, 0.0, 0.0), wps, 1, goal_radius=0.03)[2] == 1
