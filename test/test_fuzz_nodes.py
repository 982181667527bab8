"""Property-based fuzzing (hypothesis) of every node: the bridge, the particle filter,
perception, the planner, arm control and the FSM, each in its own process.

Each node gets random and malformed messages of every type it subscribes to (found in the
graph, not listed here): numbers NaN, inf, huge or tiny, lengths that disagree, stamps
near and far from the clock, unknown frames and joints, hostile text (deep nesting, valid
documents truncated or corrupted), images whose size disagrees with their data, and bytes
that are not the message. Then: the node is still up, every number it published is
finite, and a valid input afterwards still gives the right output. Bounded: ``EXAMPLES``
batches per node (one message per subscribed topic each, and some garbage bytes), the
examples derandomised (the same messages every run), no example database.

The counts of messages sent (node, topic, type) are printed (``pytest -s``) and kept in
``FUZZ_COUNTS_PATH`` when that variable is set.
"""
from __future__ import annotations

import importlib
import json
import math
import os
from array import array
from typing import Callable, Dict

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from rclpy._rclpy_pybind11 import NodeNameNonExistentError, RCLError
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

import fuzz_messages as fm
from navgrasp_common.launch import NodeProcess
from navgrasp_common.lockstep import SettledMatch
from navgrasp_common.stamps import ns_of, time_of
from navgrasp_eval.harness import ros_node, spin_until
from node_testing import rendered_view

EXAMPLES = 40  # hypothesis examples (batches) per node
GARBAGE_EVERY = 4  # every 4th batch also sends serialized garbage to one topic
START_TIMEOUT_S = 40.0
DISCOVERY_SETTLE_S = 1.0  # wall s the node's endpoints must stay the same before fuzzing
VALID_TIMEOUT_S = 30.0
SKIP_TOPICS = {"/parameter_events"}
NOT_FINITE_OK = {("sensor_msgs/LaserScan", "ranges"), ("sensor_msgs/LaserScan", "intensities")}
PUB_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
S = 1_000_000_000
COUNTS: Dict[str, Dict[str, int]] = {}


