"""The path follower on a kinematic model of the base: actuation latency, a base turning
slower than commanded, acceleration limits, a turning point ahead of base_link."""
import dataclasses
import math

import numpy as np
import pytest
from kinematic_model import BaseModel, errors, simulate, step_pose
from maps import box, room_map
from navgrasp_common.core.pose import Pose2D, wrap_angle

from planner.core.costmap import Costmap
from planner.core.follower import (FollowerConfig, FollowerState, Mode, PathFollower, Track, follow,
                                   predict_pose)
from planner.core.global_planner import Path, plan_path

XY_TOL = 0.015  # m
YAW_TOL = math.radians(1.0)
ICR = 0.117  # m, the simulator's base turns on the spot about a point this far ahead
EPS = 1e-9


def straight_path() -> Path:
    xs = np.linspace(0.0, 2.0, 41)
    poses = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])
    return Path(poses, (len(poses) - 1,), Pose2D(2.0, 0.0, 0.0), 0)


def arc_path() -> Path:
    """A quarter circle of radius 1 m turning left, then 0.5 m straight."""
    a = np.linspace(-math.pi / 2, 0.0, 40)
    arc = np.column_stack([np.cos(a), 1.0 + np.sin(a), a + math.pi / 2])
    ys = np.linspace(1.0, 1.5, 11)[1:]
    leg = np.column_stack([np.ones_like(ys), ys, np.full_like(ys, math.pi / 2)])
    poses = np.vstack([arc, leg])
    poses[:-1, 2] = np.arctan2(np.diff(poses[:, 1]), np.diff(poses[:, 0]))
    return Path(poses, (len(poses) - 1,), Pose2D(1.0, 1.5, math.pi / 2), len(arc))


def planned_path() -> Path:
    """Around a cube to a pose facing back: a stop and a turn at the staging point."""
    cm = Costmap(room_map(obstacles=[box("c", 1.2, 0.1)]))
    res = plan_path(cm, Pose2D(0.0, 0.0, 0.0), Pose2D(2.6, 0.4, 2.2))
    assert res.ok and len(res.path.stops) == 2
    return res.path


PATHS = {"straight": straight_path, "arc": arc_path, "planned": planned_path}


def run(path: Path, latency: int, icr: float, start: Pose2D = Pose2D(0.0, 0.0, 0.0), plant_icr=None,
        **cfg_changes):
    cfg = dataclasses.replace(FollowerConfig(), icr_offset=icr, **cfg_changes)
    follower = PathFollower(cfg)
    follower.set_path(path)
    model = BaseModel(latency_steps=latency, turn_factor=0.95, icr_offset=icr if plant_icr is None else plant_icr)
    return cfg, model, simulate(follower, start, model)


@pytest.mark.parametrize("name", sorted(PATHS))
@pytest.mark.parametrize("latency", [0, 1, 3])
@pytest.mark.parametrize("icr", [0.0, ICR])
def test_converges_within_tolerance_without_oscillating(name, latency, icr):
    path = PATHS[name]()
    cfg, model, result = run(path, latency, icr)
    assert result.done and result.commands[-1].within_tolerance
    pos_err, yaw_err = errors(result, path.goal)
    assert pos_err < XY_TOL and yaw_err < YAW_TOL
    cmds = result.commands
    v = np.array([c.v for c in cmds])
    w = np.array([c.omega for c in cmds])
    # limits: speeds and accelerations
    assert np.abs(v).max() <= cfg.max_speed + EPS and np.abs(w).max() <= cfg.max_omega + EPS
    assert np.abs(np.diff(v)).max() <= cfg.max_accel * model.dt + EPS
    assert np.abs(np.diff(w)).max() <= cfg.max_alpha * model.dt + EPS
    # no overshoot: along the goal heading the base never passes the goal by more than 5 mm
    g = path.goal
    along = np.array([math.cos(g.yaw) * (p.x - g.x) + math.sin(g.yaw) * (p.y - g.y) for p in result.poses])
    near = np.array([math.hypot(p.x - g.x, p.y - g.y) < 0.3 for p in result.poses])
    assert along[near].max() < 0.005
    # the final turn settles without swinging back and forth
    modes = [c.mode for c in cmds]
    last_align = max(i for i, m in enumerate(modes) if m is not Mode.ALIGN and m is not Mode.DONE) + 1
    w_final = w[last_align:]
    signs = np.sign(w_final[np.abs(w_final) > 1e-3])
    assert np.count_nonzero(np.diff(signs)) <= 1


def circle_path(radius: float) -> Path:
    """1 m straight along +x at y = -radius, then half a circle of ``radius`` about the
    origin turning left."""
    a = np.linspace(-math.pi / 2, math.pi / 2, int(radius * math.pi / 0.05) + 1)
    pre = np.column_stack([np.linspace(-1.0, 0.0, 21)[:-1], np.full(20, -radius), np.zeros(20)])
    poses = np.vstack([pre, np.column_stack([radius * np.cos(a), radius * np.sin(a), a + math.pi / 2])])
    poses[:-1, 2] = np.arctan2(np.diff(poses[:, 1]), np.diff(poses[:, 0]))
    return Path(poses, (len(poses) - 1,), Pose2D(*poses[-1]), None)


