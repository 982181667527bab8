"""perception_node as a separate process: bad input, a real rendered frame, the debug
image, and the live graph (bridge, particle filter, perception) in lockstep."""
import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

import regression as rg
from node_testing import node_under_test, rendered_view
from navgrasp_eval.harness import RELIABLE, spin_for, spin_until, wait_matched
from navgrasp_common.stamps import ns_of, time_of

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
SEED = 9
S = 1_000_000_000


@pytest.fixture(scope="module")
def rendered():
    """A real frame from the sim bridge's renderer: the robot 0.6 m behind world 9's
    approach pose, facing the table; with its pose, camera_info and the target's truth."""
    return rendered_view(SEED)


@pytest.fixture
def graph():
    node_proc = rg.start_perception(use_sim_time=False, lockstep=False, warn_throttle_s=0.0)
    with node_under_test(node_proc, "test_camera") as (node, executor):
        got = {"target": [], "markers": [], "debug": []}
        subs = [node.create_subscription(PoseStamped, "/perception/target_pose", got["target"].append, RELIABLE),
                node.create_subscription(MarkerArray, "/perception/detections", got["markers"].append, RELIABLE)]
        pubs = {"color": node.create_publisher(Image, "/camera/color/image_raw", RELIABLE),
                "depth": node.create_publisher(Image, "/camera/depth/image_raw", RELIABLE),
                "info": node.create_publisher(CameraInfo, "/camera/color/camera_info", RELIABLE),
                "pose": node.create_publisher(PoseWithCovarianceStamped, "/localization/pose", RELIABLE),
                "urdf": node.create_publisher(String, "/robot_description", LATCHED)}
        wait_matched(executor, pubs.values(), subs, 20.0, node_proc, what="the perception node's endpoints")
        yield node_proc, node, executor, pubs, got


def images(t_ns: int, rgb, depth, color_encoding="rgb8", depth_encoding="32FC1"):
    header = {"stamp": time_of(t_ns), "frame_id": "rgbd_camera_optical_frame"}
    h, w = depth.shape
    color = Image(height=h, width=w, encoding=color_encoding, step=3 * w, data=rgb.tobytes())
    dep = Image(height=h, width=w, encoding=depth_encoding, step=4 * w, data=depth.tobytes())
    for msg in (color, dep):
        msg.header.stamp, msg.header.frame_id = header["stamp"], header["frame_id"]
    return color, dep


def pose_msg(t_ns: int, x: float, y: float, yaw: float) -> PoseWithCovarianceStamped:
    msg = PoseWithCovarianceStamped()
    msg.header.stamp, msg.header.frame_id = time_of(t_ns), "map"
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return msg


def send(pubs, t_ns, color, depth, pose, info=None, executor=None):
    if info is not None:
        info.header.stamp = time_of(t_ns)
        pubs["info"].publish(info)
    pubs["color"].publish(color)
    if executor is not None:
        spin_for(executor, 0.05)
    pubs["depth"].publish(depth)
    pubs["pose"].publish(pose_msg(t_ns, *pose))


