"""Issue 16 defect 5: one stray stamp must not throw an estimate away.

A scan stamped 90 s in the past or 1000 s in the future reset the particle filter to its
initial pose (one WARN, about 1 m off after); a pose stamped 0 made perception forget its
scene map. Now inputs further than ``max_stamp_offset_s`` from the latest /clock are
dropped with a warning, and only /clock going back (a bag loop) resets.
"""
import math

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, LaserScan
from std_msgs.msg import String

import regression as rg
from localization.core.world_map import WorldMap, expected_ranges
from navgrasp_common import qos
from navgrasp_common.stamps import ns_of, time_of
from navgrasp_eval.harness import RELIABLE, spin_until, wait_matched
from node_testing import node_under_test
from navgrasp_common.core.world_gen import generate_world

S = 1_000_000_000
BEAMS = 36
INC = 2 * math.pi / BEAMS
WHEELS = ["FL", "FR", "BL", "BR"]
TRUTH = (0.6, -0.4, 0.5)  # where the robot is, and the filter's initial pose


def _scan(t_ns, ranges):
    msg = LaserScan(angle_min=0.0, angle_max=INC * (BEAMS - 1), angle_increment=INC, range_min=0.12,
                    range_max=5.0, ranges=[float(r) for r in ranges])
    msg.header.stamp, msg.header.frame_id = time_of(t_ns), "lidar_link"
    return msg


def _joints(t_ns):
    msg = JointState(name=WHEELS, position=[0.0] * 4, velocity=[0.0] * 4, effort=[0.0] * 4)
    msg.header.stamp = time_of(t_ns)
    return msg


def test_the_filter_drops_stray_scans_and_resets_only_when_the_clock_goes_back():
    spec = generate_world(3)
    ranges = expected_ranges(WorldMap.from_semantic_map(spec.semantic_map()), np.array(TRUTH),
                             np.arange(BEAMS) * INC, 5.0)
    pf = rg.start_filter(use_sim_time=False, lockstep=False, warn_throttle_s=0.0,
                         initial_pose=list(TRUTH), initial_std=[0.02, 0.02, 0.01])
    with node_under_test(pf, "test_stray_scans") as (node, executor):
        poses = []
        pose_sub = node.create_subscription(PoseWithCovarianceStamped, "/localization/pose", poses.append,
                                            RELIABLE)
        pubs = {"map": node.create_publisher(String, "/semantic_map", qos.LATCHED),
                "clock": node.create_publisher(Clock, "/clock", qos.CLOCK),
                "scan": node.create_publisher(LaserScan, "/scan", RELIABLE),
                "joints": node.create_publisher(JointState, "/joint_states", RELIABLE)}
        wait_matched(executor, pubs.values(), [pose_sub], 20.0, pf, what="the filter's endpoints")
        pubs["map"].publish(String(data=spec.semantic_map().to_json()))
        spin_until(executor, lambda: "obstacles in the scan plane" in pf.log(), 10.0, pf, "the map")

        def instant(t_ns, scan_stamp=None):
            pubs["clock"].publish(Clock(clock=time_of(t_ns)))
            pubs["joints"].publish(_joints(t_ns))
            pubs["scan"].publish(_scan(t_ns if scan_stamp is None else scan_stamp, ranges))

        t0 = 100 * S
        pubs["clock"].publish(Clock(clock=time_of(t0)))
        spin_until(executor, lambda: "first /clock at 100.000 s" in pf.log(), 10.0, pf, "the clock")
        for k in range(10):
            instant(t0 + k * S // 20)
        spin_until(executor, lambda: len(poses) == 10, 10.0, pf, "10 poses")
        instant(t0 + 10 * S // 20, scan_stamp=t0 - 90 * S)  # one scan 90 s in the past
        instant(t0 + 11 * S // 20, scan_stamp=t0 + 1000 * S)  # and one 1000 s in the future
        for k in range(12, 20):
            instant(t0 + k * S // 20)
        spin_until(executor, lambda: len(poses) == 18, 10.0, pf, "poses for the good scans after")
        log = pf.log()
        # (how far from /clock depends on whether that instant's /clock came before its scan)
        assert "/scan stamped 10.000 s, -90.5" in log and "/scan stamped 1100.000 s, +999.4" in log, log[-2000:]
        assert "reset" not in log, log[-2000:]
        assert max(ns_of(p.header.stamp) for p in poses) < t0 + S  # nothing from the future
        est = poses[-1].pose.pose.position
        assert math.hypot(est.x - TRUTH[0], est.y - TRUTH[1]) < 0.05, (est, TRUTH)

        instant(5 * S)  # /clock goes back: a bag loop
        spin_until(executor, lambda: "/clock went back to 5.000 s" in pf.log(), 10.0, pf, "the reset warning")


def test_perception_drops_a_pose_stamped_0_and_keeps_its_scene():
    proc = rg.start_perception(use_sim_time=False, lockstep=False, warn_throttle_s=0.0)
    with node_under_test(proc, "test_stray_pose") as (node, executor):
        clock = node.create_publisher(Clock, "/clock", qos.CLOCK)
        pose = node.create_publisher(PoseWithCovarianceStamped, "/localization/pose", RELIABLE)
        wait_matched(executor, [clock, pose], [], 20.0, proc, what="perception's subscriptions")

        def send_pose(t_ns):
            msg = PoseWithCovarianceStamped()
            msg.header.stamp, msg.header.frame_id = time_of(t_ns), "map"
            msg.pose.pose.orientation.w = 1.0
            pose.publish(msg)

        clock.publish(Clock(clock=time_of(6 * S)))
        spin_until(executor, lambda: "first /clock at 6.000 s" in proc.log(), 10.0, proc, "the clock")
        send_pose(6 * S)
        send_pose(0)
        spin_until(executor, lambda: "/localization/pose stamped 0.000 s, -6.000 s from /clock" in proc.log(),
                   10.0, proc, "the dropped pose")
        assert "forgotten" not in proc.log(), proc.log()[-2000:]
        clock.publish(Clock(clock=time_of(1 * S)))  # a bag loop still resets
        spin_until(executor, lambda: "/clock went back to 1.000 s" in proc.log(), 10.0, proc, "the reset")
