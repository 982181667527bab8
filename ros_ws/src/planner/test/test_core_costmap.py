"""Costmap cells against hand-placed obstacles: exact distances, lethal vs inflated cost,
world <-> cell conversions, the distance transform against brute force."""
import math

import numpy as np
import pytest
from maps import FAR_AWAY, box, room_map
from navgrasp_common.core.pose import Pose2D

from planner.core.costmap import (OCCUPANCY_LETHAL, OCCUPANCY_OCCUPIED, Costmap, CostmapConfig, Rect,
                                  cost_of_distance, rasterize_rect, rect_distance, truncated_distance,
                                  wall_distance)

RES = 0.05


def centres(cm: Costmap):
    g = cm.geometry
    return g.cell_to_world(np.arange(g.nx)[:, None], np.arange(g.ny)[None, :])


def test_grid_covers_the_room_with_a_wall_border():
    cm = Costmap(room_map())
    g = cm.geometry
    assert (g.nx, g.ny) == (202, 202)
    assert g.origin_x == pytest.approx(-5.05) and g.origin_y == pytest.approx(-5.05)
    assert cm.static[0, :].all() and cm.static[-1, :].all() and cm.static[:, 0].all() and cm.static[:, -1].all()
    assert not cm.static[1:-1, 1:-1][50:150, 50:150].any()


def test_world_cell_round_trips():
    cm = Costmap(room_map())
    g = cm.geometry
    rng = np.random.default_rng(1)
    pts = rng.uniform(-5.0, 5.0, size=(1000, 2))
    ix, iy = cm.world_to_cell(pts[:, 0], pts[:, 1])
    assert g.contains(ix, iy).all()
    cx, cy = cm.cell_to_world(ix, iy)
    assert np.all(np.abs(cx - pts[:, 0]) <= RES / 2 + 1e-12) and np.all(np.abs(cy - pts[:, 1]) <= RES / 2 + 1e-12)
    jx, jy = cm.world_to_cell(cx, cy)  # a centre maps back to its own cell
    assert np.array_equal(jx, ix) and np.array_equal(jy, iy)
    assert cm.world_to_cell(0.01, 0.01) == (101, 101)  # scalars stay ints
    assert cm.cell_to_world(101, 101) == pytest.approx((0.025, 0.025))
    assert not g.contains(-1, 5) and not g.contains(5, 202)


def test_axis_aligned_cube_distances_are_exact():
    # cube faces on cell boundaries: the cells it covers are exactly the cube
    cm = Costmap(room_map(obstacles=[box("c", 1.0, 1.0)]))
    gx, gy = centres(cm)
    cube = Rect(1.0, 1.0, 0.0, 0.2, 0.2)
    truth = np.minimum(rect_distance(gx, gy, cube), wall_distance(gx, gy, cm.walls))
    truth = np.minimum(truth, rect_distance(gx, gy, Rect(FAR_AWAY.x, FAR_AWAY.y, 0.0, 0.75, 0.4)))
    d = cm.distance()
    within = truth < cm.cfg.inflation_radius
    np.testing.assert_allclose(d[within], truth[within], atol=1e-5)
    assert np.all(d[~within] == pytest.approx(cm.cfg.inflation_radius))
    ix, iy = cm.world_to_cell(1.225, 1.0)  # first cell beyond the +x face: 2.5 cm
    assert d[ix, iy] == pytest.approx(0.025, abs=1e-6)
    ix, iy = cm.world_to_cell(1.525, 1.525)  # diagonal off the corner
    assert d[ix, iy] == pytest.approx(math.hypot(0.325, 0.325), abs=1e-6)
    assert cm.movable[cm.world_to_cell(1.0, 1.0)] and cm.distance_at(1.0, 1.0) == 0.0


def test_rotated_cube_distance_is_exact_then_a_tight_lower_bound_once_cells_are_cleared():
    cm = Costmap(room_map(obstacles=[box("c", -1.13, 0.71, yaw=0.6)]))
    gx, gy = centres(cm)
    truth = rect_distance(gx, gy, Rect(-1.13, 0.71, 0.6, 0.2, 0.2))
    near = truth < 0.7
    assert cm.intact_cubes() == (0,)
    np.testing.assert_allclose(cm.distance()[near], truth[near], atol=1e-5)  # an intact cube: exact
    inside = truth <= 0.0
    assert cm.movable[inside].all()  # every cell the cube overlaps is occupied
    # as cells (conservatively rasterised) the distance is a lower bound within a cell diagonal
    cells = rasterize_rect(cm.geometry, Rect(-1.13, 0.71, 0.6, 0.2, 0.2))
    d = truncated_distance(cells, RES, cm.cfg.inflation_radius)
    assert np.all(d[near] <= truth[near] + 1e-6)  # never farther than the cube
    assert np.all(truth[near] - d[near] <= RES * math.sqrt(2.0) + 1e-6)
    # a beam clears one cell: the rest of the cube counts as cells from now on
    pose = Pose2D(-1.13 - 1.0, 0.71, 0.0)
    cm.update(pose, np.array([np.inf]), np.array([0.0]), 5.0)
    cm.update(pose, np.array([np.inf]), np.array([0.0]), 5.0)
    assert cm.intact_cubes() == () and cm.movable.sum() < cells.sum()
    np.testing.assert_allclose(cm.distance()[near], truncated_distance(cm.movable, RES, 0.8)[near], atol=1e-6)


