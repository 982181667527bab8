"""The goal's life (planner.core.navigator) on a hand-built map, no ROS: bad goals are
refused without motion, a goal is reached on an ideal base with the node's latency and
20 Hz poses, a base that never moves ends failed 'stuck' after the recoveries, and the
command history carries a pose forward like the base moves."""
import math
from dataclasses import replace

import pytest
from maps import HALF, box, room_map
from navgrasp_common.core.pose import Pose2D

from planner.core.config import PlannerConfig
from planner.core.follower import Mode, predict_pose
from planner.core.footprint import turn_poses
from planner.core.navigator import (NO_POSE, OUTSIDE_ROOM, STUCK, CommandHistory, Event, NavigatorConfig,
                                    Navigator, NavState, next_state)
from planner.core.progress import plan_turn_clearance, turn_blocked

NS = 1_000_000_000
STEP_NS = 10_000_000  # 100 Hz
LATENCY = 2  # control periods between a command and the base applying it
POSE_EVERY = 5  # a pose every 5 instants (20 Hz) ...
POSE_DELAY = 2  # ... used 2 instants after its stamp


def navigator():
    nav = Navigator(PlannerConfig(), NavigatorConfig())
    nav.set_map(room_map(obstacles=[box("c0", 1.5, 1.5)]))
    return nav


def drive(nav, start: Pose2D, seconds: float, moves: bool = True, trail=None):
    """Run the navigator against an ideal unicycle about the turning point (the node's
    timing: latency, 20 Hz poses read late); the base's final true pose (every one
    appended to ``trail`` if given)."""
    icr = nav.cfg.follower.icr_offset
    pose, queue, poses = start, [(0.0, 0.0)] * LATENCY, {}
    for k in range(int(seconds * 100)):
        now = k * STEP_NS
        if k % POSE_EVERY == 0:
            poses[now] = pose
        usable = max((s for s in poses if s <= now - POSE_DELAY * STEP_NS), default=None)
        v, w = nav.step(now, poses.get(usable), -1 if usable is None else usable)
        queue.append((v, w))
        applied = queue.pop(0)
        if moves:
            pose = predict_pose(pose, applied[0], applied[1], STEP_NS / NS, icr)
        if trail is not None:
            trail.append(pose)
        if nav.status.state is not NavState.ACTIVE:
            break
    return pose


def test_transitions():
    assert next_state(NavState.IDLE, Event.GOAL) is NavState.ACTIVE
    assert next_state(NavState.ACTIVE, Event.REACHED) is NavState.SUCCEEDED
    assert next_state(NavState.ACTIVE, Event.CANCEL) is NavState.CANCELED
    assert next_state(NavState.SUCCEEDED, Event.CANCEL) is NavState.IDLE
    assert next_state(NavState.FAILED, Event.REACHED) is NavState.FAILED


@pytest.mark.parametrize("goal, pose, reason", [
    (Pose2D(math.nan, 0.0, 0.0), Pose2D(0, 0, 0), "goal_nan"),
    (Pose2D(7.0, 0.0, 0.0), Pose2D(0, 0, 0), OUTSIDE_ROOM),
    (Pose2D(1.0, 0.0, 0.0), None, NO_POSE),
    (Pose2D(1.5, 1.5, 0.0), Pose2D(0, 0, 0), "goal_in_obstacle"),
])
def test_bad_goals_fail_with_their_reason_and_the_base_stays(goal, pose, reason):
    nav = navigator()
    nav.set_goal(goal, 5, 0, pose)
    assert nav.status.state is NavState.FAILED and nav.status.reason == reason
    assert nav.status.goal_stamp_ns == 5
    assert nav.step(STEP_NS, Pose2D(0, 0, 0), 0) == (0.0, 0.0)


def test_reaches_a_goal_around_a_cube_with_latency_and_late_poses():
    nav = navigator()
    goal = Pose2D(2.5, 2.5, math.pi / 2)
    nav.set_goal(goal, 1, 0, Pose2D(0.0, 0.0, 0.0))
    assert nav.status.state is NavState.ACTIVE
    end = drive(nav, Pose2D(0.0, 0.0, 0.0), 60.0)
    assert nav.status.state is NavState.SUCCEEDED, nav.status
    assert end.distance_to(goal) < 0.015 and abs(end.heading_error_to(goal)) < math.radians(1.0)
    assert nav.step(int(61 * NS), end, int(61 * NS)) == (0.0, 0.0)


