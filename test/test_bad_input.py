"""Every subscriber rejects bad input with a clear error, changes nothing, keeps running."""
import math

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from navgrasp_eval.harness import Recorder, bridge, ros_node, spin_until
from node_testing import node_under_test

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def _traj(names, positions, t=1.0):
    return JointTrajectory(joint_names=names, points=[JointTrajectoryPoint(
        positions=positions, time_from_start=Duration(sec=int(t), nanosec=int((t % 1) * 1e9)))])


def test_bad_commands_are_rejected_and_change_nothing():
    with ros_node() as (node, executor), bridge(seed=3, mode="realtime", error_throttle_s=0.0) as proc:
        rec = Recorder(node, {"/ground_truth/odom": Odometry, "/joint_states": JointState})
        cmd = node.create_publisher(TwistStamped, "/cmd_vel", QOS)
        arm = node.create_publisher(JointTrajectory, "/arm_controller/joint_trajectory", QOS)
        grip = node.create_publisher(Float64, "/gripper_controller/command", QOS)
        spin_until(executor, lambda: len(rec.messages["/joint_states"]) > 20 and
                   cmd.get_subscription_count() and arm.get_subscription_count()
                   and grip.get_subscription_count(), 30, proc, "the bridge's topics")
        before = rec.messages["/joint_states"][-1]
        bad_twist = TwistStamped()
        bad_twist.twist.linear.x = math.nan
        bad_twist.twist.angular.z = 0.5
        bad = [
            (cmd, bad_twist, "/cmd_vel rejected"),
            (arm, _traj(["no_such_joint"], [0.0]), "unknown joints"),
            (arm, _traj(["elbow_joint", "shoulder_joint"], [0.5]), "1 positions for 2 joints"),
            (arm, _traj(["elbow_joint"], [7.0]), "outside"),
            (arm, _traj(["lift_joint"], [math.inf]), "not finite"),
            (grip, Float64(data=math.nan), "gripper opening is not finite"),
            (grip, Float64(data=0.5), "outside"),
        ]
        for pub, msg, _ in bad:
            for _ in range(3):
                pub.publish(msg)
        for _, _, text in bad:
            spin_until(executor, lambda t=text: t in proc.log(), 20, proc, f"error '{text}'")
        n = len(rec.messages["/joint_states"])
        spin_until(executor, lambda: len(rec.messages["/joint_states"]) > n + 50, 30, proc,
                   "joint states after the bad input")
        assert proc.alive(), proc.log()[-2000:]
        after = rec.messages["/joint_states"][-1]
        moved = {name: abs(a - b) for name, a, b in zip(after.name, after.position, before.position)
                 if name not in ("FL", "FR", "BL", "BR") and abs(a - b) > 0.01}
        assert not moved, f"bad commands moved joints: {moved}"
        odom = rec.messages["/ground_truth/odom"]
        p0, p1 = odom[0].pose.pose.position, odom[-1].pose.pose.position
        assert math.hypot(p1.x - p0.x, p1.y - p0.y) < 0.005, "NaN cmd_vel moved the base"
        # and a good command still works afterwards
        grip.publish(Float64(data=0.05))
        spin_until(executor, lambda: any(
            name == "left_finger_joint" and abs(q - 0.03) < 0.005
            for name, q in zip(rec.messages["/joint_states"][-1].name,
                               rec.messages["/joint_states"][-1].position)), 20, proc,
            "the gripper to follow a valid command")


def test_a_huge_finite_cmd_vel_is_scaled_with_a_warning_and_the_physics_stays_finite():
    """Issue 16 defect 1: angular.z = 1e308 passed the finite check and made NaN wheel
    rates: /ground_truth/odom, /joint_states and /imu were NaN for good, without a word."""
    with ros_node() as (node, executor), bridge(seed=3, mode="realtime", error_throttle_s=0.0) as proc:
        rec = Recorder(node, {"/ground_truth/odom": Odometry, "/joint_states": JointState})
        cmd = node.create_publisher(TwistStamped, "/cmd_vel", QOS)
        spin_until(executor, lambda: len(rec.messages["/joint_states"]) > 5 and cmd.get_subscription_count(),
                   30, proc, "the bridge's topics")
        huge = TwistStamped()
        huge.twist.angular.z = 1e308
        for _ in range(5):
            cmd.publish(huge)
        spin_until(executor, lambda: "/cmd_vel clamped" in proc.log(), 20, proc, "the clamp warning")
        n = len(rec.messages["/ground_truth/odom"])
        spin_until(executor, lambda: len(rec.messages["/ground_truth/odom"]) > n + 25, 20, proc,
                   "odometry after the huge command")
        assert proc.alive(), proc.log()[-2000:]
        assert "beyond the base's limits" in proc.log()
        for msg in rec.messages["/ground_truth/odom"]:
            p, q, w = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.angular
            assert all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w, w.z)), msg
        for msg in rec.messages["/joint_states"]:
            assert all(math.isfinite(v) for v in (*msg.position, *msg.velocity, *msg.effort)), msg
        turning = [abs(m.twist.twist.angular.z) for m in rec.messages["/ground_truth/odom"][-10:]]
        assert max(turning) > 0.5, turning  # the base turns (at its limit), it is not poisoned