def _class(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _type_name(msg) -> str:
    return f"{type(msg).__module__.split('.')[0]}/{type(msg).__name__}"


def not_finite(msg, path: str = "") -> list:
    """Paths of the non-finite numbers in a message (recursively)."""
    bad = []
    kind = _type_name(msg)
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        where = f"{path}.{name}" if path else name
        if (kind, name) in NOT_FINITE_OK:
            continue
        if isinstance(value, float):
            if not math.isfinite(value):
                bad.append(f"{where}={value}")
        elif isinstance(value, (list, tuple, array, np.ndarray)):
            for i, v in enumerate(value):
                if isinstance(v, (float, np.floating)) and not math.isfinite(v):
                    bad.append(f"{where}[{i}]={v}")
                elif hasattr(v, "get_fields_and_field_types"):
                    bad += not_finite(v, f"{where}[{i}]")
        elif hasattr(value, "get_fields_and_field_types"):
            bad += not_finite(value, where)
    return bad


class Outputs:
    """Every message the node under test publishes (images aside), checked for finiteness
    as it comes; the last few kept per topic."""

    def __init__(self, node, topics):
        self.last: Dict[str, list] = {}
        self.bad: list = []
        self.count = 0
        for topic, type_name in topics:
            self.last[topic] = []
            node.create_subscription(_class(type_name), topic, lambda m, t=topic: self._take(t, m),
                                     qos_profile_sensor_data)

    def _take(self, topic, msg):
        self.count += 1
        self.last[topic] = (self.last[topic] + [msg])[-50:]
        bad = not_finite(msg)
        if bad and len(self.bad) < 20:
            self.bad.append(f"{topic}: {bad[:5]}")


def _endpoints(node, name):
    subs = [(t, ty[0]) for t, ty in node.get_subscriber_names_and_types_by_node(name, "/") if t not in SKIP_TOPICS]
    pubs = [(t, ty[0]) for t, ty in node.get_publisher_names_and_types_by_node(name, "/")
            if t not in SKIP_TOPICS | {"/rosout"} and ty[0] != "sensor_msgs/msg/Image"]
    return sorted(subs), sorted(pubs)


def _texts():
    from sim_bridge.core import robot_model as rm
    from navgrasp_common.core.world_gen import generate_world
    return {"/semantic_map": [generate_world(3).semantic_map().to_json()],
            "/robot_description": [rm.build_urdf()],
            "/navigate/status": ['{"state": "active", "reason": "", "goal_stamp": 5, "stamp": 7}'],
            "/arm/status": ['{"state": "succeeded", "code": "", "reason": "", "goal_stamp": 5, "stamp": 7}'],
            "/arm/command": ['{"command": "place", "stamp": 1000000000}']}


def fuzz(proc: NodeProcess, name: str, check_valid: Callable) -> None:
    """Start-to-end fuzzing of one node (see the module docstring)."""
    try:
        _fuzz(proc, name, check_valid)
    finally:
        code = proc.stop(20.0)
    assert code == 0, f"{name} exited with {code}\n{proc.log()[-3000:]}"


def _fuzz(proc: NodeProcess, name: str, check_valid: Callable) -> None:
    texts = _texts()
    counts = COUNTS.setdefault(name, {})
    with ros_node(f"fuzz_{name}") as (node, executor):
        found = {}
        settled = SettledMatch(DISCOVERY_SETTLE_S)  # endpoints are discovered one by one

        def discovered():
            try:
                found["subs"], found["pubs"] = _endpoints(node, name)
            except NodeNameNonExistentError:
                return False
            return proc.alive() and found["subs"] and settled.settled((tuple(found["subs"]), tuple(found["pubs"])))
        spin_until(executor, discovered, START_TIMEOUT_S, proc, f"{name}'s subscriptions")
        subs = found["subs"]
        outputs = Outputs(node, found["pubs"])
        pubs = {topic: node.create_publisher(_class(ty), topic, PUB_QOS) for topic, ty in subs}
        spin_until(executor, lambda: all(p.get_subscription_count() > 0 for p in pubs.values()),
                   START_TIMEOUT_S, proc, f"{name} matching the fuzz publishers")
        strategies = {topic: fm.message(_class(ty), {"data": texts.get(topic, ())}) for topic, ty in subs}
        batch = st.fixed_dictionaries(strategies)
        step = {"n": 0}

        @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
                  suppress_health_check=list(HealthCheck), phases=[Phase.generate])
        @given(batch=batch, garbage=fm.garbage(), victim=st.sampled_from(sorted(pubs)))
        def send(batch, garbage, victim):
            for topic, msg in batch.items():
                pubs[topic].publish(msg)
                key = f"{topic} [{_type_name(msg)}]"
                counts[key] = counts.get(key, 0) + 1
            step["n"] += 1
            if step["n"] % GARBAGE_EVERY == 0:
                try:
                    pubs[victim].publish(garbage)
                except RCLError:  # our own writer may refuse bytes too short for the type
                    pass
                else:
                    counts[f"{victim} [garbage bytes]"] = counts.get(f"{victim} [garbage bytes]", 0) + 1
            for _ in range(3):
                executor.spin_once(timeout_sec=0.0)
            assert proc.alive(), f"{name} died:\n{proc.log()[-3000:]}"

        send()
        check_valid(node, executor, proc, pubs, outputs)
        assert proc.alive(), f"{name} died:\n{proc.log()[-3000:]}"
        assert not outputs.bad, f"{name} published non-finite numbers: {outputs.bad}"
        assert "Traceback" not in proc.log(), proc.log()[-3000:]
    total = sum(counts.values())
    print(f"\n[fuzz] {name}: {total} messages sent, {outputs.count} outputs checked")
    for key, n in sorted(counts.items()):
        print(f"[fuzz]   {key}: {n}")
    path = os.environ.get("FUZZ_COUNTS_PATH")
    if path:
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(COUNTS, fh, indent=2)


# ---------------------------------------------------------------- the valid input afterwards
def _clock_back(executor, proc, pubs, to_ns):
    """/clock far ahead, then back to ``to_ns`` (one writer: they arrive in that order): the
    node forgets whatever the fuzz left queued (the genuine reset of a bag loop)."""
    from rosgraph_msgs.msg import Clock
    pubs["/clock"].publish(Clock(clock=time_of(2_000_000 * S)))
    pubs["/clock"].publish(Clock(clock=time_of(to_ns)))
    spin_until(executor, lambda: f"/clock went back to {to_ns / S:.3f} s" in proc.log(), VALID_TIMEOUT_S, proc,
               "the clock going back")


def check_bridge(node, executor, proc, pubs, outputs):
    from std_msgs.msg import Float64
    spin_until(executor, lambda: outputs.last["/joint_states"], VALID_TIMEOUT_S, proc, "joint states")
    pubs["/gripper_controller/command"].publish(Float64(data=0.05))

    def fingers_at_opening():
        m = outputs.last["/joint_states"][-1]
        return any(n == "left_finger_joint" and abs(q - 0.03) < 0.005 for n, q in zip(m.name, m.position))
    spin_until(executor, fingers_at_opening, VALID_TIMEOUT_S, proc, "the gripper to follow a valid command")
    n = outputs.count
    spin_until(executor, lambda: outputs.count > n + 100, VALID_TIMEOUT_S, proc, "the bridge publishing on")


