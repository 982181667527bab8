"""A scripted grasp through the ROS topics: the robot can do the job before any autonomy.

The robot spawns at the approach pose; the test computes IK from the ground-truth cylinder
pose (its own DIRECT client), sends trajectories and gripper commands, lifts 0.1 m and
holds 3 s. Checks: the cylinder stays in the gripper (< 1 cm slip relative to the TCP),
both fingers press on it, no joint reaches its effort limit.
"""
import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from grasp_kinematics import grasp_waypoints
from navgrasp_eval.harness import DRIVER, Recorder, bridge, ros_node, run_lockstep, stamp_s
from sim_bridge.core import robot_model as rm
from sim_bridge.core.sim import Simulation
from navgrasp_common.core.world_gen import generate_world

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
G = rm.DEFAULT_GEOMETRY
# script, sim seconds
T_PREGRASP, T_GRASP, T_CLOSE, T_LIFT, T_HOLD, T_END = 1.0, 5.0, 7.5, 9.0, 11.5, 14.5
CLOSED = G.opening_range[0]
CYLINDER_DIAMETER = 0.08
# stowed arm with the lift up: everything above the table top, as when arriving at a table
CARRY_POSE = [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]


def _trajectory(joints, seconds):
    msg = JointTrajectory(joint_names=list(rm.TRAJECTORY_JOINTS))
    sec = int(seconds)
    msg.points = [JointTrajectoryPoint(positions=[float(joints[n]) for n in rm.TRAJECTORY_JOINTS],
                                       time_from_start=Duration(sec=sec, nanosec=int((seconds - sec) * 1e9)))]
    return msg


def _tcp_frame(kin, joints_msg, base_msg):
    """TCP pose from measured joints + base pose, through the kinematics client."""
    p = base_msg.pose.pose
    kin.place_base((p.position.x, p.position.y, p.position.z),
                   (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w))
    for name, q in zip(joints_msg.name, joints_msg.position):
        kin.client.resetJointState(kin.robot_id, kin.joint_index[name], q)
    pos, quat = kin.link_pose(rm.TCP_LINK)
    rot = np.array(kin.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
    return pos, rot


@pytest.mark.parametrize("seed", [2, 7, 13])
def test_scripted_grasp_lift_and_hold(seed):
    spec = generate_world(seed)
    kin = Simulation()
    kin.build(spec, spawn=spec.approach)
    x, y = spec.target_xy
    plan = grasp_waypoints(kin, (x, y, spec.target_z))
    for name, res in plan.items():
        assert res.position_error < 0.005 and res.within_limits, f"{name}: {res}"

    with ros_node() as (node, executor), bridge(seed=seed, duration_s=T_END,
                                               lockstep_participants=[DRIVER],
                                               spawn_x=spec.approach.x, spawn_y=spec.approach.y,
                                               spawn_yaw=spec.approach.yaw,
                                               initial_arm=CARRY_POSE) as proc:
        arm = node.create_publisher(JointTrajectory, "/arm_controller/joint_trajectory", QOS)
        grip = node.create_publisher(Float64, "/gripper_controller/command", QOS)
        rec = Recorder(node, {"/ground_truth/target_pose": PoseStamped, "/ground_truth/odom": Odometry,
                              "/joint_states": JointState, "/gripper/touch": Bool,
                              "/diagnostics": DiagnosticArray})
        sent = set()

        def script(stamp_ns):
            t = stamp_ns / 1e9
            for key, when, action in (
                    ("pre", T_PREGRASP, lambda: arm.publish(_trajectory(plan["pregrasp"].joints, 3.0))),
                    ("down", T_GRASP, lambda: arm.publish(_trajectory(plan["grasp"].joints, 2.0))),
                    ("close", T_CLOSE, lambda: grip.publish(Float64(data=CLOSED))),
                    ("lift", T_LIFT, lambda: arm.publish(_trajectory(plan["lift"].joints, 2.0)))):
                if t >= when and key not in sent:
                    sent.add(key)
                    action()

        run_lockstep(node, executor, proc, script)
        executor.spin_once(timeout_sec=0.2)

    def latest(topic, before):
        msgs = [m for m in rec.messages[topic] if stamp_s(m.header) <= before]
        return msgs[-1]

    target0 = latest("/ground_truth/target_pose", T_PREGRASP).pose.position
    rel = []
    for when in (T_HOLD, T_END - 0.1):
        pos, rot = _tcp_frame(kin, latest("/joint_states", when), latest("/ground_truth/odom", when))
        cyl = latest("/ground_truth/target_pose", when).pose.position
        rel.append(rot.T @ (np.array([cyl.x, cyl.y, cyl.z]) - pos))
    kin.close()
    lifted = latest("/ground_truth/target_pose", T_END).pose.position.z - target0.z
    assert lifted > 0.08, f"cylinder lifted only {lifted:.3f} m"
    slip = float(np.linalg.norm(rel[1] - rel[0]))
    assert slip < 0.01, f"cylinder slipped {slip * 1000:.1f} mm in the gripper during the hold"
    js = latest("/joint_states", T_END)
    fingers = {n: (q, e) for n, q, e in zip(js.name, js.position, js.effort) if n in rm.FINGER_JOINTS}
    expected_q = (G.finger_open_gap - CYLINDER_DIAMETER) / 2
    for name, (q, effort) in fingers.items():
        assert abs(q - expected_q) < 0.005, f"{name} at {q:.4f} m: not resting on the cylinder"
        assert abs(effort) > 1.0, f"{name} presses with {effort:.2f} N only"
    touches = [m.data for m in rec.messages["/gripper/touch"]]
    assert touches[-1], "touch sensor off while holding"
    hold_diag = [d for d in rec.messages["/diagnostics"] if stamp_s(d.header) > T_LIFT + 2.0]
    assert hold_diag, "no diagnostics during the hold"
    for d in hold_diag:
        vals = {kv.key: float(kv.value) for kv in d.status[0].values if kv.key.endswith(".peak_ratio")}
        over = {k: v for k, v in vals.items() if v >= 1.0 and k.split(".")[0] not in rm.WHEEL_JOINTS}
        assert not over, f"joints at their effort limit while holding: {over}"
