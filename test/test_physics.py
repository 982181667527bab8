"""Physics through the ROS interface: rest, straight drive, turn rate, pushing a cube."""
import math

import numpy as np
from nav_msgs.msg import Odometry

from navgrasp_eval.drive_scripts import cmd_vel_driver
from navgrasp_common.core.pose import yaw_of_quaternion
from navgrasp_eval.harness import DRIVER, Recorder, bridge, ros_node, run_lockstep, stamp_s
from navgrasp_common.core.world_gen import ROOM_HALF, generate_world

SEED = 5


def drive(segments, duration, **params):
    with ros_node() as (node, executor), bridge(seed=SEED, duration_s=duration,
                                               lockstep_participants=[DRIVER], **params) as proc:
        rec = Recorder(node, {"/ground_truth/odom": Odometry})
        run_lockstep(node, executor, proc, cmd_vel_driver(node, segments))
        executor.spin_once(timeout_sec=0.2)
    msgs = rec.messages["/ground_truth/odom"]
    t = np.array([stamp_s(m.header) for m in msgs])
    xy = np.array([(m.pose.pose.position.x, m.pose.pose.position.y) for m in msgs])
    yaw = np.unwrap([yaw_of_quaternion(m.pose.pose.orientation.x, m.pose.pose.orientation.y, m.pose.pose.orientation.z, m.pose.pose.orientation.w) for m in msgs])
    tilt = np.array([_tilt(m.pose.pose.orientation) for m in msgs])
    return t, xy, yaw, tilt


def _tilt(q) -> float:
    """Angle between base_link's z axis and the world's z axis (rad)."""
    zz = 1 - 2 * (q.x * q.x + q.y * q.y)
    return math.acos(max(-1.0, min(1.0, zz)))


def at(t, values, when):
    return values[int(np.argmin(np.abs(t - when)))]


def test_rest_drift_below_1mm_in_10s():
    t, xy, yaw, _ = drive([], 11.0)
    drift = np.linalg.norm(at(t, xy, 11.0) - at(t, xy, 1.0))
    assert drift < 1e-3, f"drift {drift * 1000:.2f} mm in 10 s at rest"


def test_straight_distance_and_turn_rate():
    t, xy, yaw, _ = drive([(1.0, 4.0, 0.3, 0.0), (5.0, 9.0, 0.0, 0.5)], 9.5)
    dist = np.linalg.norm(at(t, xy, 4.6) - at(t, xy, 0.9))
    assert abs(dist - 0.9) <= 0.05, f"0.3 m/s for 3 s moved {dist:.3f} m"
    rate = (at(t, yaw, 9.0) - at(t, yaw, 6.0)) / 3.0  # after spin-up
    assert abs(rate - 0.5) <= 0.025, f"commanded 0.5 rad/s, measured {rate:.3f} rad/s"


def _facing_spawn(spec, cube, distance):
    """A spawn pose ``distance`` from the cube, facing it, from the side with most free room
    around the spawn and beyond the cube (where it will be pushed)."""
    best = None
    others = [c for c in spec.cubes if c is not cube]
    for k in range(16):
        a = 2 * math.pi * k / 16
        x, y = cube.pose.x + distance * math.cos(a), cube.pose.y + distance * math.sin(a)
        clear = min([ROOM_HALF - abs(x), ROOM_HALF - abs(y)]
                    + [math.hypot(x - c.pose.x, y - c.pose.y) - 0.3 for c in others]
                    + [math.hypot(x - spec.table.x, y - spec.table.y) - 0.9])
        ahead = cube.pose.x - 1.5 * math.cos(a), cube.pose.y - 1.5 * math.sin(a)
        score = min(clear, ROOM_HALF - abs(ahead[0]), ROOM_HALF - abs(ahead[1]))
        if best is None or score > best[0]:
            best = (score, x, y, math.atan2(cube.pose.y - y, cube.pose.x - x))
    return best[1:]


def test_pushing_a_cube_moves_it_without_tipping():
    spec = generate_world(SEED)
    cube = spec.cubes[0]
    x, y, yaw0 = _facing_spawn(spec, cube, 1.0)
    t, xy, yaw, tilt = drive([(0.5, 6.5, 0.3, 0.0)], 7.0, spawn_x=x, spawn_y=y, spawn_yaw=yaw0)
    travelled = np.linalg.norm(xy[-1] - xy[0])
    free_run = 1.0 - 0.2 - 0.25  # centre distance - cube half size - base half length
    assert travelled > free_run + 0.3, f"robot moved {travelled:.2f} m: the cube did not give way"
    assert tilt.max() < 0.1, f"robot tilted {math.degrees(tilt.max()):.1f} deg while pushing"


def test_free_running_bridge_still_takes_commands():
    """Lockstep with no participants runs as fast as it can and polls commands at
    free_run_poll_hz: a steady /cmd_vel stream must still drive the base."""
    from geometry_msgs.msg import TwistStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from navgrasp_eval.harness import spin_until
    with ros_node() as (node, executor), bridge(seed=SEED, duration_s=20.0) as proc:
        rec = Recorder(node, {"/ground_truth/odom": Odometry})
        pub = node.create_publisher(TwistStamped, "/cmd_vel",
                                    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        msg = TwistStamped()
        msg.twist.linear.x = 0.3
        node.create_timer(0.02, lambda: pub.publish(msg))  # wall 50 Hz
        spin_until(executor, lambda: not proc.alive(), 120, proc, "the bridge to finish")
    p0 = rec.messages["/ground_truth/odom"][0].pose.pose.position
    p1 = rec.messages["/ground_truth/odom"][-1].pose.pose.position
    assert math.hypot(p1.x - p0.x, p1.y - p0.y) > 0.5