TRUTH = (0.6, -0.4, 0.5)


def check_filter(node, executor, proc, pubs, outputs):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from localization.core.world_map import WorldMap, expected_ranges
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState, LaserScan
    from navgrasp_common.core.world_gen import generate_world
    from std_msgs.msg import String
    spec = generate_world(3)
    pubs["/semantic_map"].publish(String(data=spec.semantic_map().to_json()))
    # (taken by the time the clock below has gone back: the map is published seconds before the scans)
    t0 = 10 * S
    _clock_back(executor, proc, pubs, t0)
    init = PoseWithCovarianceStamped()
    init.header.frame_id = "map"
    p = init.pose.pose
    p.position.x, p.position.y = TRUTH[0], TRUTH[1]
    p.orientation.z, p.orientation.w = math.sin(TRUTH[2] / 2), math.cos(TRUTH[2] / 2)
    init.pose.covariance[0] = init.pose.covariance[7] = 0.02 ** 2
    init.pose.covariance[35] = 0.01 ** 2
    pubs["/initialpose"].publish(init)
    spin_until(executor, lambda: "re-initialising at x=0.600 y=-0.400 yaw=0.500" in proc.log(), VALID_TIMEOUT_S,
               proc, "the valid /initialpose")
    inc = 2 * math.pi / 36
    ranges = expected_ranges(WorldMap.from_semantic_map(spec.semantic_map()), np.array(TRUTH),
                             np.arange(36) * inc, 5.0)
    for k in range(1, 21):
        t = t0 + k * S // 20
        pubs["/clock"].publish(Clock(clock=time_of(t)))
        joints = JointState(name=["FL", "FR", "BL", "BR"], position=[0.0] * 4, velocity=[0.0] * 4,
                            effort=[0.0] * 4)
        joints.header.stamp = time_of(t)
        pubs["/joint_states"].publish(joints)
        scan = LaserScan(angle_min=0.0, angle_max=inc * 35, angle_increment=inc, range_min=0.12, range_max=5.0,
                         ranges=[float(r) for r in ranges])
        scan.header.stamp, scan.header.frame_id = time_of(t), "lidar_link"
        pubs["/scan"].publish(scan)
    last = t0 + S

    def at_last():
        poses = outputs.last["/localization/pose"]
        return poses and ns_of(poses[-1].header.stamp) == last
    spin_until(executor, at_last, VALID_TIMEOUT_S, proc, "the pose of the last valid scan")
    est = outputs.last["/localization/pose"][-1].pose.pose.position
    assert math.hypot(est.x - TRUTH[0], est.y - TRUTH[1]) < 0.05, (est, TRUTH, proc.log()[-2000:])


def check_perception(node, executor, proc, pubs, outputs):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from navgrasp_common.core.pose import quaternion_of_yaw
    from sensor_msgs.msg import Image
    from sim_bridge.core import robot_model as rm
    from std_msgs.msg import Header, String
    view = rendered_view(9)
    pose, truth, info = view["pose"], view["truth"], view["info"]
    pubs["/robot_description"].publish(String(data=view["urdf"]))
    t = 6 * S
    _clock_back(executor, proc, pubs, t)
    header = dict(stamp=time_of(t), frame_id=rm.CAMERA_OPTICAL_FRAME)
    h, w = view["depth"].shape
    color = Image(header=Header(**header), height=h, width=w, encoding="rgb8", step=3 * w,
                  data=view["rgb"].tobytes())
    depth = Image(header=Header(**header), height=h, width=w, encoding="32FC1", step=4 * w,
                  data=view["depth"].tobytes())
    info.header = Header(**header)
    loc = PoseWithCovarianceStamped()
    loc.header.stamp, loc.header.frame_id = time_of(t), "map"
    loc.pose.pose.position.x, loc.pose.pose.position.y = pose[0], pose[1]
    _, _, loc.pose.pose.orientation.z, loc.pose.pose.orientation.w = quaternion_of_yaw(pose[2])
    pubs["/localization/pose"].publish(loc)
    pubs["/camera/color/camera_info"].publish(info)
    pubs["/camera/color/image_raw"].publish(color)
    pubs["/camera/depth/image_raw"].publish(depth)

    def target_at_t():
        got = outputs.last["/perception/target_pose"]
        return got and ns_of(got[-1].header.stamp) == t
    spin_until(executor, target_at_t, VALID_TIMEOUT_S, proc, "the target of the valid frame")
    p = outputs.last["/perception/target_pose"][-1].pose.position
    assert np.linalg.norm(np.array([p.x, p.y, p.z]) - truth) < 0.015, (p, truth)