def test_a_base_that_never_moves_fails_stuck_after_the_recoveries():
    nav = navigator()  # blocked by something the map does not show: commanded to drive, no travel
    nav.set_goal(Pose2D(-2.5, 0.0, math.pi), 1, 0, Pose2D(0.0, 0.0, math.pi))
    drive(nav, Pose2D(0.0, 0.0, math.pi), 60.0, moves=False)
    assert nav.status.state is NavState.FAILED and nav.status.reason == STUCK
    assert nav.status.recoveries == nav.cfg.progress.max_recoveries


def test_cancel():
    nav = navigator()
    nav.set_goal(Pose2D(2.0, 0.0, 0.0), 1, 0, Pose2D(0.0, 0.0, 0.0))
    nav.cancel()
    assert nav.status.state is NavState.CANCELED and nav.status.goal_stamp_ns == 1
    assert nav.step(STEP_NS, Pose2D(0, 0, 0), 0) == (0.0, 0.0)


def test_history_prediction_applies_each_command_after_the_latency():
    hist = CommandHistory()
    for k in range(10):
        hist.add(k * STEP_NS, 0.2, 0.5 if k >= 5 else 0.0)
    start = Pose2D(1.0, 2.0, 0.3)
    got = hist.predict(start, 0, 10 * STEP_NS, 2 * STEP_NS, 0.1)
    expected = start
    for k in range(10):  # instant k runs the command of instant k - 2
        j = k - 2
        v, w = (0.0, 0.0) if j < 0 else (0.2, 0.5 if j >= 5 else 0.0)
        expected = predict_pose(expected, v, w, STEP_NS / NS, 0.1)
    assert got.distance_to(expected) < 1e-9 and abs(got.heading_error_to(expected)) < 1e-9



@pytest.mark.parametrize("y, room", [(-4.68, False), (-4.3, True), (0.0, True)])
def test_room_to_back_up_is_the_footprint_clear_behind(y, room):
    """Aligned at a goal whose back is 7 cm from a wall there is no room for a retry's
    retreat; 45 cm out, or in open space, there is."""
    nav = Navigator(PlannerConfig(), NavigatorConfig())
    nav.set_map(room_map())
    goal = Pose2D(0.0, y, math.pi / 2)
    nav.set_goal(goal, 1, 0, Pose2D(0.03, y, math.pi / 2))
    nav.follower.state = replace(nav.follower.state, mode=Mode.ALIGN)
    assert nav._room_to_retreat(Pose2D(0.03, y, math.pi / 2)) is room


def wall_gap(pose: Pose2D, fp) -> float:
    """Least gap (m) between the walls and the base's outline at ``pose``: the
    rectangle's corners and the wheel discs (the wheels' collision spheres)."""
    parts = [(sx * fp.front if sx > 0 else -fp.rear, sy * fp.half_width, 0.0) for sx in (1, -1) for sy in (1, -1)]
    parts += [(x, y, fp.wheel_radius) for x, y in fp.wheel_centres()]
    gaps = []
    for x, y, r in parts:
        wx, wy = pose.apply(x, y)
        gaps.append(HALF - max(abs(wx), abs(wy)) - r)
    return min(gaps)


@pytest.mark.parametrize("start, goal", [
    (Pose2D(0.0, 4.55, math.pi / 2), Pose2D(0.0, 3.0, -math.pi / 2)),  # facing the wall, the goal behind
    (Pose2D(0.0, 4.55, math.radians(60)), Pose2D(0.5, 3.0, -math.pi / 2)),
])
def test_a_turn_on_the_spot_beside_a_wall_first_drives_to_where_its_sweep_is_clear(start, goal):
    """Facing a wall 20 cm away, a goal behind: turning on the spot where it stands, the
    base's rear wheels would sweep 7-9 cm into the wall (the old follower did); it backs
    off first, turns, and never comes within the margin of the wall."""
    nav = Navigator(PlannerConfig(), NavigatorConfig())
    nav.set_map(room_map())
    fp, margin = nav.cfg.costmap.footprint, nav.cfg.progress.turn_clear_margin
    assert wall_gap(start, fp) > margin
    sweep = [Pose2D(*q) for q in turn_poses(start, start.yaw + math.pi, nav.cfg.follower.icr_offset, 0.05)]
    assert min(wall_gap(q, fp) for q in sweep) < 0.0  # the case: turning where it stands touches
    nav.set_goal(goal, 1, 0, start)
    trail = []
    end = drive(nav, start, 60.0, trail=trail)
    assert nav.status.state is NavState.SUCCEEDED, nav.status
    assert end.distance_to(goal) < 0.015
    assert min(wall_gap(q, fp) for q in trail) >= margin - 0.005


