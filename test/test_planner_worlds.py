"""The planner core on generated worlds: from the spawn to the grasp approach pose of 200
worlds, a path exists (unless the straight drive into the approach pose runs a wheel
into an obstacle) and every pose of it keeps the footprint, wheels included, clear of the
true obstacles (checked here independently of the planner, on world_gen's geometry);
the base turns onto the final leg where the planner checked that turn."""
import math

import numpy as np
import pytest
from navgrasp_common.core.pose import Pose2D
from navgrasp_eval.nav_geometry import HALF_LENGTH, HALF_WIDTH, footprint_gap, polygon_gap, rect_corners
from navgrasp_common.core.world_gen import APPROACH_GAP, TABLE_SIZE, generate_world

from planner.core.config import PlannerConfig
from planner.core.costmap import Costmap
from planner.core.follower import predict_pose
from planner.core.global_planner import SearchConfig, plan_path
from planner.core.navigator import Navigator, NavigatorConfig, NavState

WORLDS = 200
SPAWN = Pose2D(0.0, 0.0, 0.0)
MIN_GAP = 0.03  # m, least footprint-to-obstacle gap along any path (narrow passages exist)
NS = 1_000_000_000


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


ICR = SearchConfig().approach.icr_offset


def test_the_turning_point_drives_straight_into_the_place_it_turns_about(plans):
    # at a stop onto the final leg the base turns about its turning point P (ICR ahead):
    # the route ends where base_link is before that turn, so P arrives on the route's own
    # line at the point it turns about (the stop pose's P after the turn). Before, the
    # route ended at the stop pose itself and P's target lay up to ICR off that line.
    in_line = 0
    for seed, spec, res in plans:
        path = res.path
        if not res.ok or len(path.stops) < 2:
            continue
        k = path.stops[0]
        before, after = path.poses[k - 1], path.poses[k]
        p_before = before[:2] + ICR * np.array([math.cos(before[2]), math.sin(before[2])])
        p_after = after[:2] + ICR * np.array([math.cos(after[2]), math.sin(after[2])])
        if np.hypot(*(p_before - p_after)) < 1e-3:
            in_line += 1
            run = path.poses[max(k - 3, 1):k]  # the last 0.1 m at least (the corner before is rounded)
            assert np.ptp(np.unwrap(run[:, 2])) < 1e-6, seed
    stopping = sum(res.ok and len(res.path.stops) > 1 for _, _, res in plans)
    assert in_line >= 0.9 * stopping, (in_line, stopping)


def test_mission_world_227s_base_goal_turns_where_its_sweep_was_checked():
    # mission world 227 (2026-12-17): the FSM's base goal between the table and the east
    # wall, sent with the base near the spawn. P's target off the route's line made the
    # base curve to the stop and turn 9 cm nearer the wall than the staging point whose
    # sweep was checked; three drives to clear that turn, then a turn nobody checked put a
    # wheel on a table leg. On the kinematic model (one period of actuation latency, 20 Hz
    # poses) the base now turns there at once and keeps its footprint clear.
    spec = generate_world(227)
    world = spec.semantic_map()
    cfg = PlannerConfig()
    nav = Navigator(cfg, NavigatorConfig())
    nav.set_map(world)
    pose, goal = Pose2D(0.007, 0.002, -0.019), Pose2D(4.404, -2.092, 2.519)
    nav.set_goal(goal, NS, NS, pose)
    period, acting, seen, gaps = cfg.follower.control_period, (0.0, 0.0), pose, []
    for k in range(int(40.0 / period)):
        t = NS + int(round(k * period * NS))
        if k % 5 == 0:
            seen = pose
        command = nav.step(t, seen, t)
        assert not any(key.startswith("turn") for key, _ in nav.warnings), nav.warnings
        pose, acting = predict_pose(pose, *acting, period, cfg.follower.icr_offset), command
        gaps.append(footprint_gap(world, pose.x, pose.y, pose.yaw))
        if nav.status.state is not NavState.ACTIVE:
            break
    assert nav.status.state is NavState.SUCCEEDED, nav.status
    assert min(gaps) > 0.03
    assert math.hypot(pose.x - goal.x, pose.y - goal.y) < 0.015
