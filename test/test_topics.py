"""A separate process sees every contract topic with the right type, frame and rate."""
import json

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState, LaserScan
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from navgrasp_eval.harness import DRIVER, Recorder, bridge, ros_node, spin_until, stamp_s
from navgrasp_common.lockstep import LockstepParticipant

DURATION = 4.0
# topic: (type, frame_id or None, rate Hz or None)
CONTRACT = {
    "/clock": (Clock, None, 100.0),
    "/camera/color/image_raw": (Image, "rgbd_camera_optical_frame", 10.0),
    "/camera/depth/image_raw": (Image, "rgbd_camera_optical_frame", 10.0),
    "/camera/color/camera_info": (CameraInfo, "rgbd_camera_optical_frame", 10.0),
    "/camera/depth/camera_info": (CameraInfo, "rgbd_camera_optical_frame", 10.0),
    "/scan": (LaserScan, "lidar_link", 20.0),
    "/imu": (Imu, "imu_link", 100.0),
    "/joint_states": (JointState, "", 50.0),
    "/gripper/touch": (Bool, None, 50.0),
    "/ground_truth/odom": (Odometry, "map", 50.0),
    "/ground_truth/target_pose": (PoseStamped, "map", 2.0),
    "/diagnostics": (DiagnosticArray, "", 1.0),
    "/viz/scene": (MarkerArray, None, None),
}
LATCHED = {"/robot_description": String, "/semantic_map": String}
STATIC = {"/viz/transforms_static": TransformStamped}  # transient_local, depth 20


def test_contract_topics_types_frames_rates_and_reset():
    latched_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with ros_node() as (node, executor), bridge(seed=8, duration_s=DURATION,
                                               lockstep_participants=[DRIVER]) as proc:
        rec = Recorder(node, {t: spec[0] for t, spec in CONTRACT.items()})
        latched = Recorder(node, LATCHED, latched_qos)
        static = Recorder(node, STATIC, QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE,
                                                   durability=DurabilityPolicy.TRANSIENT_LOCAL))
        LockstepParticipant(node)
        spin_until(executor, lambda: "/cmd_vel" in dict(node.get_topic_names_and_types()), 30, proc,
                   "the bridge's subscriptions")
        names_types = dict(node.get_topic_names_and_types())
        spin_until(executor, lambda: not proc.alive(), 120, proc, "the bridge to finish")
        executor.spin_once(timeout_sec=0.2)
    for topic, (msg_type, frame, rate) in CONTRACT.items():
        msgs = rec.messages[topic]
        assert msgs, f"nothing on {topic}"
        if frame is not None:
            assert {m.header.frame_id for m in msgs} == {frame}, topic
        if rate is not None:
            stamps = [stamp_s(m.header) if hasattr(m, "header") else m.clock.sec + m.clock.nanosec * 1e-9
                      for m in msgs] if topic != "/gripper/touch" else None
            if stamps is None:
                measured = len(msgs) / DURATION
            else:
                measured = (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 1 else 0
            assert abs(measured - rate) <= 0.1 * rate, f"{topic}: {measured:.2f} Hz, want {rate}"
    rgb, depth = rec.messages["/camera/color/image_raw"][0], rec.messages["/camera/depth/image_raw"][0]
    assert (rgb.encoding, rgb.width, rgb.height, len(rgb.data)) == ("rgb8", 320, 240, 320 * 240 * 3)
    assert (depth.encoding, len(depth.data)) == ("32FC1", 320 * 240 * 4)
    assert [stamp_s(m.header) for m in rec.messages["/camera/color/image_raw"]] == \
        [stamp_s(m.header) for m in rec.messages["/camera/depth/image_raw"]]
    scan = rec.messages["/scan"][0]
    assert len(scan.ranges) == 36 and scan.range_max == 5.0
    children = {m.child_frame_id for m in static.messages["/viz/transforms_static"]}
    assert {"lidar_link", "imu_link", "rgbd_camera_link", "rgbd_camera_optical_frame"} <= children
    scene = rec.messages["/viz/scene"][-1].markers
    assert {m.ns for m in scene} == {"room", "table", "cubes", "target", "robot"}
    assert {m.header.frame_id for m in scene} == {"map"}
    assert sorted(m.text for m in scene if m.ns == "cubes") == sorted(["blue", "pink", "orange", "yellow", "black"])
    assert abs(len(rec.messages["/viz/scene"]) - 2.0 * DURATION) <= 1
    semantic = json.loads(latched.messages["/semantic_map"][0].data)
    assert semantic["seed"] == 8 and len(semantic["obstacles"]) == 5
    assert "<robot" in latched.messages["/robot_description"][0].data
    assert names_types["/cmd_vel"] == ["geometry_msgs/msg/TwistStamped"]


def test_reset_service_rebuilds_for_a_new_seed():
    latched_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with ros_node() as (node, executor), bridge(seed=8, mode="realtime") as proc:
        latched = Recorder(node, {"/semantic_map": String}, latched_qos)
        spin_until(executor, lambda: latched.messages["/semantic_map"], 30, proc, "semantic map")
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        setp = node.create_client(SetParameters, "/sim_bridge/set_parameters")
        reset = node.create_client(Trigger, "/sim/reset")
        spin_until(executor, lambda: setp.service_is_ready() and reset.service_is_ready(), 30, proc,
                   "services")
        fut = setp.call_async(SetParameters.Request(parameters=[Parameter("seed", value=21).to_parameter_msg()]))
        spin_until(executor, fut.done, 20, proc, "set seed")
        fut = reset.call_async(Trigger.Request())
        spin_until(executor, fut.done, 30, proc, "reset")
        assert fut.result().success, fut.result().message
        spin_until(executor, lambda: len(latched.messages["/semantic_map"]) >= 2, 20, proc,
                   "the new semantic map")
        assert json.loads(latched.messages["/semantic_map"][-1].data)["seed"] == 21
        assert proc.alive()
