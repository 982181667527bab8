"""navgrasp_eval.shortest_drive: the shortest lattice drive of the footprint, on hand-made
rooms and against the independent footprint geometry of nav_geometry."""
import dataclasses
import math

import numpy as np
import pytest
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Obstacle
from navgrasp_common.core.world_gen import generate_world
from navgrasp_eval.nav_geometry import TURNING_POINT_AHEAD, footprint_gaps, world_shortest_length
from navgrasp_eval.shortest_drive import lattice_headings, shortest_drive

A = TURNING_POINT_AHEAD


def _room(cubes=(), table_at=(-4.0, 4.0)):
    """World 3 with the table moved to ``table_at`` (legs with it) and ``cubes`` (x, y, size x, size y)."""
    world = generate_world(3).semantic_map()
    t = world.table
    c, s = math.cos(-t.pose.yaw), math.sin(-t.pose.yaw)
    legs = tuple((table_at[0] + c * (lx - t.pose.x) - s * (ly - t.pose.y),
                  table_at[1] + s * (lx - t.pose.x) + c * (ly - t.pose.y)) for lx, ly in t.legs)
    table = dataclasses.replace(t, pose=Pose2D(table_at[0], table_at[1], 0.0), legs=legs)
    obstacles = tuple(Obstacle(f"block{k}", "grey", Pose2D(x, y, 0.0), (sx, sy, 0.5), 100.0)
                      for k, (x, y, sx, sy) in enumerate(cubes))
    return dataclasses.replace(world, table=table, obstacles=obstacles)


def test_lattice_headings_are_32_grid_directions_in_angle_order():
    vecs, angles = lattice_headings()
    assert len(vecs) == 32 and np.all(np.diff(angles) > 0)
    assert np.degrees(np.diff(angles)).max() == pytest.approx(math.degrees(math.atan2(1, 3)))


def test_straight_ahead_in_an_open_room_is_the_distance():
    drive = shortest_drive(_room(), (0.0, 0.0, 0.0), (2.0, 0.0, 0.0))
    assert drive.length == pytest.approx(2.0, abs=1e-9)
    assert drive.poses[0] == pytest.approx([0.0, 0.0, 0.0])
    assert drive.poses[-1] == pytest.approx([2.0, 0.0, 0.0])
    assert drive.poses[1:-1, 2] == pytest.approx(0.0)  # lattice states, all heading east


def test_a_quarter_turn_costs_base_links_arc_about_the_turning_point():
    # the turning point must go from (A, 0) to (2, A) and the base turn 90 degrees in all:
    # base_link's path is at least that distance plus A x the turn
    least = math.hypot(2.0 - A, A) + A * math.pi / 2
    drive = shortest_drive(_room(), (0.0, 0.0, 0.0), (2.0, 0.0, math.pi / 2))
    assert least - 0.02 <= drive.length <= least * 1.02


def test_a_gap_the_inscribed_disc_passes_but_the_wheels_do_not():
    # a barrier across the room at x = 1 with a gap: the wheels' spheres make the base 0.65 m
    # wide, the disc of the inscribed radius is 0.5 m across
    for gap, passes in ((0.60, False), (0.70, True)):
        half = (10.0 - gap) / 4.0
        world = _room(cubes=[(1.0, -5.0 + half, 0.4, 2 * half), (1.0, 5.0 - half, 0.4, 2 * half)])
        assert world_shortest_length(world, (-2.0, 0.0), (3.0, 0.0)) == pytest.approx(5.0)
        drive = shortest_drive(world, (-2.0, 0.0, 0.0), (3.0, 0.0, 0.0))
        if passes:
            assert drive.length == pytest.approx(5.0, abs=0.02)
        else:
            assert drive.length == math.inf and len(drive.poses) == 0


@pytest.mark.parametrize("seed", [107, 111])
def test_a_generated_worlds_drive_is_clear_and_no_shorter_than_the_disc(seed):
    spec = generate_world(seed)
    world, g = spec.semantic_map(), spec.approach
    drive = shortest_drive(world, (0.0, 0.0, 0.0), (g.x, g.y, g.yaw))
    lower = world_shortest_length(world, (0.0, 0.0), (g.x, g.y))
    assert lower - 0.04 <= drive.length < 1.3 * lower
    # every lattice pose clear by the independent geometry (rectangle and wheel discs)
    gaps = [min(footprint_gaps(world, x, y, yaw).values()) for x, y, yaw in drive.poses]
    assert min(gaps) > 0.0
    steps = np.hypot(*np.diff(drive.poses[:, :2], axis=0).T)
    assert steps.max() <= math.hypot(3, 1) * 0.025 + 2 * A * math.sin(math.atan2(1, 3) / 2) + 1e-9
