import math

import numpy as np
import pytest

from navgrasp_common.core import world_gen as wg

SEEDS = range(200)


@pytest.fixture(scope="module")
def worlds():
    return [wg.generate_world(s) for s in SEEDS]


def test_same_seed_same_world():
    assert wg.generate_world(42).semantic_map().to_json() == wg.generate_world(42).semantic_map().to_json()
    assert wg.generate_world(42).target_xy == wg.generate_world(42).target_xy


def test_table_pose_is_random(worlds):
    xs = {round(w.table.x, 3) for w in worlds}
    yaws = np.array([w.table.yaw for w in worlds])
    assert len(xs) > 150
    assert yaws.std() > 1.0  # spread over the circle, not stuck


def _rect_corners(pose, half):
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return [(pose.x + c * sx * half[0] - s * sy * half[1], pose.y + s * sx * half[0] + c * sy * half[1])
            for sx in (-1, 1) for sy in (-1, 1)]


def test_layout_constraints(worlds):
    half_t = (wg.TABLE_SIZE[0] / 2, wg.TABLE_SIZE[1] / 2)
    for w in worlds:
        assert all(abs(x) < wg.ROOM_HALF and abs(y) < wg.ROOM_HALF
                   for x, y in _rect_corners(w.table, half_t)), w.seed
        dx, dy = w.target_offset
        assert abs(dx) <= 0.6 and abs(dy) <= 0.3
        assert [c.color for c in w.cubes] == ["blue", "pink", "orange", "yellow", "black"]
        for i, a in enumerate(w.cubes):
            corners = _rect_corners(a.pose, (0.2, 0.2))
            assert all(abs(x) < wg.ROOM_HALF and abs(y) < wg.ROOM_HALF for x, y in corners)
            # spawn footprint (0.5 x 0.5 with wheels) never overlapped by a cube
            assert math.hypot(a.pose.x, a.pose.y) > wg.ROBOT_RADIUS + 0.2 * math.sqrt(2)
            d_table = float(wg.point_rect_distance(np.array([p[0] for p in corners]),
                                                np.array([p[1] for p in corners]), w.table, half_t).min())
            assert d_table >= wg.CLEARANCE - 1e-9, (w.seed, d_table)
            for b in w.cubes[i + 1:]:
                assert math.hypot(a.pose.x - b.pose.x, a.pose.y - b.pose.y) >= 0.4 + wg.CLEARANCE


def _clearance(w, x, y):
    """Exact distance from a point to the nearest wall, cube or table (m)."""
    d = [wg.ROOM_HALF - abs(x), wg.ROOM_HALF - abs(y),
         float(wg.point_rect_distance(np.array(x), np.array(y), w.table,
                                   (wg.TABLE_SIZE[0] / 2, wg.TABLE_SIZE[1] / 2)))]
    d += [float(wg.point_rect_distance(np.array(x), np.array(y), c.pose, (0.2, 0.2))) for c in w.cubes]
    return min(d)


def test_every_world_has_a_verified_route(worlds):
    """Independent check of the generator's promise: walk the route it finds and measure
    the footprint's clearance with exact geometry, then the straight final leg."""
    for w in worlds:
        staging = wg.staging_pose(w.table, w.target_offset)
        path = wg.find_route(w, goal=staging)
        assert path is not None, f"seed {w.seed} unsolvable"
        steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
        assert steps.max() <= wg.GRID_RESOLUTION + 1e-9  # connected
        assert np.hypot(*path[0]) < wg.GRID_RESOLUTION
        assert math.hypot(path[-1][0] - staging.x, path[-1][1] - staging.y) < wg.GRID_RESOLUTION
        worst = min(_clearance(w, x, y) for x, y in path)
        assert worst >= wg.ROBOT_RADIUS, f"seed {w.seed}: route passes {worst:.3f} m from an obstacle"
        leg = np.linspace((staging.x, staging.y), (w.approach.x, w.approach.y), 10)
        for x, y in leg:
            cubes_only = min([wg.ROOM_HALF - abs(x), wg.ROOM_HALF - abs(y)] +
                             [float(wg.point_rect_distance(np.array(x), np.array(y), c.pose, (0.2, 0.2)))
                              for c in w.cubes])
            assert cubes_only >= wg.ROBOT_RADIUS


def test_route_check_rejects_a_walled_off_table():
    w = wg.generate_world(3)
    # ring of cubes around the spawn: nothing can get out
    ring = [wg.Cube(f"c{k}", "blue", (0, 0, 1, 1),
                    wg.Pose2D(1.0 * math.cos(k * math.pi / 8), 1.0 * math.sin(k * math.pi / 8), 0.0))
            for k in range(16)]
    blocked = wg.WorldSpec(seed=3, table=w.table, target_offset=w.target_offset, cubes=ring,
                           approach=w.approach)
    assert not wg.solvable(blocked)
    assert wg.solvable(w)


def test_semantic_map_leaves_the_target_out():
    m = wg.generate_world(9).semantic_map().to_dict()
    assert set(m) == {"frame_id", "seed", "room", "table", "obstacles"}
    assert "target" not in str(m).lower()
    assert len(m["obstacles"]) == 5 and len(m["table"]["legs"]) == 4


def test_approach_pose_faces_the_nearest_long_edge():
    table = wg.Pose2D(1.0, 2.0, 0.3)
    for dy in (-0.3, -0.1, 0.1, 0.3):
        a = wg.approach_pose(table, (0.2, dy))
        lx, ly = wg.world_to_table(table, a.x, a.y)
        assert math.copysign(1, ly) == math.copysign(1, dy)
        assert abs(lx - 0.2) < 1e-9
        assert abs(ly) - wg.TABLE_SIZE[1] / 2 >= wg.APPROACH_GAP + wg.ROBOT_HALF_LENGTH - 1e-9
        # facing the table: heading points from the pose towards the table centre line
        hx, hy = math.cos(a.yaw), math.sin(a.yaw)
        tx, ty = table.x - a.x, table.y - a.y
        assert hx * tx + hy * ty > 0
