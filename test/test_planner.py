"""The planner node in the real graph: bridge (physics) + particle filter + planner over DDS
in lockstep, an in-process test driver that sends goals and records.

One run: a goal inside a cube (failed goal_in_obstacle, the robot stays put), a goal in
frame odom (failed unknown_frame), a NaN goal (failed goal_nan, stays put), then the world's true approach pose: succeeded, and the
ground truth ends within 3 cm and 2 degrees of it, then zero velocity. A second run of
the same seed gives the same /cmd_vel, bit for bit. The test may use ground truth; the
planner only sees the filter's poses.
"""
import math

import pytest

from navgrasp_common.stamps import ns_of
from planner_runs import XY_TOLERANCE, YAW_TOLERANCE, goal_msg, planner_run, timed_goals
from navgrasp_common.core.world_gen import generate_world
from planner.core.follower import FollowerConfig

SEED = 3
DURATION_S = 35.0  # sim s of the run
CUBE_GOAL_NS = 500_000_000  # instants the goals are sent at (ns)
FRAME_GOAL_NS = 750_000_000
NAN_GOAL_NS = 1_000_000_000
APPROACH_GOAL_NS = 1_500_000_000
REACH_WITHIN_S = 60.0  # sim s after the approach goal
STILL = 0.002  # m the base may drift while refusing goals
COMMANDS_PER_S = round(1.0 / FollowerConfig().control_period)  # one /cmd_vel per control period


def bad_goals_then_approach():
    world = generate_world(SEED)
    goal = world.approach
    cx, cy = world.cubes[0].pose.x, world.cubes[0].pose.y
    goals = {CUBE_GOAL_NS: goal_msg(CUBE_GOAL_NS, cx, cy, 0.0),
             FRAME_GOAL_NS: goal_msg(FRAME_GOAL_NS, 1.0, 0.0, 0.0, frame="odom"),
             NAN_GOAL_NS: goal_msg(NAN_GOAL_NS, float("nan"), 0.0, 0.0),
             APPROACH_GOAL_NS: goal_msg(APPROACH_GOAL_NS, goal.x, goal.y, goal.yaw)}
    return goal, planner_run(SEED, DURATION_S, timed_goals(goals))


@pytest.fixture(scope="module")
def first_run():
    return bad_goals_then_approach()


def test_planner_refuses_bad_goals_then_reaches_the_approach_pose(first_run):
    goal, run = first_run
    first, cmds, truth, ctx = run.first, run.cmds, run.truth, run.context()

    cube = first(lambda s: s["goal_stamp"] == CUBE_GOAL_NS and s["state"] == "failed")
    assert cube is not None and cube["reason"] == "goal_in_obstacle", ctx
    frame = first(lambda s: s["goal_stamp"] == FRAME_GOAL_NS and s["state"] == "failed")
    assert frame is not None and frame["reason"] == "unknown_frame", ctx
    nan = first(lambda s: s["goal_stamp"] == NAN_GOAL_NS and s["state"] == "failed")
    assert nan is not None and nan["reason"] == "goal_nan", ctx
    # refused goals: no motion commanded, none happened
    early = [c for c in cmds if ns_of(c.header.stamp) < APPROACH_GOAL_NS + 20_000_000]
    assert early and all(c.twist.linear.x == 0.0 and c.twist.angular.z == 0.0 for c in early), ctx
    still = [m.pose.pose.position for m in truth if ns_of(m.header.stamp) <= APPROACH_GOAL_NS + 40_000_000]
    drift = max(math.hypot(p.x - still[0].x, p.y - still[0].y) for p in still)
    assert drift < STILL, f"the base moved {drift:.4f} m while refusing goals\n{ctx}"

    done = run.outcome(APPROACH_GOAL_NS)
    assert done is not None and done["state"] == "succeeded", ctx
    reached_s = (done["stamp"] - APPROACH_GOAL_NS) / 1e9
    assert reached_s <= REACH_WITHIN_S, ctx
    err_xy, err_yaw = run.final_error(goal.x, goal.y, goal.yaw)
    print(f"reached in {reached_s:.2f} sim-s; final ground-truth error {err_xy * 100:.2f} cm, "
          f"{math.degrees(err_yaw):.2f} deg; replans {done['replans']}, recoveries {done['recoveries']}, "
          f"retries {done['retries']}")
    assert err_xy <= XY_TOLERANCE and err_yaw <= YAW_TOLERANCE, \
        f"{err_xy * 100:.2f} cm, {math.degrees(err_yaw):.2f} deg\n{ctx}"
    # after success: zero velocity
    after = [c for c in cmds if ns_of(c.header.stamp) > done["stamp"]]
    assert after and all(c.twist.linear.x == 0.0 and c.twist.angular.z == 0.0 for c in after)


def _commands(cmds):
    return [(c.header.stamp.sec, c.header.stamp.nanosec, c.header.frame_id, c.twist.linear.x, c.twist.angular.z)
            for c in cmds]


def test_same_seed_same_commands(first_run):
    _, again = bad_goals_then_approach()
    a, b = _commands(first_run[1].cmds), _commands(again.cmds)
    assert len(a) == len(b) == int(DURATION_S * COMMANDS_PER_S), (len(a), len(b))
    diff = next((i for i, (u, v) in enumerate(zip(a, b)) if u != v), None)
    assert diff is None, f"/cmd_vel differs from message {diff} on: {a[diff]} vs {b[diff]}"
