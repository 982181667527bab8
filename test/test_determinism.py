"""Lockstep determinism: same seed + same scripted commands => identical ground truth,
bit for bit, also with a CPU hog on the other core."""
import math
import subprocess
import sys

from nav_msgs.msg import Odometry

from navgrasp_eval.drive_scripts import MIXED, cmd_vel_driver
from navgrasp_eval.harness import DRIVER, Recorder, bridge, ros_node, run_lockstep

DURATION = 8.0
SEED = 11


def ground_truth_run():
    with ros_node() as (node, executor), bridge(seed=SEED, duration_s=DURATION,
                                               lockstep_participants=[DRIVER]) as proc:
        rec = Recorder(node, {"/ground_truth/odom": Odometry})
        run_lockstep(node, executor, proc, cmd_vel_driver(node, MIXED))
        executor.spin_once(timeout_sec=0.2)
    out = []
    for m in rec.messages["/ground_truth/odom"]:
        p, q, v = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        out.append((m.header.stamp.sec, m.header.stamp.nanosec, p.x, p.y, p.z, q.x, q.y, q.z, q.w,
                    v.linear.x, v.angular.z))
    return out


def test_same_seed_same_trajectory_bit_for_bit():
    first = ground_truth_run()
    second = ground_truth_run()
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        third = ground_truth_run()
    finally:
        hog.kill()
        hog.wait()
    expected = int(DURATION * 50)  # ground truth at 50 Hz
    assert len(first) == expected, f"{len(first)} ground-truth messages, expected {expected}"
    moved = abs(first[-1][2] - first[0][2]) + abs(first[-1][3] - first[0][3])
    assert moved > 0.5, "the scripted drive should move the robot"
    for i, (a, b, c) in enumerate(zip(first, second, third)):
        assert a == b, f"run 2 differs at message {i}: {a} vs {b}"
        assert a == c, f"run 3 (CPU hog) differs at message {i}: {a} vs {c}"
    assert len(first) == len(second) == len(third)


# ---------------------------------------------------------------- a closed loop through a follower
GRAPH_SEED = 5
GRAPH_DURATION = 12.0
POSE_DELAY_NS = 20_000_000  # the driver reads the filter's poses 20 ms late
TARGET = (1.5, 0.8)  # m, where the driver steers to
GRIPPER_AT_NS = 3_000_000_000  # an unstamped Float64 gripper command at this instant
HOGS = 2


def closed_loop_run(hogs: int = 0):
    """Bridge + particle filter (a follower) + an in-process driver (an actor) steering on
    the filter's poses: the /cmd_vel, /ground_truth/odom and /joint_states streams as
    received (CDR bytes), and the bridge's log."""
    from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
    from navgrasp_common.core.pose import wrap_angle, yaw_of_quaternion
    from navgrasp_common.stamps import ns_of, time_of
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from regression import QOS, start_filter

    hog_procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(hogs)]
    pf = start_filter()
    try:
        with ros_node() as (node, executor), bridge(
                seed=GRAPH_SEED, duration_s=GRAPH_DURATION, camera_rate_hz=1.0,
                lockstep_participants=[DRIVER, "particle_filter"],
                lockstep_followers=["particle_filter"]) as proc:
            truth, joints, sent, poses = [], [], [], []
            node.create_subscription(Odometry, "/ground_truth/odom", truth.append, QOS, raw=True)
            node.create_subscription(TwistStamped, "/cmd_vel", sent.append, QOS, raw=True)
            node.create_subscription(JointState, "/joint_states", joints.append, QOS, raw=True)
            pose_sub = node.create_subscription(PoseWithCovarianceStamped, "/localization/pose",
                                                poses.append, QOS)
            cmd = node.create_publisher(TwistStamped, "/cmd_vel", QOS)
            grip = node.create_publisher(Float64, "/gripper_controller/command", QOS)

            def on_instant(stamp_ns: int) -> None:
                usable = [p for p in poses if ns_of(p.header.stamp) <= stamp_ns - POSE_DELAY_NS]
                msg = TwistStamped()
                msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), "base_link"
                if usable:
                    p = usable[-1].pose.pose
                    yaw = yaw_of_quaternion(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
                    dx, dy = TARGET[0] - p.position.x, TARGET[1] - p.position.y
                    err = wrap_angle(math.atan2(dy, dx) - yaw)
                    dist = math.hypot(dx, dy)
                    msg.twist.angular.z = max(-0.8, min(0.8, 1.5 * err))
                    msg.twist.linear.x = 0.0 if abs(err) > 0.6 or dist < 0.05 else min(0.3, dist)
                cmd.publish(msg)
                if stamp_ns == GRIPPER_AT_NS:
                    grip.publish(Float64(data=0.05))

            run_lockstep(node, executor, proc, on_instant, matched=[pose_sub],
                         upstream={"particle_filter": POSE_DELAY_NS})
            executor.spin_once(timeout_sec=0.2)
            log = proc.log()
    finally:
        pf.stop()
        for h in hog_procs:
            h.kill()
            h.wait()
    return [bytes(m) for m in sent], [bytes(m) for m in truth], [bytes(m) for m in joints], log


def test_closed_loop_through_a_follower_is_byte_identical_under_load():
    """The driver steers on poses from the particle filter, which the bridge lets run up
    to 0.3 s behind; its commands apply 2 control periods after their instant. Same seed,
    same streams, byte for byte, also with two CPU hogs on the two cores."""
    import re
    first = closed_loop_run()
    loaded = closed_loop_run(hogs=HOGS)
    cmds, truth, joints, log = first
    assert len(cmds) == int(GRAPH_DURATION * 100) and len(truth) == int(GRAPH_DURATION * 50)
    assert "commands late" not in log, log[-2000:]
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    a, b = deserialize_message(truth[0], Odometry), deserialize_message(truth[-1], Odometry)
    assert math.hypot(b.pose.pose.position.x - a.pose.pose.position.x,
                      b.pose.pose.position.y - a.pose.pose.position.y) > 1.0, "the driver should move the robot"
    end = deserialize_message(joints[-1], JointState)
    finger = end.position[list(end.name).index("left_finger_joint")]
    assert abs(finger - (0.11 - 0.05) / 2) < 0.005, f"the gripper command was not applied ({finger:.4f} m)"
    for name, x, y in (("/cmd_vel", cmds, loaded[0]), ("/ground_truth/odom", truth, loaded[1]),
                       ("/joint_states", joints, loaded[2])):
        assert len(x) == len(y), f"{name}: {len(x)} vs {len(y)} messages under load"
        diff = next((i for i, (u, v) in enumerate(zip(x, y)) if u != v), None)
        assert diff is None, f"{name} differs under load from message {diff} on"
    # the unstamped gripper command took effect at the same instant in both runs, or the
    # finger joints in /joint_states (compared above) would differ
    assert re.search(r"waited [0-9.]+ s for acks", log)
