"""navgrasp_eval.nav_geometry: footprint gaps and the shortest route of a disc, on hand-made cases."""
import math

import numpy as np
import pytest
from navgrasp_eval.nav_geometry import (footprint_gaps, polygon_gap, polyline_length, rect_corners,
                                        shortest_length)
from navgrasp_common.core.semantic_map import Walls
from navgrasp_common.core.world_gen import generate_world

ROOM = Walls(-5.0, 5.0, -5.0, 5.0)


def test_polygon_gap_of_squares_side_by_side_and_overlapping():
    a = rect_corners(0.0, 0.0, 0.0, 0.5, 0.5)
    assert polygon_gap(a, rect_corners(2.0, 0.0, 0.0, 0.5, 0.5)) == pytest.approx(1.0)
    assert polygon_gap(a, rect_corners(2.0, 2.0, 0.0, 0.5, 0.5)) == pytest.approx(math.sqrt(2.0))
    assert polygon_gap(a, rect_corners(0.6, 0.0, 0.3, 0.5, 0.5)) == 0.0


def test_footprint_gaps_at_the_spawn_and_against_a_moved_cube():
    world = generate_world(3).semantic_map()
    g = footprint_gaps(world, 0.0, 0.0, 0.0)
    # walls at +-5 m: the wheels' spheres (0.1 m at y = +-0.225) reach 0.325 m sideways
    assert g["wall"] == pytest.approx(5.0 - 0.325)
    assert g["table"] > 0.3
    others = [(4.0, 4.0, 0.0)] * 4
    g = footprint_gaps(world, 0.0, 0.0, 0.0, cubes=[(0.75, 0.0, 0.0)] + others)
    assert g["cube"] == pytest.approx(0.75 - 0.25 - 0.2)  # ahead: the rectangle's front face
    g = footprint_gaps(world, 0.0, 0.0, 0.0, cubes=[(0.0, 0.65, 0.0)] + others)
    assert g["cube"] == pytest.approx(0.65 - 0.2 - 0.225 - 0.1)  # beside: the wheels, 7.5 cm past the rectangle


def test_footprint_gaps_count_a_wheel_under_the_table_top_at_a_leg():
    # mission world 227 (2026-12-17): base poses at t = 28.9 and 29.1 s of a turn on the spot
    # beside the table; PyBullet (closest points, the bag's joint states) has the back right
    # wheel's sphere more than 3 cm from the table at the first and on a leg's corner at the
    # second, while the rectangle stays 4.9 and 2.8 cm from the top
    world = generate_world(227).semantic_map()
    before = footprint_gaps(world, 4.5287, -1.6072, -1.9287)
    touching = footprint_gaps(world, 4.5169, -1.6023, -1.8351)
    assert before["table"] > 0.03
    assert touching["table"] == 0.0


def test_shortest_route_straight_when_free_around_a_block_otherwise():
    assert shortest_length([], (-3.0, 0.0), (3.0, 0.0), 0.25, ROOM) == pytest.approx(6.0)
    # a 1 x 1 m block in the middle: around one side, grown by r, never shorter than the
    # exact route (tangent, arc, tangent) and within the arc polygon's error of it
    r = 0.25
    got = shortest_length([(0.0, 0.0, 0.0, 0.5, 0.5)], (-3.0, 0.0), (3.0, 0.0), r, ROOM)
    # exact: tangent to the arc about the upper left corner, the top edge, the mirror image
    corner = np.array([-0.5, 0.5])
    d = np.hypot(*(corner - [-3.0, 0.0]))
    tangent = math.sqrt(d ** 2 - r ** 2)
    ang_in = math.atan2(corner[1], corner[0] + 3.0) + math.asin(r / d)  # heading of the tangent
    exact = 2 * tangent + 1.0 + 2 * r * ang_in  # two tangents, the top edge, two arcs
    assert exact <= got <= exact * 1.01
    # walled off: no route
    wall = [(0.0, 0.0, 0.0, 0.2, 5.0)]
    assert shortest_length(wall, (-3.0, 0.0), (3.0, 0.0), 0.25, ROOM) == math.inf


def test_polyline_length():
    assert polyline_length(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]])) == pytest.approx(6.0)
    assert polyline_length(np.zeros((1, 2))) == 0.0
