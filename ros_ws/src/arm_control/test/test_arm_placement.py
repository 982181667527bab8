"""Base placement: facing the nearest long edge, 8 cm clear, valid over the tolerance box."""
import dataclasses
import math

import numpy as np
import pytest

from arm_control.core.placement import (LONG_MINUS, LONG_PLUS, BasePlacer, PlacementConfig, footprint_gap,
                                        needs_new_base_goal, pose_facing_edge, tolerance_offsets)
from navgrasp_common.core.pose import Pose2D, wrap_angle
from navgrasp_common.core.semantic_map import Obstacle, Room, SemanticMap, Walls

from arm_fixtures import make_table, target_on

SPOTS = [(-0.6, -0.3), (0.6, 0.3), (0.0, 0.0), (-0.3, 0.25), (0.45, -0.05)]


def _map(table, obstacles=()):
    room = Room((10.0, 10.0, 10.0), Walls(-5.0, 5.0, -5.0, 5.0), 0.1)
    return SemanticMap("map", 0, room, table, tuple(obstacles))


@pytest.fixture(scope="module")
def placements(arm, table):
    smap = _map(table)
    return {spot: arm.placer.place(target_on(table, *spot), table, smap) for spot in SPOTS}


def test_tolerance_box_samples():
    cfg = PlacementConfig()
    offsets = tolerance_offsets(cfg)
    assert len(offsets) == 27 and len(set(offsets)) == 27
    assert all(abs(x) == 0.05 and abs(y) == 0.05 and abs(a) == pytest.approx(math.radians(3)) for x, y, a in offsets[:8])
    assert offsets[-1] == (0.0, 0.0, 0.0)


def test_pose_facing_each_edge(table):
    local = (0.2, 0.1)
    p = pose_facing_edge(table, local, LONG_PLUS, 0.5)
    lx, ly = table.to_local(p.x, p.y)
    assert lx == pytest.approx(0.2) and ly == pytest.approx(0.4 + 0.5)
    assert wrap_angle(p.yaw - (table.pose.yaw - math.pi / 2)) == pytest.approx(0.0, abs=1e-12)
    ahead = p.apply(0.5, 0.0)  # 0.5 m ahead of the base: the edge
    assert table.to_local(*ahead)[1] == pytest.approx(0.4)
    m = pose_facing_edge(table, local, LONG_MINUS, 0.5)
    assert table.to_local(m.x, m.y)[1] == pytest.approx(-0.9)


def test_every_spot_gets_a_base_goal(placements, table):
    for spot, pl in placements.items():
        assert pl.ok, (spot, pl.reason)
        side = LONG_PLUS if spot[1] >= 0 else LONG_MINUS  # the long edge nearest the target
        assert pl.edge == side
        gap = footprint_gap(pl.pose, PlacementConfig(), table.pose, (0.75, 0.4))
        assert gap == pytest.approx(pl.front_gap, abs=1e-6) and gap >= 0.08 - 1e-9
        lx, _ = table.to_local(pl.pose.x, pl.pose.y)
        assert lx == pytest.approx(spot[0], abs=1e-9)  # level with the target along the edge
        assert pl.plan.ok and pl.worst_margin >= 0.0
        assert math.hypot(pl.pose.x - pl.target_map[0], pl.pose.y - pl.target_map[1]) == pytest.approx(
            pl.target_distance)


def test_base_goal_survives_the_tolerance_box(arm, placements, table):
    """Re-plan here at the box's corners (the placer checked all 27 samples)."""
    for spot in ((0.6, 0.3), (0.0, 0.0)):
        pl = placements[spot]
        for dx, dy, da in tolerance_offsets(PlacementConfig())[:8]:
            base = pl.pose.compose(Pose2D(dx, dy, da))
            plan = arm.planner.plan(pl.target_map, base, table)
            assert plan.ok, (spot, (dx, dy, da), plan.reason)
            assert footprint_gap(base, PlacementConfig(), table.pose, (0.75, 0.4)) > 0.0


def test_distance_comes_from_the_margins(placements):
    gaps = {spot: pl.front_gap for spot, pl in placements.items()}
    assert len(set(round(g, 2) for g in gaps.values())) >= 2 or all(g == 0.08 for g in gaps.values())
    for pl in placements.values():
        assert pl.gaps and max(m for _, m in pl.gaps) == pytest.approx(pl.plan.margin)


def test_unreachable_target_says_why(arm):
    wide = make_table(Pose2D(0.0, 3.0, 0.0))
    wide = type(wide)(wide.pose, (1.5, 2.4), wide.height, wide.top_thickness, wide.leg_size, wide.legs)
    pl = arm.placer.place(target_on(wide, 0.0, 0.0), wide, _map(wide))  # 1.2 m from either long edge
    assert not pl.ok and pl.pose is None
    assert pl.reason.startswith("no base pose keeps the grasp valid")