def test_no_drive_to_clear_a_turn_in_open_space():
    nav = Navigator(PlannerConfig(), NavigatorConfig())
    nav.set_map(room_map())
    pcfg, icr = nav.cfg.progress, nav.cfg.follower.icr_offset
    assert not turn_blocked(pcfg, nav.costmap, Pose2D(0.0, 0.0, 0.0), math.pi, icr)
    blocked = Pose2D(0.0, 4.55, math.pi / 2)
    assert turn_blocked(pcfg, nav.costmap, blocked, -math.pi / 2 + 0.01, icr)
    shift = plan_turn_clearance(pcfg, nav.costmap, blocked, -math.pi / 2 + 0.01, icr)
    assert shift is not None and -0.2 < shift < 0.0  # backwards, away from the wall
    assert not turn_blocked(pcfg, nav.costmap, Pose2D(0.0, 4.55 + shift, math.pi / 2), -math.pi / 2 + 0.01, icr)


def test_a_new_goal_while_driving_takes_over_at_the_speed_the_base_has():
    """The FSM sends the base goal again as perception refines it: the new goal's path
    starts from the command last sent (within the acceleration limit), not from rest
    (the base slowed from 0.5 to 0.24 m/s at every re-sent goal)."""
    nav = navigator()
    start = Pose2D(-3.0, -3.0, 0.0)
    nav.set_goal(Pose2D(3.0, -3.0, 0.0), 1, 0, start)
    end = drive(nav, start, 4.0)
    t_ns = 400 * STEP_NS
    v_before = nav._last_cmd[0]
    assert v_before == pytest.approx(nav.cfg.follower.max_speed)
    nav.set_goal(Pose2D(3.0, -2.9, 0.0), 2, t_ns, end)
    v, _ = nav.step(t_ns, end, t_ns)
    dt = STEP_NS / NS
    assert v >= v_before - nav.cfg.follower.max_accel * dt - 1e-9


@pytest.mark.parametrize("gain, adopted", [(0.05, False), (-1.0, True)])
def test_a_periodic_replan_is_followed_only_when_it_is_cheaper(gain, adopted):
    """Driving a straight, clear path, the periodic replans (every second) find the same
    route: with the default gain the path stays the one planned first (two near-equal
    routes would otherwise take turns); with any new plan accepted (gain -1) it is replaced."""
    nav = Navigator(PlannerConfig(), NavigatorConfig(replan_min_gain=gain))
    nav.set_map(room_map(obstacles=[box("c0", 1.5, 1.5)]))
    start = Pose2D(0.0, 0.0, 0.0)
    nav.set_goal(Pose2D(3.0, 0.0, 0.0), 1, 0, start)
    first = nav.path
    drive(nav, start, 2.5)
    assert nav.status.state is NavState.ACTIVE
    assert (nav.path is not first) is adopted
    assert (nav.status.replans >= 2) is adopted


@pytest.mark.parametrize("gain, reached", [(0.05, True), (-1.0, False)])
def test_two_near_equal_routes_do_not_take_turns(gain, reached):
    """World 123 from the spawn to its approach pose, with a weaker clearance cost
    (cost_weight 0.5): two routes round a cube cost nearly the same, and from where the
    base stands after each turn on the spot the other one is a little cheaper. Following
    every periodic replan (gain -1) the base turns back and forth at the spawn; with the
    default gain it goes."""
    from navgrasp_common.core.world_gen import generate_world
    spec = generate_world(123)
    cfg = PlannerConfig()
    cfg = replace(cfg, search=replace(cfg.search, cost_weight=0.5))
    nav = Navigator(cfg, NavigatorConfig(replan_min_gain=gain))
    nav.set_map(spec.semantic_map())
    start = Pose2D(0.0, 0.0, 0.0)
    nav.set_goal(spec.approach, 1, 0, start)
    end = drive(nav, start, 40.0)
    assert (nav.status.state is NavState.SUCCEEDED) is reached, nav.status
    if not reached:
        assert math.hypot(end.x, end.y) < 0.5  # still at the spawn
