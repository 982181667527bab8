"""The planner node in the real graph: bridge (physics) + particle filter + planner over DDS
in lockstep, an in-process test driver that sends goals and records.

One run: a goal inside a cube (failed goal_in_obstacle, the robot stays put), a goal in
frame odom (failed unknown_frame), a NaN goal (failed goal_nan, stays put), then the world's true approach pose: succeeded, and the
ground truth ends within 3 cm and 2 degrees of it, then zero velocity. A second run of
the same seed gives the same /cmd_vel, bit for bit. The test may use ground truth; the
planner only sees the filter's poses.
"""
import json
import math

import pytest

from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from navgrasp_common.core.pose import quaternion_of_yaw, wrap_angle, yaw_of_quaternion
from navgrasp_common.launch import NodeProcess
from navgrasp_common.stamps import ns_of, time_of
from regression import QOS, start_filter
from sim_bridge.core.world_gen import generate_world
from std_msgs.msg import String

from navgrasp_eval.harness import DRIVER, bridge, ros_node, run_lockstep

SEED = 3
DURATION_S = 35.0  # sim s of the run
CUBE_GOAL_NS = 500_000_000  # instants the goals are sent at (ns)
FRAME_GOAL_NS = 750_000_000
NAN_GOAL_NS = 1_000_000_000
APPROACH_GOAL_NS = 1_500_000_000
REACH_WITHIN_S = 60.0  # sim s after the approach goal
XY_TOLERANCE = 0.03  # m, ground truth at the end vs the goal
YAW_TOLERANCE = math.radians(2.0)
STILL = 0.002  # m the base may drift while refusing goals
ARM_RAISED = [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]  # lift up: the stowed forearm clears the table edge


def goal_msg(stamp_ns, x, y, yaw, frame="map"):
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), frame
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    q = quaternion_of_yaw(yaw) if math.isfinite(yaw) else (0.0, 0.0, 0.0, 1.0)
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = q
    return msg


def planner_run():
    world = generate_world(SEED)
    goal = world.approach
    cx, cy = world.cubes[0].pose.x, world.cubes[0].pose.y
    goals = {CUBE_GOAL_NS: goal_msg(CUBE_GOAL_NS, cx, cy, 0.0),
             FRAME_GOAL_NS: goal_msg(FRAME_GOAL_NS, 1.0, 0.0, 0.0, frame="odom"),
             NAN_GOAL_NS: goal_msg(NAN_GOAL_NS, float("nan"), 0.0, 0.0),
             APPROACH_GOAL_NS: goal_msg(APPROACH_GOAL_NS, goal.x, goal.y, goal.yaw)}
    pf = start_filter()
    planner = NodeProcess("planner", "planner_node", {"use_sim_time": True, "goal_sources": [DRIVER]})
    try:
        with ros_node() as (node, executor), bridge(
                seed=SEED, duration_s=DURATION_S, camera_rate_hz=1.0, initial_arm=ARM_RAISED,
                lockstep_participants=["planner", "particle_filter", DRIVER],
                lockstep_followers=["particle_filter", DRIVER]) as proc:
            statuses, cmds, truth = [], [], []
            status_sub = node.create_subscription(String, "/navigate/status",
                                                  lambda m: statuses.append(json.loads(m.data)), QOS)
            node.create_subscription(TwistStamped, "/cmd_vel", cmds.append, QOS)
            node.create_subscription(Odometry, "/ground_truth/odom", truth.append, QOS)
            pub = node.create_publisher(PoseStamped, "/navigate/goal", QOS)

            def on_instant(stamp_ns: int) -> None:
                for at in sorted(goals):  # each at the first instant at or after its time
                    if stamp_ns >= at:
                        pub.publish(goals.pop(at))

            run_lockstep(node, executor, proc, on_instant, matched=[status_sub])
            executor.spin_once(timeout_sec=0.2)
            planner_log = planner.log()
    finally:
        planner.stop()
        pf.stop()
    return goal, statuses, cmds, truth, planner_log


@pytest.fixture(scope="module")
def first_run():
    return planner_run()


def test_planner_refuses_bad_goals_then_reaches_the_approach_pose(first_run):
    goal, statuses, cmds, truth, log = first_run
    ctx = f"statuses {statuses[-5:]}\n--- planner log ---\n{log[-3000:]}"

    def first(pred):
        return next((s for s in statuses if pred(s)), None)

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

    done = first(lambda s: s["goal_stamp"] == APPROACH_GOAL_NS and s["state"] in ("succeeded", "failed"))
    assert done is not None and done["state"] == "succeeded", ctx
    reached_s = (done["stamp"] - APPROACH_GOAL_NS) / 1e9
    assert reached_s <= REACH_WITHIN_S, ctx
    end = truth[-1].pose.pose
    q = end.orientation
    err_xy = math.hypot(end.position.x - goal.x, end.position.y - goal.y)
    err_yaw = abs(wrap_angle(yaw_of_quaternion(q.x, q.y, q.z, q.w) - goal.yaw))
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
    again = planner_run()
    a, b = _commands(first_run[2]), _commands(again[2])
    assert len(a) == len(b) == int(DURATION_S * 100), (len(a), len(b))
    diff = next((i for i, (u, v) in enumerate(zip(a, b)) if u != v), None)
    assert diff is None, f"/cmd_vel differs from message {diff} on: {a[diff]} vs {b[diff]}"
