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
