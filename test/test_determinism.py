"""Lockstep determinism: same seed + same scripted commands => identical ground truth,
bit for bit, also with a CPU hog on the other core."""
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