def _wall_ns(node) -> int:
    return node.get_clock().now().nanoseconds


def _statuses(outputs, topic):
    out = []
    for m in outputs.last[topic]:
        try:
            out.append(json.loads(m.data))
        except ValueError:
            pass
    return out


def check_planner(node, executor, proc, pubs, outputs):
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
    from navgrasp_common.core.pose import quaternion_of_yaw
    from navgrasp_common.core.world_gen import generate_world
    from std_msgs.msg import String
    spec = generate_world(3)
    pubs["/semantic_map"].publish(String(data=spec.semantic_map().to_json()))
    spin_until(executor, lambda: "semantic map: " in proc.log(), VALID_TIMEOUT_S, proc, "the valid map")
    now = _wall_ns(node)
    pose = PoseWithCovarianceStamped()
    pose.header.stamp, pose.header.frame_id = time_of(now), "map"
    pose.pose.pose.orientation.w = 1.0
    pubs["/localization/pose"].publish(pose)
    goal = PoseStamped()
    goal.header.stamp, goal.header.frame_id = time_of(now + 1), "map"
    a = spec.approach  # the world's grasp approach pose: free and reachable
    goal.pose.position.x, goal.pose.position.y = a.x, a.y
    _, _, goal.pose.orientation.z, goal.pose.orientation.w = quaternion_of_yaw(a.yaw)
    pubs["/navigate/goal"].publish(goal)

    def answered():
        for _ in range(5):  # keep the pose fresh while it plans
            pose.header.stamp = time_of(_wall_ns(node))
            pubs["/localization/pose"].publish(pose)
            executor.spin_once(timeout_sec=0.02)
        return any(s.get("goal_stamp") == now + 1 for s in _statuses(outputs, "/navigate/status"))
    spin_until(executor, answered, VALID_TIMEOUT_S, proc, "the status of the valid goal")
    status = [s for s in _statuses(outputs, "/navigate/status") if s.get("goal_stamp") == now + 1][-1]
    assert status["state"] in ("active", "succeeded"), status


def check_arm(node, executor, proc, pubs, outputs):
    from std_msgs.msg import String
    stamp = _wall_ns(node)
    pubs["/arm/command"].publish(String(data=json.dumps({"command": "no_such_word", "stamp": stamp})))

    def refused():
        return any((s.get("refused") or {}).get("code") == "unknown_command" for s in _statuses(outputs, "/arm/status"))
    spin_until(executor, refused, VALID_TIMEOUT_S, proc, "the refusal of an unknown command word")


FSM_STATES = {"idle", "search", "navigate", "approach", "grasp", "lift", "place", "success", "failure"}


def check_fsm(node, executor, proc, pubs, outputs):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from navgrasp_common.core.world_gen import generate_world
    from std_msgs.msg import String
    pubs["/semantic_map"].publish(String(data=generate_world(3).semantic_map().to_json()))
    n = len(outputs.last["/fsm/state"])
    pose = PoseWithCovarianceStamped()
    pose.header.stamp, pose.header.frame_id = time_of(_wall_ns(node)), "map"
    pose.pose.pose.orientation.w = 1.0
    pubs["/localization/pose"].publish(pose)
    spin_until(executor, lambda: len(outputs.last["/fsm/state"]) > n, VALID_TIMEOUT_S, proc,
               "the FSM publishing its state")
    states = _statuses(outputs, "/fsm/state")
    assert states and all(s.get("state") in FSM_STATES for s in states), states[-3:]


NODES = {
    "sim_bridge": (("sim_bridge", "sim_bridge_node", {"seed": 3, "mode": "realtime", "error_throttle_s": 1.0}),
                   check_bridge),
    "particle_filter": (("localization", "particle_filter_node",
                         {"use_sim_time": False, "lockstep": False, "warn_throttle_s": 0.0}), check_filter),
    "perception": (("perception", "perception_node",
                    {"use_sim_time": False, "lockstep": False, "warn_throttle_s": 0.0}), check_perception),
    "planner": (("planner", "planner_node", {"use_sim_time": False, "lockstep": False}), check_planner),
    "arm_control": (("arm_control", "arm_control_node", {"use_sim_time": False, "lockstep": False}), check_arm),
    "fsm": (("fsm", "fsm_node", {"use_sim_time": False, "lockstep": False}), check_fsm),
}


@pytest.mark.parametrize("name", list(NODES))
def test_fuzzed_node_stays_up_finite_and_correct(name):
    (package, exe, params), check = NODES[name]
    fuzz(NodeProcess(package, exe, params), name, check)
