"""Grasp planning for targets across the table: the chosen grasp and its three poses."""
import math

import numpy as np
import pytest

from arm_control.core.frames import map_to_base_point
from arm_control.core.grasp import ABOVE, TOP_DOWN, parse_candidate
from navgrasp_common.core.pose import Pose2D

from arm_fixtures import TARGET_HEIGHT, approach_pose, make_table, target_on

GRID = [(dx, dy) for dx in (-0.6, -0.3, 0.0, 0.3, 0.6) for dy in (-0.3, 0.0, 0.3)]
RADIUS = 0.04  # m


def _finger_corners(arm, q, opening):
    """(N, 3) corners of both finger pads (base_link) at configuration q."""
    F = arm.chain.link_frames(q, arm.chain.finger_positions_for(opening))
    pts = []
    for piece in arm.solver.checker.pieces:
        if piece.name.endswith("finger_link"):
            T = F[piece.name] @ piece.frame
            for sx in (-1, 1):
                for sy in (-1, 1):
                    for sz in (-1, 1):
                        pts.append(T[:3, :3] @ (piece.half * (sx, sy, sz)) + T[:3, 3])
    return np.array(pts)


@pytest.fixture(scope="module")
def plans(arm, table):
    out = {}
    for dx, dy in GRID:
        base = approach_pose(table, dx, dy)
        out[(dx, dy)] = (base, arm.planner.plan(target_on(table, dx, dy), base, table))
    return out


def test_every_spot_on_the_table_has_a_valid_grasp(plans):
    failed = {k: p.reason for k, (_, p) in plans.items() if not p.ok}
    assert not failed, failed
    for _, plan in plans.values():
        assert parse_candidate(plan.candidate)
        assert all(v >= 0.0 for v in plan.margins.values()), plan.margins
        assert plan.margin == min(plan.margins.values())
        # the chosen grasp has at least the margin of every other valid one
        for alt in plan.alternatives:
            if alt.ok:
                assert alt.margin <= plan.margin + 1e-12


def test_grasp_pose_holds_the_cylinder(arm, plans, table):
    for (dx, dy), (base, plan) in plans.items():
        centre = map_to_base_point(base, target_on(table, dx, dy))
        top, bottom = centre[2] + TARGET_HEIGHT / 2, centre[2] - TARGET_HEIGHT / 2
        T = arm.chain.tcp_pose(plan.grasp.joints)
        assert np.linalg.norm(T[:3, 3] - plan.grasp.target.position) <= 0.005
        corners = _finger_corners(arm, plan.grasp.joints, plan.open_opening)
        # the pads straddle the axis across the diameter, clear of it while open
        closing = T[:3, 1]
        side = (corners - centre) @ closing
        assert np.all(np.abs(side) > RADIUS) and np.any(side > 0) and np.any(side < 0)
        # their grip lies on the cylinder: below its top, above the table with clearance
        assert corners[:, 2].min() < top - 0.02
        assert corners[:, 2].min() >= bottom + arm.solver.config.table_clearance - 1e-9
        if plan.kind == TOP_DOWN:
            np.testing.assert_allclose(T[:3, 0], (0, 0, -1), atol=1e-6)
        else:
            assert abs(T[2, 0]) < 1e-6  # side grasp: approach horizontal, fingers closing horizontally
            assert abs(closing[2]) < 1e-6
            assert T[2, 3] == pytest.approx(centre[2], abs=1e-6)


def test_pregrasp_clears_the_cylinder_and_lift_rises(arm, plans, table):
    for (dx, dy), (base, plan) in plans.items():
        centre = map_to_base_point(base, target_on(table, dx, dy))
        top = centre[2] + TARGET_HEIGHT / 2
        kind, mode = parse_candidate(plan.candidate)
        g = arm.chain.tcp_pose(plan.grasp.joints)[:3, 3]
        p = arm.chain.tcp_pose(plan.pregrasp.joints)[:3, 3]
        lift = arm.chain.tcp_pose(plan.lift.joints)[:3, 3]
        corners = _finger_corners(arm, plan.pregrasp.joints, plan.open_opening)
        if mode == ABOVE:
            np.testing.assert_allclose(p - g, (0, 0, 0.10), atol=1e-6)
            assert corners[:, 2].min() > top  # the open pads are above the cylinder
            # the descent moves the lift only: a vertical line
            for q in plan.approach_path:
                np.testing.assert_allclose(q[1:], plan.grasp.joints[1:], atol=1e-12)
        else:
            radial = np.linalg.norm((corners - centre)[:, :2], axis=1)
            assert radial.min() > RADIUS
        np.testing.assert_allclose(lift - g, (0, 0, 0.10), atol=1e-6)
        assert plan.pregrasp.validation.ok and plan.lift.validation.ok
        assert plan.open_opening == 0.11 and plan.close_opening == 0.03 and plan.hold_opening == pytest.approx(0.08)


def test_grasp_kinds_chosen(plans):
    kinds = {p.kind for _, p in plans.values()}
    assert kinds <= {"side", "angled", "top_down"} and kinds


def test_no_grasp_out_of_reach_says_why(arm, table):
    base = approach_pose(table, 0.0, 0.3)
    far = table.to_world(0.0, -0.45)  # beyond the far edge, 1.25 m away
    plan = arm.planner.plan((far[0], far[1], 0.685), base, table)
    assert not plan.ok and plan.reason.startswith("no valid grasp")
    for name in arm.planner.config.candidates:
        assert name in plan.reason


def test_plan_follows_the_estimate(arm, table):
    base = approach_pose(table, 0.1, 0.1)
    t0 = np.array(target_on(table, 0.1, 0.1))
    a = arm.planner.plan(t0, base, table)
    b = arm.planner.plan(t0 + np.array([0.02, 0.0, 0.0]), base, table)
    assert a.ok and b.ok
    assert np.linalg.norm(b.target_base - a.target_base) == pytest.approx(0.02)
    if a.candidate == b.candidate:  # the grasp point moves with it (its offset turns with the bearing)
        moved = np.asarray(b.grasp.target.position) - np.asarray(a.grasp.target.position)
        assert abs(np.linalg.norm(moved) - 0.02) < 0.005


def test_transit_from_the_carry_pose(arm, table):
    from arm_control.core.phases import CARRY_POSE
    base = approach_pose(table, -0.2, -0.1)
    plan = arm.planner.plan(target_on(table, -0.2, -0.1), base, table, start=np.array(CARRY_POSE))
    assert plan.ok and len(plan.transit_path) >= 2
    np.testing.assert_allclose(plan.transit_path[0], CARRY_POSE)
    np.testing.assert_allclose(plan.transit_path[-1], plan.pregrasp.joints)


def test_grasp_without_a_table_nearby(arm):
    plan = arm.planner.plan((0.6, 0.0, 0.5), Pose2D(0.0, 0.0, 0.0), make_table(Pose2D(4.0, 4.0, 0.0)))
    assert plan.ok
    assert math.isfinite(plan.margin)