@pytest.mark.parametrize("radius, worst", [(0.3, 0.03), (0.5, 0.02), (1.0, 0.01)])
def test_base_link_stays_on_a_curve(radius, worst):
    """The base turning about a point 0.117 m ahead, 20 ms steps, one step of latency:
    base_link keeps to the arc (before: 2.4-3.2 cm inside, up to 4.2 cm, the PID taking
    the curve's own bearing for an error)."""
    cfg = dataclasses.replace(FollowerConfig(), icr_offset=ICR)
    follower = PathFollower(cfg)
    follower.set_path(circle_path(radius))
    run = simulate(follower, Pose2D(-1.0, -radius, 0.0), BaseModel(dt=0.02, latency_steps=1, icr_offset=ICR))
    on_arc = [math.hypot(p.x, p.y) - radius for p in run.poses if p.x > 0.05 * radius or p.y > 0.0]
    assert len(on_arc) > 20
    assert abs(float(np.median(on_arc))) <= 0.012
    assert float(np.abs(on_arc).max()) <= worst


def test_turns_on_the_spot_first_when_facing_away():
    path = straight_path()
    _, _, result = run(path, 2, ICR, start=Pose2D(0.0, 0.0, math.pi - 0.2))
    assert result.done
    assert result.commands[0].mode is Mode.TURN
    pos_err, yaw_err = errors(result, path.goal)
    assert pos_err < XY_TOL and yaw_err < YAW_TOL


def test_a_turning_point_mismatch_still_reaches_the_issue_tolerance():
    # the follower steers a point 0.117 m ahead, the base is an ideal differential drive
    path = planned_path()
    _, _, result = run(path, 3, ICR, plant_icr=0.0)
    pos_err, yaw_err = errors(result, path.goal)
    assert result.done and pos_err < 0.03 and yaw_err < math.radians(2.0)


def test_slows_down_near_obstacles_and_the_end():
    cfg = dataclasses.replace(FollowerConfig(), max_accel=100.0)  # targets, not the rate limit
    track = Track.of(straight_path(), cfg.icr_offset)
    state = FollowerState(v=cfg.max_speed, prev_t=0.0)
    free, _ = follow(cfg, track, state, Pose2D(0.3, 0.0, 0.0), 0.01, (cfg.max_speed, 0.0), cost=0.0)
    tight, _ = follow(cfg, track, state, Pose2D(0.3, 0.0, 0.0), 0.01, (cfg.max_speed, 0.0), cost=1.0)
    assert free.v == pytest.approx(cfg.max_speed)
    assert tight.v == pytest.approx(cfg.max_speed * (1.0 - cfg.obstacle_slowdown))
    d = 0.05  # m left (the turning point aims icr_offset past the goal, base_link at it)
    near_end, _ = follow(cfg, track, state, Pose2D(2.0 - d, 0.0, 0.0), 0.01, (0.4, 0.0))
    assert near_end.v == pytest.approx(math.sqrt(2 * cfg.stop_decel * d))
    # with the real limit the speed falls at max_accel
    slow = FollowerConfig()
    cmd, _ = follow(slow, track, state, Pose2D(2.0 - d, 0.0, 0.0), 0.01, (0.4, 0.0))
    assert cmd.v == pytest.approx(cfg.max_speed - slow.max_accel * 0.01)


def test_pid_integral_is_clamped_and_derivative_uses_sim_time():
    cfg = dataclasses.replace(FollowerConfig(), derivative_tau=0.0, nav_ki=1.0)
    track = Track.of(straight_path(), cfg.icr_offset)
    state = FollowerState()
    pose = Pose2D(0.0, 0.3, 0.4)  # off the path, heading away from the lookahead point
    for k in range(300):
        _, state = follow(cfg, track, state, pose, 0.01 * k)
    assert abs(state.integral) <= cfg.integral_limit + EPS
    # the same error change over twice the time: half the derivative
    s1 = dataclasses.replace(state, prev_error=0.0, prev_t=0.0)
    _, a = follow(cfg, track, s1, Pose2D(0.0, 0.0, -0.1), 0.01)
    _, b = follow(cfg, track, s1, Pose2D(0.0, 0.0, -0.1), 0.02)
    assert a.derivative == pytest.approx(2.0 * b.derivative) and a.derivative != 0.0


def test_the_same_instant_twice_repeats_the_command():
    cfg = FollowerConfig()
    track = Track.of(arc_path(), cfg.icr_offset)
    cmd1, s1 = follow(cfg, track, FollowerState(), Pose2D(0.0, -0.01, 0.0), 0.0)
    cmd2, s2 = follow(cfg, track, s1, Pose2D(0.0, -0.01, 0.0), 0.1)
    cmd3, s3 = follow(cfg, track, s2, Pose2D(0.0, -0.01, 0.0), 0.1)
    assert (cmd3.v, cmd3.omega) == (cmd2.v, cmd2.omega) and s3 == s2


