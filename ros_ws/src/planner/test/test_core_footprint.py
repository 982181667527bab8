"""The base's outline against obstacles where it turns on the spot: the footprint
rectangle and the wheels' collision spheres (discs in the floor plane, reaching 0.325 m
sideways), swept about the turning point."""
import math

import numpy as np
import pytest
from maps import box, room_map
from navgrasp_common.core.pose import Pose2D

from planner.core.costmap import Costmap, FootprintConfig
from planner.core.footprint import (obstacle_distance_at, poses_clear_mask, turn_poses, turn_sweep_clear,
                                    wheels_clear_mask)

ICR = 0.117  # m


def test_what_a_turn_sweeps_includes_the_wheels():
    fp = FootprintConfig()
    # about base_link: the wheel discs (0.270 + 0.1) reach beyond the rectangle's corners (0.354)
    assert fp.reach_from(0.0) == pytest.approx(math.hypot(0.15, 0.225) + 0.1)
    # about the turning point: the rear wheels 0.449 m, the rear corners 0.444 m
    assert fp.reach_from(ICR) == pytest.approx(math.hypot(0.15 + ICR, 0.225) + 0.1)
    assert fp.reach_from(ICR) > math.hypot(0.25 + ICR, 0.25)


def test_a_wheel_past_the_rectangle_touches_a_wall_the_rectangle_misses():
    cm = Costmap(room_map())
    beside = np.array([[0.0, 4.70, 0.0]])  # the left face 5 cm from the top wall, the wheels 2.5 cm into it
    assert poses_clear_mask(cm, beside, 0.03)[0]
    assert not wheels_clear_mask(cm, beside, 0.0)[0]
    assert wheels_clear_mask(cm, np.array([[0.0, 4.60, 0.0]]), 0.03)[0]


def test_the_sweep_depends_on_the_way_the_base_turns():
    """Heading along a wall, the turning point 0.45 m from it: a quarter turn away from
    the wall swings the rear wheel away, a quarter turn towards it swings the rear wheel
    up to the wall."""
    cm = Costmap(room_map())
    pose = Pose2D(0.0, 4.55, 0.0)
    assert turn_sweep_clear(cm, pose, math.pi / 2, ICR, 0.03)  # left: the front swings towards the wall
    assert not turn_sweep_clear(cm, pose, -math.pi / 2, ICR, 0.03)  # right: the rear-left wheel to 5.0 m
    assert turn_sweep_clear(cm, Pose2D(0.0, 4.45, 0.0), -math.pi / 2, ICR, 0.03)


def test_turn_poses_keep_the_turning_point():
    pose = Pose2D(1.0, 2.0, 0.3)
    poses = turn_poses(pose, -2.0, ICR, math.radians(3.0))
    px, py = pose.apply(ICR, 0.0)
    assert np.allclose(poses[:, 0] + ICR * np.cos(poses[:, 2]), px)
    assert np.allclose(poses[:, 1] + ICR * np.sin(poses[:, 2]), py)
    assert poses[0, 2] == pytest.approx(0.3) and poses[-1, 2] == pytest.approx(-2.0)
    assert np.all(np.abs(np.diff(poses[:, 2])) <= math.radians(3.0) + 1e-12)


def test_obstacle_distance_is_exact_to_mapped_rectangles_and_a_lower_bound_to_cells():
    cm = Costmap(room_map(obstacles=[box("c", 1.0, 0.0)]))
    d = obstacle_distance_at(cm, np.array([0.5, 0.0, 4.9]), np.array([0.0, 0.0, 0.0]))
    assert d[0] == pytest.approx(0.3) and d[1] == pytest.approx(0.8)  # 0.8: the inflation radius cap
    assert d[2] == pytest.approx(0.1)
    cm.mark_blocked(np.array([[-1.0, 0.0]]))
    got = float(obstacle_distance_at(cm, np.array([-0.6]), np.array([0.0]))[0])
    assert got <= 0.6 - 0.025 + 1e-6  # the marked cell's square is 0.375-0.4 m away at most


@pytest.mark.parametrize("goal", [
    Pose2D(3.95, -4.09, math.radians(106.3)),  # seed 100's base pose: the corner behind it
    Pose2D(-2.32, 4.21, math.radians(-93.7)),  # seed 128's: the wall 0.8 m behind
    Pose2D(3.01, 4.21, math.radians(-51.4)),  # seed 113's standoff
    Pose2D(4.3, 0.0, 0.0), Pose2D(-4.25, 4.2, math.radians(135.0)),
])
def test_a_staging_point_passes_the_check_of_the_turn_made_there(goal):
    """Where the planner chooses to stop and turn onto the final leg, the navigator's
    check of the sweep lets the base turn, from any heading it arrives at: the two use
    one model of the base (the old staging test used cell-centre distances and the
    rectangle's circles, and the check then sent the base away from its staging point
    in seed 100's corner)."""
    from planner.core.approach import ApproachConfig, choose_ending
    from planner.core.progress import ProgressConfig, turn_blocked
    cm = Costmap(room_map(table_pose=Pose2D(-3.0, -3.0, 0.0)))
    ending = choose_ending(cm, Pose2D(0.0, 0.0, 0.0), goal, ApproachConfig(), 0.03)
    assert ending is not None and ending.staging is not None
    st = ending.staging
    for arrive in np.linspace(-math.pi, math.pi, 24, endpoint=False):
        pose = Pose2D(st.x, st.y, float(arrive))
        # base_link where it stands after arriving so that the turning point is the staging one
        px, py = st.apply(ICR, 0.0)
        pose = Pose2D(px - ICR * math.cos(arrive), py - ICR * math.sin(arrive), float(arrive))
        # even with the check as strict as the staging point's margin
        strict = ProgressConfig(turn_clear_margin=ApproachConfig().turn_margin)
        assert not turn_blocked(strict, cm, pose, goal.yaw, ICR), (arrive, st)


@pytest.mark.parametrize("goal", [
    Pose2D(4.145, 1.058, math.radians(171.7)),  # seed 146's base pose: its back to the east wall
    Pose2D(3.95, -4.09, math.radians(106.3)),  # seed 100's: the corner behind it
])
def test_a_staging_point_leaves_room_for_the_turning_point_arriving_off(goal):
    """The base turns onto the final leg about its turning point P where P is when the
    follower starts the turn, not where the leg's end puts it: in seed 146 (arriving at
    60 deg for a final heading of 172 deg) P turned 7.5 cm beyond its target, toward the
    wall behind, and the turn's sweep touched the wall. With P that far off in any
    direction, the sweep about it still keeps 2 cm to every obstacle."""
    from planner.core.approach import ApproachConfig, choose_ending, turn_radius
    cfg = ApproachConfig()
    cm = Costmap(room_map(table_pose=Pose2D(3.27, 1.12, 1.43)))
    ending = choose_ending(cm, Pose2D(0.0, 0.0, 0.0), goal, cfg, 0.03)
    assert ending is not None and ending.staging is not None
    px, py = ending.staging.apply(cfg.icr_offset, 0.0)
    ang = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
    d = obstacle_distance_at(cm, px + 0.075 * np.cos(ang), py + 0.075 * np.sin(ang))
    assert d.min() >= turn_radius(cm.cfg.footprint, cfg.icr_offset) + 0.02, (ending, d.min())