def test_mapped_cube_in_the_way(arm, table):
    spot = (0.0, 0.3)
    free = arm.placer.place(target_on(table, *spot), table, _map(table))
    assert free.ok
    cube = Obstacle("obstacle0", "blue", Pose2D(free.pose.x, free.pose.y, 0.0), (0.4, 0.4, 0.4), 10.0)
    blocked = arm.placer.place(target_on(table, *spot), table, _map(table, [cube]))
    if blocked.ok:  # another gap or the other edge
        assert footprint_gap(blocked.pose, PlacementConfig(), cube.pose, (0.2, 0.2)) >= 0.05
    else:
        assert "obstacle0" in blocked.reason or "no base pose" in blocked.reason


def test_needs_new_base_goal(placements):
    pl = placements[(0.0, 0.0)]
    t = pl.target_map
    assert not needs_new_base_goal(pl, t)
    assert not needs_new_base_goal(pl, t + np.array([0.02, 0.0, 0.0]))
    assert needs_new_base_goal(pl, t + np.array([0.02, 0.02, 0.0]))  # 2.8 cm > 2.5 cm
    assert needs_new_base_goal(pl, t + np.array([0.0, 0.0, 0.03]))
    assert needs_new_base_goal(None, t)


def test_an_edge_with_a_wall_close_behind_is_tried_after_the_roomy_one(arm):
    """A table 0.95 m from the wall at y = -5, the target nearer its -y edge: from there the
    base would stand with its back 0.62 m from the wall (no room to drive in straight), so
    the +y edge is chosen, where the grasp also reaches; in the open, the nearest edge.
    A target the +y edge cannot reach still gets the cramped edge."""
    near_wall = make_table(Pose2D(0.0, -3.65, 0.0))
    spot = (0.0, -0.08)
    pl = arm.placer.place(target_on(near_wall, *spot), near_wall, _map(near_wall))
    assert pl.ok, pl.reason
    assert pl.edge == LONG_PLUS
    assert Walls(-5.0, 5.0, -5.0, 5.0).room_behind(pl.pose.x, pl.pose.y, pl.pose.yaw) >= PlacementConfig().approach_room
    open_table = make_table(Pose2D(0.0, 0.0, 0.0))
    free = arm.placer.place(target_on(open_table, *spot), open_table, _map(open_table))
    assert free.ok and free.edge == LONG_MINUS
    far = arm.placer.place(target_on(near_wall, 0.0, -0.12), near_wall, _map(near_wall))
    assert far.ok and far.edge == LONG_MINUS


def test_a_cramped_edge_keeps_room_to_turn_by_the_wall(arm):
    """World 111: the table 0.85 m from the wall at y = -5 at its narrowest, the target
    about 0.2 m from the -y edge, which the +y edge cannot reach; the estimate is one
    perception gave in a mission. The base stands in the corridor between table and
    wall, where it cannot drive in straight: it keeps ``turn_room`` to the wall (it
    arrives along the corridor and turns in place there). Without that rule the best
    margin was a side grasp from 0.30 m, the base's back 13 cm from the wall."""
    tight = make_table(Pose2D(-3.5631, -3.7267, 0.2384))
    estimate = (-3.396, -3.894, 0.681)
    walls = Walls(-5.0, 5.0, -5.0, 5.0)
    cfg = PlacementConfig()
    pl = arm.placer.place(estimate, tight, _map(tight))
    assert pl.ok, pl.reason
    assert pl.edge == LONG_MINUS
    assert walls.room_behind(pl.pose.x, pl.pose.y, pl.pose.yaw) < cfg.approach_room
    assert walls.contains(pl.pose.x, pl.pose.y, cfg.turn_room)
    loose = BasePlacer(arm.placer.planner, dataclasses.replace(cfg, turn_room=0.0))
    old = loose.place(estimate, tight, _map(tight))
    assert old.ok and not walls.contains(old.pose.x, old.pose.y, cfg.turn_room)


def test_a_current_base_goal_is_kept_while_it_still_passes(arm, table):
    """A refined estimate 2 cm on along the edge: the current goal still passes every
    check for it, so it stays (a fresh placement would move the base a few cm); an
    estimate 0.9 m on is out of its reach: a fresh placement."""
    smap = _map(table)
    first = arm.placer.place(target_on(table, 0.3, -0.2), table, smap)
    assert first.ok
    moved = target_on(table, 0.32, -0.2)
    kept = arm.placer.place(moved, table, smap, keep=first.pose)
    fresh = arm.placer.place(moved, table, smap)
    assert kept.ok and kept.pose == first.pose and kept.edge == first.edge
    assert kept.front_gap == pytest.approx(first.front_gap, abs=1e-6)
    assert fresh.pose != first.pose  # without the goal to keep: levelled with the new estimate
    far = arm.placer.place(target_on(table, -0.6, -0.2), table, smap, keep=first.pose)
    assert far.ok and far.pose != first.pose