def test_perception_survives_a_robot_description_whose_camera_joint_has_no_parent():
    """Issue 16 defect 3: AttributeError in mounting.py killed the node, and the latched
    description killed every restart too."""
    from navgrasp_common.qos import LATCHED
    from sim_bridge.core import robot_model as rm
    from std_msgs.msg import String
    import regression as rg
    good = rm.build_urdf()
    bad = good.replace('<parent link="rgbd_camera_link"/><child link="rgbd_camera_optical_frame"/>',
                       '<child link="rgbd_camera_optical_frame"/>')
    assert bad != good
    proc = rg.start_perception(use_sim_time=False, lockstep=False, warn_throttle_s=0.0)
    with node_under_test(proc, "test_description") as (node, executor):
        pub = node.create_publisher(String, "/robot_description", LATCHED)
        spin_until(executor, lambda: pub.get_subscription_count() > 0, 30, proc, "perception's subscription")
        pub.publish(String(data=bad))
        spin_until(executor, lambda: "has no <parent" in proc.log(), 20, proc, "the one-line refusal")
        assert proc.alive() and "Traceback" not in proc.log(), proc.log()[-2000:]
        pub.publish(String(data=good))
        spin_until(executor, lambda: "camera mounting from /robot_description" in proc.log(), 20, proc,
                   "the valid description taken afterwards")


def test_the_filter_survives_a_deeply_nested_semantic_map():
    """Issue 16 defect 2: 10,000 nested '[' raised RecursionError in the filter."""
    from navgrasp_common.qos import LATCHED
    from navgrasp_common.core.world_gen import generate_world
    from std_msgs.msg import String
    import regression as rg
    proc = rg.start_filter(use_sim_time=False, lockstep=False, warn_throttle_s=0.0)
    with node_under_test(proc, "test_nested_map") as (node, executor):
        pub = node.create_publisher(String, "/semantic_map", LATCHED)
        spin_until(executor, lambda: pub.get_subscription_count() > 0, 30, proc, "the filter's subscription")
        pub.publish(String(data="[" * 10_000))
        spin_until(executor, lambda: "nested too deeply" in proc.log(), 20, proc, "the one-line refusal")
        pub.publish(String(data=generate_world(3).semantic_map().to_json()))
        spin_until(executor, lambda: "obstacles in the scan plane" in proc.log(), 20, proc, "the valid map")
        assert "Traceback" not in proc.log(), proc.log()[-2000:]


def test_initialpose_is_normalised_and_refused_outside_the_room_or_degenerate():
    """Issue 16 defect 4: a quaternion scaled by 2 (yaw 0.3) re-initialised at yaw 0.964, a
    zero quaternion was yaw 0, and (50, 50), outside the room, was accepted."""
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from navgrasp_common.qos import LATCHED
    from navgrasp_common.core.world_gen import generate_world
    from std_msgs.msg import String
    import regression as rg

    def initial(x, y, qz, qw):
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = "map"
        p = msg.pose.pose
        p.position.x, p.position.y, p.orientation.z, p.orientation.w = x, y, qz, qw
        msg.pose.covariance[0] = msg.pose.covariance[7] = 0.01
        msg.pose.covariance[35] = 0.01
        return msg

    proc = rg.start_filter(use_sim_time=False, lockstep=False, warn_throttle_s=0.0)
    with node_under_test(proc, "test_initialpose") as (node, executor):
        smap = node.create_publisher(String, "/semantic_map", LATCHED)
        init = node.create_publisher(PoseWithCovarianceStamped, "/initialpose", QOS)
        spin_until(executor, lambda: smap.get_subscription_count() and init.get_subscription_count(), 30, proc,
                   "the filter's subscriptions")
        smap.publish(String(data=generate_world(3).semantic_map().to_json()))
        spin_until(executor, lambda: "obstacles in the scan plane" in proc.log(), 20, proc, "the map")
        init.publish(initial(50.0, 50.0, 0.0, 1.0))
        spin_until(executor, lambda: "position (50.00, 50.00) m is outside the room" in proc.log(), 20, proc,
                   "the outside-the-room refusal")
        init.publish(initial(1.0, 1.0, 0.0, 0.0))
        spin_until(executor, lambda: "no orientation" in proc.log(), 20, proc, "the zero-quaternion refusal")
        assert "re-initialising" not in proc.log()
        init.publish(initial(1.0, 0.5, 2 * math.sin(0.15), 2 * math.cos(0.15)))
        spin_until(executor, lambda: "re-initialising at x=1.000 y=0.500 yaw=0.300" in proc.log(), 20, proc,
                   "the scaled quaternion's yaw")


def test_the_filter_survives_a_first_joint_state_without_names():
    """Found by test_fuzz_nodes: a first /joint_states with no names matched the filter's
    empty list of known names, and the wheel indices (None) were read: TypeError, exit 1."""
    import regression as rg
    proc = rg.start_filter(use_sim_time=False, lockstep=False, warn_throttle_s=0.0)
    with node_under_test(proc, "test_empty_joints") as (node, executor):
        pub = node.create_publisher(JointState, "/joint_states", QOS)
        spin_until(executor, lambda: pub.get_subscription_count() > 0, 30, proc, "the filter's subscription")

        def send():  # (again until taken: the filter's best-effort reader may match after our writer)
            pub.publish(JointState())  # no names, no velocities: as many of each
            pub.publish(JointState(name=["FL"], velocity=[1.0]))
            return "lacks wheel joints" in proc.log()
        spin_until(executor, send, 20, proc, "the one-line refusal")
        assert proc.alive() and "Traceback" not in proc.log(), proc.log()[-2000:]