@pytest.mark.parametrize("icr", [0.0, ICR])
def test_predict_pose_matches_the_model(icr):
    pose = Pose2D(1.0, -0.5, 0.7)
    v, w, dt = 0.3, 0.8, 0.01
    stepped = pose
    for _ in range(5):
        stepped = step_pose(stepped, v, w, icr, dt)
    predicted = predict_pose(pose, v, w, 5 * dt, icr)
    assert math.hypot(predicted.x - stepped.x, predicted.y - stepped.y) < 1e-6
    assert abs(wrap_angle(predicted.yaw - stepped.yaw)) < 1e-9


def test_after_a_long_silence_or_time_going_back_the_base_is_taken_as_stopped():
    cfg = FollowerConfig()
    track = Track.of(straight_path(), cfg.icr_offset)
    moving = FollowerState(v=0.5, omega=0.3, prev_t=10.0, integral=0.2)
    for t in (20.0, 5.0):  # 10 s later (the bridge's watchdog stopped the base); a reset
        cmd, state = follow(cfg, track, moving, Pose2D(0.5, 0.0, 0.0), t)
        assert abs(cmd.v) <= cfg.max_accel * cfg.control_period + EPS
        assert abs(cmd.omega) <= cfg.max_alpha * cfg.control_period + EPS
        assert state.prev_t == t


def test_a_goal_at_the_start_with_another_heading_is_a_turn_nearly_on_the_spot():
    cm = Costmap(room_map())
    goal = Pose2D(0.0, 0.0, math.pi / 2)
    res = plan_path(cm, Pose2D(0.0, 0.0, 0.0), goal)
    assert res.ok and res.path.length < 1e-9
    for icr in (0.0, ICR):  # the base's turning point moves base_link: a short drive, then the turn
        _, _, result = run(res.path, 1, icr)
        pos_err, yaw_err = errors(result, goal)
        assert result.done and pos_err < XY_TOL and yaw_err < YAW_TOL
        assert max(math.hypot(p.x, p.y) for p in result.poses) < 0.3


@pytest.mark.parametrize("can_retreat, mode", [(True, Mode.RETREAT), (False, Mode.DONE)])
def test_aligned_beside_the_goal_it_retries_only_with_room_behind(can_retreat, mode):
    """Stopped and aligned 3 cm beside the goal: a retreat for a retry, or, with no room
    behind, done at once outside the tolerance."""
    path = straight_path()
    cfg = FollowerConfig()
    follower = PathFollower(cfg)
    follower.set_path(path)
    state = dataclasses.replace(follower.state, mode=Mode.ALIGN, prev_t=1.0)
    cmd, state = follow(cfg, follower.track, state, Pose2D(2.0, 0.03, 0.0), 1.01, (0.0, 0.0), 0.0, can_retreat)
    assert state.mode is mode
    assert cmd.within_tolerance is False
    assert cmd.done is (mode is Mode.DONE)



def test_a_retreat_backs_up_retreat_distance_along_the_goal_heading_not_along_a_sideways_leg():
    """Seed 128 in the mission: the base stopped 2.8 cm beside its goal (the same heading),
    so the plan was a 3 cm direct leg pointing mostly sideways. The retreat for a retry
    measured how far it had backed along that leg's direction, not along the heading it
    backs up on: it reversed 0.54 m instead of 0.30 m, into the wall behind."""
    cm = Costmap(room_map())
    goal = Pose2D(0.0, 0.0, -math.pi / 2)
    start = Pose2D(-0.02, 0.019, goal.yaw)  # 2 cm beside, 1.9 cm short of the goal
    res = plan_path(cm, start, goal)
    assert res.ok and res.path.length < 0.05
    cfg = FollowerConfig()
    follower = PathFollower(cfg)
    follower.set_path(res.path)
    leg_dir = follower.track.legs[-1].direction
    assert abs(float(np.dot(leg_dir, [math.cos(goal.yaw), math.sin(goal.yaw)]))) < 0.8  # the leg points sideways
    p = start.apply(cfg.icr_offset, 0.0)
    follower.state = dataclasses.replace(follower.state, mode=Mode.RETREAT, prev_t=0.0, retries=1,
                                         retreat_from=(float(p[0]), float(p[1])))
    pose, v, t = start, 0.0, 0.0
    while follower.state.mode is Mode.RETREAT and t < 10.0:
        t += 0.01
        cmd = follower.step(pose, t, velocity=(v, 0.0))
        v = cmd.v
        pose = step_pose(pose, cmd.v, cmd.omega, cfg.icr_offset, 0.01)
    backed = math.hypot(pose.x - start.x, pose.y - start.y)
    assert follower.state.mode is Mode.TRACK
    assert cfg.retreat_distance - 0.01 <= backed <= cfg.retreat_distance + 0.02
