"""The planner core on generated worlds: from the spawn to the grasp approach pose of 200
worlds, a path exists (unless the straight drive into the approach pose runs a wheel
into an obstacle) and every pose of it keeps the footprint, wheels included, clear of the
true obstacles (checked here independently of the planner, on world_gen's geometry)."""
import math

import numpy as np
import pytest
from navgrasp_common.core.pose import Pose2D
from navgrasp_eval.nav_geometry import HALF_LENGTH, HALF_WIDTH, footprint_gap, polygon_gap, rect_corners
from navgrasp_common.core.world_gen import APPROACH_GAP, TABLE_SIZE, generate_world

from planner.core.costmap import Costmap
from planner.core.global_planner import plan_path

WORLDS = 200
SPAWN = Pose2D(0.0, 0.0, 0.0)
MIN_GAP = 0.03  # m, least footprint-to-obstacle gap along any path (narrow passages exist)


@pytest.fixture(scope="module")
def plans():
    out = []
    for seed in range(WORLDS):
        spec = generate_world(seed)
        res = plan_path(Costmap(spec.semantic_map()), SPAWN, spec.approach)
        out.append((seed, spec, res))
    return out


def _leg_overlaps(spec, back: float = 0.5) -> bool:
    """Does the straight drive into the approach pose, from ``back`` m behind it, put the
    footprint (the wheels' spheres included) on an obstacle of the true world?"""
    g = spec.approach
    world = spec.semantic_map()
    return any(footprint_gap(world, g.x - b * math.cos(g.yaw), g.y - b * math.sin(g.yaw), g.yaw) <= 0.0
               for b in np.linspace(0.0, back, 26))


def test_a_plan_exists_for_every_world_whose_approach_can_be_driven(plans):
    # an approach pose whose straight final leg runs a wheel into a cube (world 166: the
    # world generator checks the rectangle only) is refused as no_path
    failed = [(seed, res.failure, res.message) for seed, spec, res in plans
              if not res.ok and not (res.failure.value == "no_path" and _leg_overlaps(spec))]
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
        world = spec.semantic_map()
        gaps = np.array([footprint_gap(world, *p) for p in poses])
        k = res.path.approach_from
        worst.append((float(gaps.min()), seed))
        assert gaps.min() > MIN_GAP, (seed, int(np.argmin(gaps)), gaps.min())
        tb = spec.table
        table_gap = polygon_gap(rect_corners(goal.x, goal.y, goal.yaw, HALF_LENGTH, HALF_WIDTH),
                                rect_corners(tb.x, tb.y, tb.yaw, TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2))
        assert k is not None and table_gap >= APPROACH_GAP - 1e-6, (seed, table_gap)  # 8 cm at the table
    assert len(worst) == WORLDS - sum(not res.ok for _, _, res in plans)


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
