"""The planner core on generated worlds: from the spawn to the grasp approach pose of 200
worlds, a path exists and every pose of it keeps the footprint clear of the true
obstacles (checked here independently of the planner, on world_gen's geometry)."""
import importlib.util
import math
import pathlib
import sys

import numpy as np
import pytest
from navgrasp_common.core.pose import Pose2D
from sim_bridge.core.world_gen import APPROACH_GAP, CUBE_SIZE, ROOM_HALF, TABLE_SIZE, generate_world

if importlib.util.find_spec("planner") is None:  # not installed with the workspace yet: the source tree
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "ros_ws" / "src" / "planner"))

from planner.core.costmap import Costmap  # noqa: E402
from planner.core.global_planner import plan_path  # noqa: E402

WORLDS = 200
HALF_LENGTH = 0.25  # m, base_link to the footprint's front and rear faces (wheels included)
HALF_WIDTH = 0.25  # m, to the wheels' outer faces
SPAWN = Pose2D(0.0, 0.0, 0.0)
MIN_GAP = 0.03  # m, least footprint-to-obstacle gap along any path (narrow passages exist)


def rect_corners(cx, cy, yaw, hx, hy) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return np.column_stack([cx + c * local[:, 0] - s * local[:, 1], cy + s * local[:, 0] + c * local[:, 1]])


def _segment_distance(p, a, b) -> float:
    ab = b - a
    t = min(max(float(np.dot(p - a, ab) / np.dot(ab, ab)), 0.0), 1.0)
    return float(np.hypot(*(p - (a + t * ab))))


def overlapping(pa: np.ndarray, pb: np.ndarray) -> bool:
    """Two convex polygons overlap: no edge normal of either separates them."""
    for poly in (pa, pb):
        for k in range(len(poly)):
            edge = poly[(k + 1) % len(poly)] - poly[k]
            axis = np.array([-edge[1], edge[0]])
            a, b = pa @ axis, pb @ axis
            if a.max() <= b.min() or b.max() <= a.min():
                return False
    return True


def polygon_gap(pa: np.ndarray, pb: np.ndarray) -> float:
    """Distance (m) between two convex quadrilaterals; 0 when they overlap."""
    if overlapping(pa, pb):
        return 0.0
    return min(_segment_distance(p, q[k], q[(k + 1) % 4]) for pp, q in ((pa, pb), (pb, pa))
               for p in pp for k in range(4))


def footprint_gap(spec, x, y, yaw) -> float:
    """Least distance (m) from the footprint at (x, y, yaw) to a wall, the table or a cube."""
    fp = rect_corners(x, y, yaw, HALF_LENGTH, HALF_WIDTH)
    gap = float(min(ROOM_HALF - np.abs(fp).max(), math.inf))
    t = spec.table
    gap = min(gap, polygon_gap(fp, rect_corners(t.x, t.y, t.yaw, TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2)))
    for cube in spec.cubes:
        if math.hypot(cube.pose.x - x, cube.pose.y - y) > 1.5:
            continue
        gap = min(gap, polygon_gap(fp, rect_corners(cube.pose.x, cube.pose.y, cube.pose.yaw,
                                                    CUBE_SIZE / 2, CUBE_SIZE / 2)))
    return gap


@pytest.fixture(scope="module")
def plans():
    out = []
    for seed in range(WORLDS):
        spec = generate_world(seed)
        res = plan_path(Costmap(spec.semantic_map()), SPAWN, spec.approach)
        out.append((seed, spec, res))
    return out


def test_a_plan_exists_for_every_world(plans):
    failed = [(seed, res.failure, res.message) for seed, _, res in plans if not res.ok]
    assert not failed, failed


def test_every_pose_keeps_the_footprint_clear_of_the_true_obstacles(plans):
    worst = []
    for seed, spec, res in plans:
        if not res.ok:
            continue
        poses = res.path.poses
        assert np.allclose(poses[0, :2], [0.0, 0.0])
        goal = spec.approach
        assert np.allclose(poses[-1], [goal.x, goal.y, goal.yaw])
        gaps = np.array([footprint_gap(spec, *p) for p in poses])
        k = res.path.approach_from
        worst.append((float(gaps.min()), seed))
        assert gaps.min() > MIN_GAP, (seed, int(np.argmin(gaps)), gaps.min())
        tb = spec.table
        table_gap = polygon_gap(rect_corners(goal.x, goal.y, goal.yaw, HALF_LENGTH, HALF_WIDTH),
                                rect_corners(tb.x, tb.y, tb.yaw, TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2))
        assert k is not None and table_gap >= APPROACH_GAP - 1e-6, (seed, table_gap)  # 8 cm at the table
    assert len(worst) == WORLDS


def test_the_final_leg_drives_straight_into_the_approach(plans):
    for seed, spec, res in plans:
        if not res.ok:
            continue
        k = res.path.approach_from
        assert k is not None, seed
        leg = res.path.poses[k:]
        goal = spec.approach
        lateral = -math.sin(goal.yaw) * (leg[:, 0] - goal.x) + math.cos(goal.yaw) * (leg[:, 1] - goal.y)
        assert np.abs(lateral).max() < 1e-6 and np.allclose(leg[:, 2], goal.yaw), seed
