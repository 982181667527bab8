"""particle_filter_node as a separate process: bad input, re-initialisation, lockstep.

The test node plays the robot's sensors itself (scans cast from a known pose against the
map), so every input, good or bad, is chosen here.
"""
import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState, LaserScan
from std_msgs.msg import String

from localization.core.localizer import pose_covariance_6x6
from localization.core.world_map import WorldMap, expected_ranges
from navgrasp_common.core.pose import yaw_of_quaternion
from navgrasp_common.stamps import time_of
from node_testing import node_under_test
from regression import start_filter
from navgrasp_eval.harness import RELIABLE, spin_for, spin_until, wait_matched
from navgrasp_common.core.world_gen import generate_world

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
BEAMS = 36
INC = 2 * math.pi / BEAMS
WHEELS = ["FL", "FR", "BL", "BR", "lift_joint"]


@pytest.fixture
def graph():
    pf = start_filter(use_sim_time=False, lockstep=False, warn_throttle_s=0.0)
    with node_under_test(pf, "test_sensors") as (node, executor):
        poses = []
        pose_sub = node.create_subscription(PoseWithCovarianceStamped, "/localization/pose", poses.append,
                                            RELIABLE)
        pubs = {"map": node.create_publisher(String, "/semantic_map", LATCHED),
                "scan": node.create_publisher(LaserScan, "/scan", RELIABLE),
                "joints": node.create_publisher(JointState, "/joint_states", RELIABLE),
                "imu": node.create_publisher(Imu, "/imu", RELIABLE),
                "init": node.create_publisher(PoseWithCovarianceStamped, "/initialpose", RELIABLE)}
        wait_matched(executor, pubs.values(), [pose_sub], 20.0, pf, what="the particle filter's endpoints")
        yield pf, node, executor, pubs, poses


def scan_msg(t_ns: int, ranges) -> LaserScan:
    msg = LaserScan(angle_min=0.0, angle_max=INC * (BEAMS - 1), angle_increment=INC,
                    range_min=0.12, range_max=5.0)
    msg.header.stamp, msg.header.frame_id = time_of(t_ns), "lidar_link"
    msg.ranges = [float(r) for r in ranges]
    return msg


def at_rest(pubs, t_ns: int) -> None:
    joints = JointState(name=WHEELS, position=[0.0] * 5, velocity=[0.0] * 5, effort=[0.0] * 5)
    joints.header.stamp = time_of(t_ns)
    pubs["joints"].publish(joints)
    imu = Imu()
    imu.header.stamp = time_of(t_ns)
    pubs["imu"].publish(imu)


def test_bad_input_warns_and_the_filter_keeps_working(graph):
    pf, node, executor, pubs, poses = graph
    spec = generate_world(3)
    world = WorldMap.from_semantic_map(spec.semantic_map())
    truth = np.zeros(3)
    good = expected_ranges(world, truth, np.arange(BEAMS) * INC, 5.0)

    pubs["map"].publish(String(data='{"room": 42'))  # not JSON
    spin_until(executor, lambda: "semantic map ignored" in pf.log(), 10.0, what="the map warning")
    pubs["map"].publish(String(data='{"room": {}, "table": {}, "obstacles": []}'))
    spin_until(executor, lambda: pf.log().count("semantic map ignored") >= 2, 10.0,
               what="the malformed-map warning")
    pubs["map"].publish(String(data=spec.semantic_map().to_json()))
    spin_until(executor, lambda: "obstacles in the scan plane" in pf.log(), 10.0, what="the map")

    t = 1_000_000_000
    bad = {"empty": scan_msg(t, []),
           "wrong length": scan_msg(t + 50_000_000, good[:30]),
           "all NaN": scan_msg(t + 100_000_000, [math.nan] * BEAMS)}
    bad["wrong length"].angle_max = INC * (BEAMS - 1)  # says 36 beams, carries 30
    for k, msg in enumerate(bad.values()):
        at_rest(pubs, t + k * 50_000_000)
        pubs["scan"].publish(msg)
    spin_until(executor, lambda: all(w in pf.log() for w in (
        "scan ignored: no ranges", "30 ranges, but angle_min/max/increment give 36 beams",
        "every range is NaN")), 10.0, what="the scan warnings")
    assert len(poses) == 1  # the all-NaN scan still gives a (dead-reckoned) pose

    for k in range(10):  # good scans, some beams NaN
        stamp = t + (3 + k) * 50_000_000
        at_rest(pubs, stamp)
        ranges = good.copy()
        ranges[k::7] = math.nan
        pubs["scan"].publish(scan_msg(stamp, ranges))
    spin_until(executor, lambda: len(poses) == 11, 10.0, what="poses for good scans")
    est = poses[-1].pose.pose.position
    assert math.hypot(est.x, est.y) < 0.05

    pubs["scan"].publish(scan_msg(t - 600_000_000, good))  # time goes back: a bag loop
    spin_until(executor, lambda: "time went back" in pf.log(), 10.0, what="the reset warning")
    assert pf.proc.poll() is None, pf.log()[-2000:]


def test_initialpose_reinitialises_in_stamp_order(graph):
    pf, node, executor, pubs, poses = graph
    spec = generate_world(3)
    world = WorldMap.from_semantic_map(spec.semantic_map())
    pubs["map"].publish(String(data=spec.semantic_map().to_json()))
    spin_until(executor, lambda: "obstacles in the scan plane" in pf.log(), 10.0, what="the map")
    truth = np.array([0.6, -0.4, 0.5])  # the robot is really here
    scan = expected_ranges(world, truth, np.arange(BEAMS) * INC, 5.0)
    init = PoseWithCovarianceStamped()
    init.header.stamp, init.header.frame_id = time_of(2_000_000_000), "map"
    init.pose.pose.position.x, init.pose.pose.position.y = 0.5, -0.3  # 14 cm off
    init.pose.pose.orientation.z, init.pose.pose.orientation.w = math.sin(0.2), math.cos(0.2)
    init.pose.covariance = pose_covariance_6x6(np.diag([0.1 ** 2, 0.1 ** 2, 0.15 ** 2]))
    pubs["init"].publish(init)
    spin_for(executor, 0.3)
    for k in range(40):
        stamp = 2_000_000_000 + k * 50_000_000
        at_rest(pubs, stamp)
        pubs["scan"].publish(scan_msg(stamp, scan))
    spin_until(executor, lambda: len(poses) == 40, 10.0, what="40 poses")
    p = poses[-1].pose.pose
    yaw = yaw_of_quaternion(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
    assert math.hypot(p.position.x - truth[0], p.position.y - truth[1]) < 0.02, (p.position, truth)
    assert abs(yaw - truth[2]) < math.radians(1.0)
    assert poses[-1].header.frame_id == "map"
    cov = np.array(poses[-1].pose.covariance).reshape(6, 6)
    assert 0 < cov[0, 0] < 0.02 ** 2 * 4 and 0 < cov[5, 5]