def test_bad_input_warns_and_a_real_frame_still_gives_the_target(graph, rendered):
    proc, node, executor, pubs, got = graph
    rgb, depth, pose = rendered["rgb"], rendered["depth"], rendered["pose"]

    def send_(*a):
        send(*a, executor=executor)
    log = proc.log

    send_(pubs, 1 * S, *images(1 * S, rgb, depth), pose)  # without its camera_info: waits for it
    bad_info = CameraInfo(width=320, height=240, k=[0.0] * 9)
    bad_info.header.stamp = time_of(1 * S)
    pubs["info"].publish(bad_info)
    spin_until(executor, lambda: "camera_info ignored" in log(), 10.0, what="bad camera_info warning")

    small = CameraInfo(width=160, height=120, k=list(rendered["info"].k))
    send_(pubs, 2 * S, *images(2 * S, rgb, depth), pose, small)  # intrinsics for another size
    spin_until(executor, lambda: "intrinsics are for 160x120, images are 320x240" in log(), 10.0,
               what="size-mismatch warning")

    info = rendered["info"]
    color, dep = images(3 * S, rgb, depth, color_encoding="mono8")
    send_(pubs, 3 * S, color, dep, pose, info)
    spin_until(executor, lambda: "colour image encoding 'mono8'" in log(), 10.0, what="encoding warning")

    color, dep = images(4 * S, rgb, depth)
    dep.data = dep.data[: len(dep.data) // 2]  # truncated
    send_(pubs, 4 * S, color, dep, pose, info)
    spin_until(executor, lambda: "32FC1 image 320x240 with step 1280 and 153600 bytes" in log(), 10.0,
               what="truncated-depth warning")

    nan_depth = np.full_like(depth, np.nan)
    send_(pubs, 5 * S, *images(5 * S, rgb, nan_depth), pose, info)
    spin_until(executor, lambda: "no usable depth" in log(), 10.0, what="all-NaN warning")
    assert "frame at 1.000 s dropped: camera_info never came" in log()  # when frame 2 was handled
    spin_for(executor, 0.3)
    assert not got["target"], "a target was reported from bad input"
    assert proc.alive(), log()[-2000:]

    # the node still works: a good frame gives the target, to about a centimetre
    pubs["urdf"].publish(String(data=rendered["urdf"]))
    spin_until(executor, lambda: "camera mounting from /robot_description" in log(), 10.0, what="the URDF")
    send_(pubs, 6 * S, *images(6 * S, rgb, depth), pose, info)
    spin_until(executor, lambda: got["target"], 10.0, what="a target pose")
    msg = got["target"][-1]
    assert msg.header.frame_id == "map" and ns_of(msg.header.stamp) == 6 * S
    p = msg.pose.position
    assert np.linalg.norm(np.array([p.x, p.y, p.z]) - rendered["truth"]) < 0.015
    def stamped():
        return [a for a in got["markers"] if a.markers and ns_of(a.markers[0].header.stamp) == 6 * S]

    spin_until(executor, stamped, 5.0, what="detection markers of the good frame")
    names = {m.ns for m in stamped()[-1].markers}
    assert {"target", "table", "labels"} <= names, names

    # time going back (a bag loop) forgets the scene
    send_(pubs, 1 * S, *images(1 * S, rgb, depth), pose, info)
    spin_until(executor, lambda: "time went back" in log(), 10.0, what="the reset warning")


def test_debug_image_is_published_to_a_subscriber(graph, rendered):
    proc, node, executor, pubs, got = graph
    debug = []

    def send_(*a):
        send(*a, executor=executor)
    sub = node.create_subscription(Image, "/perception/debug_image", debug.append, RELIABLE)
    spin_until(executor, lambda: sub.get_publisher_count() > 0, 10.0, what="the debug image publisher")
    spin_for(executor, 0.3)
    send_(pubs, 1 * S, *images(1 * S, rendered["rgb"], rendered["depth"]), rendered["pose"], rendered["info"])
    spin_until(executor, lambda: debug, 10.0, what="a debug image")
    img = debug[0]
    assert (img.width, img.height, img.encoding) == (320, 240, "rgb8")
    drawn = np.frombuffer(img.data, np.uint8).reshape(240, 320, 3)
    assert np.count_nonzero(np.any(drawn != rendered["rgb"], axis=2)) > 100  # contours and labels


def test_live_graph_in_lockstep_finds_the_target(tmp_path):
    """Bridge, particle filter, perception and recorder in lockstep (the golden-bag
    recipe): every camera frame is handled, and the target is placed within 2 cm of the
    truth once the robot is near (the estimate includes the filter's error)."""
    bag = str(tmp_path / "perception_live")
    rg.record_perception(bag)
    m = rg.load(bag, ["/camera/color/image_raw", "/perception/detections", "/perception/target_pose",
                      "/ground_truth/target_pose"])
    frames = len(m["/camera/color/image_raw"])
    assert frames == int(rg.PERCEPTION_DURATION * rg.PERCEPTION_CAMERA_HZ)
    assert len(m["/perception/detections"]) == frames
    targets = m["/perception/target_pose"]
    assert len(targets) >= frames - 2, f"target seen in {len(targets)} of {frames} frames"
    gt = m["/ground_truth/target_pose"][-1].pose.position
    last = targets[-1].pose.position
    err = math.dist((last.x, last.y, last.z), (gt.x, gt.y, gt.z))
    assert err < 0.02, f"target {err * 100:.1f} cm off"