def test_table_and_walls_distances_are_exact():
    table_pose = Pose2D(1.7, -2.2, 0.4)
    cm = Costmap(room_map(table_pose))
    gx, gy = centres(cm)
    truth = np.minimum(wall_distance(gx, gy, cm.walls), rect_distance(gx, gy, Rect(1.7, -2.2, 0.4, 0.75, 0.4)))
    truth = np.minimum(truth, cm.cfg.inflation_radius)
    np.testing.assert_allclose(cm.static_distance, truth, atol=1e-6)
    for rect in cm.static_rects:  # the top's footprint (the base never drives under it) and the legs
        assert cm.static[cm.world_to_cell(rect.cx, rect.cy)]
    assert {r.name for r in cm.static_rects} == {"table_top", "table_leg0", "table_leg1", "table_leg2",
                                                 "table_leg3"}
    assert cm.distance_at(-4.975, 0.0) == pytest.approx(0.025)  # first cell inside the wall


def test_lethal_and_inflated_costs():
    cfg = CostmapConfig()
    assert cfg.lethal_radius == pytest.approx(0.31)
    assert cfg.footprint.circumscribed_radius == pytest.approx(math.hypot(0.25, 0.25))
    cm = Costmap(room_map(obstacles=[box("c", 1.0, 1.0)]), cfg)
    cost, lethal = cm.cost(), cm.lethal()
    for dx, expect_lethal in ((0.025, True), (0.285, True), (0.325, False), (0.525, False)):
        ix, iy = cm.world_to_cell(1.2 + dx, 1.0)
        assert lethal[ix, iy] == expect_lethal, dx
        if expect_lethal:
            assert cost[ix, iy] == 1.0
        else:
            assert cost[ix, iy] == pytest.approx(math.exp(-cfg.cost_decay * (dx - cfg.lethal_radius)), rel=1e-5)
    ix, iy = cm.world_to_cell(2.225, 1.0)  # 1.025 m away: beyond the inflation radius
    assert cost[ix, iy] == 0.0
    # inside the circumscribed radius the cost stays high (paths keep clear when they can)
    assert cost_of_distance(np.array([cfg.footprint.circumscribed_radius]), cfg)[0] > 0.5
    d = np.linspace(cfg.lethal_radius, cfg.inflation_radius - 1e-6, 50)
    assert np.all(np.diff(cost_of_distance(d, cfg)) < 0)


def test_occupancy_values():
    cm = Costmap(room_map(obstacles=[box("c", 1.0, 1.0)]))
    vals = cm.occupancy_values()
    assert vals.shape == (cm.geometry.ny, cm.geometry.nx) and vals.dtype == np.int8
    ix, iy = cm.world_to_cell(1.0, 1.0)
    assert vals[iy, ix] == OCCUPANCY_OCCUPIED  # row-major, y rows
    ix, iy = cm.world_to_cell(1.3, 1.0)
    assert vals[iy, ix] == OCCUPANCY_LETHAL
    ix, iy = cm.world_to_cell(-2.0, -2.0)
    assert vals[iy, ix] == 0
    assert vals.max() == 100 and vals.min() >= 0


@pytest.mark.parametrize("seed", range(5))
def test_truncated_distance_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    occ = rng.random((23, 31)) < 0.04
    occ[3, 4] = True
    ii, jj = np.nonzero(occ)
    X, Y = np.meshgrid(np.arange(23), np.arange(31), indexing="ij")
    brute = np.full(occ.shape, np.inf)
    for a, b in zip(ii, jj):  # distance to each occupied cell's square, in cells
        brute = np.minimum(brute, np.hypot(np.maximum(np.abs(X - a) - 0.5, 0), np.maximum(np.abs(Y - b) - 0.5, 0)))
    np.testing.assert_allclose(truncated_distance(occ, 1.0, 100.0), brute, atol=1e-5)
    np.testing.assert_allclose(truncated_distance(occ, 0.05, 0.3), np.minimum(brute * 0.05, 0.3), atol=1e-6)
    assert np.all(truncated_distance(np.zeros((5, 6), bool), 0.05, 0.8) == pytest.approx(0.8))
