"""Regression replay against golden bags (bags/golden/<case>/).

A golden bag holds a run's inputs and the outputs of the node(s) under test. The harness
replays the inputs into a fresh graph, collects the outputs, and compares them with the
golden ones message by message: integers and strings exactly, floats within a stated
tolerance per field, angles wrapped. A mismatch names the topic, the message, the field
and by how much. Every case is one row of :data:`CASES`; ``test_regression.py`` runs
each the same way.

Regenerate a golden bag on purpose (and commit it):

    scripts/regen_golden.sh sim_bridge_drive
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import sys
from dataclasses import dataclass, field
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Tuple

import rclpy.serialization
from rclpy.qos import QoSProfile, ReliabilityPolicy

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from navgrasp_bag.core.bagfile import read_messages, read_topics  # noqa: E402
from navgrasp_bag.recorder_node import message_class  # noqa: E402
from navgrasp_common.launch import NodeProcess  # noqa: E402
from navgrasp_common.stamps import ns_of  # noqa: E402
from navgrasp_eval.drive_scripts import MIXED, cmd_vel_driver  # noqa: E402
from navgrasp_eval.harness import DRIVER, bridge, ros_node, run_lockstep, wait_matched  # noqa: E402
from planner.core.follower import FollowerConfig  # noqa: E402

ROOT = os.path.dirname(HERE)

GOLDEN_DIR = os.path.join(ROOT, "bags", "golden")
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
STOP_TIMEOUT_S = 20.0


# ---------------------------------------------------------------------- comparing
@dataclass
class Tolerance:
    """Absolute tolerance for float fields whose dotted path starts with a key; fields
    listed in ``angles`` are compared as angles (wrapped to [-pi, pi))."""
    floats: Dict[str, float] = field(default_factory=lambda: {"": 0.0})
    angles: Tuple[str, ...] = ()

    def of(self, path: str) -> float:
        best = ""
        for key in self.floats:
            if path.startswith(key) and len(key) >= len(best):
                best = key
        return self.floats.get(best, 0.0)


def flatten(msg, prefix: str = "") -> Dict[str, object]:
    """Message -> {dotted.field[index]: leaf value}."""
    out: Dict[str, object] = {}
    if hasattr(msg, "get_fields_and_field_types"):
        for name in msg.get_fields_and_field_types():
            out.update(flatten(getattr(msg, name), f"{prefix}{name}."))
        return out
    key = prefix[:-1]
    if isinstance(msg, (bytes, bytearray)) or (hasattr(msg, "__len__") and not isinstance(msg, str)):
        seq = list(msg)
        out[f"{key}.len"] = len(seq)
        for i, v in enumerate(seq):
            out.update(flatten(v, f"{key}[{i}]."))
        return out
    out[key] = msg
    return out


def compare(topic: str, index: int, want, got, tol: Tolerance) -> List[str]:
    """Differences between two messages, one line each (empty when they match)."""
    a, b = flatten(want), flatten(got)
    diffs = []
    for path in sorted(set(a) | set(b)):
        if path not in a or path not in b:
            diffs.append(f"{topic} message {index}: field {path} only in {'golden' if path in a else 'replay'}")
            continue
        x, y = a[path], b[path]
        if isinstance(x, float) or isinstance(y, float):
            if x == y or (math.isnan(x) and math.isnan(y)):
                continue  # equal, also both +inf (no return) or both NaN
            d = float(y) - float(x)
            if any(path.startswith(p) for p in tol.angles):
                d = math.atan2(math.sin(d), math.cos(d))
            if not abs(d) <= tol.of(path):
                diffs.append(f"{topic} message {index}: {path} golden {x!r} replay {y!r} "
                             f"(off by {d:.3g}, tolerance {tol.of(path):.3g})")
        elif x != y:
            diffs.append(f"{topic} message {index}: {path} golden {x!r} replay {y!r}")
    return diffs


def compare_streams(golden: Dict[str, list], replay: Dict[str, list],
                    tolerances: Dict[str, Tolerance], limit: int = 20) -> List[str]:
    diffs: List[str] = []
    for topic, tol in tolerances.items():
        g, r = golden.get(topic, []), replay.get(topic, [])
        if len(g) != len(r):
            diffs.append(f"{topic}: golden has {len(g)} messages, replay {len(r)}")
        for i, (a, b) in enumerate(zip(g, r)):
            diffs += compare(topic, i, a, b, tol)
            if len(diffs) >= limit:
                return diffs[:limit] + ["... (more differences cut)"]
    return diffs


def load(bag: str, topics: Iterable[str]) -> Dict[str, list]:
    """Decoded messages of a bag per topic, in log-time order."""
    out: Dict[str, list] = {t: [] for t in topics}
    for m in read_messages(bag, list(out)):
        out[m.topic].append(rclpy.serialization.deserialize_message(m.data, message_class(m.type)))
    return out


def type_of(bag: str, topic: str) -> type:
    return message_class(read_topics(bag)[topic].type)


# ---------------------------------------------------------------------- running nodes
def start_recorder(out_dir: str, topics: Sequence[str]) -> NodeProcess:
    if os.path.exists(out_dir):
        shutil.rmtree(out_dir)
    return NodeProcess("navgrasp_bag", "recorder_node", {"output": out_dir, "lockstep": True,
                                                         "use_sim_time": True, "topics": list(topics)})


def start_filter(**params) -> NodeProcess:
    return NodeProcess("localization", "particle_filter_node", {"use_sim_time": True, **params})


def start_perception(**params) -> NodeProcess:
    return NodeProcess("perception", "perception_node", {"use_sim_time": True, **params})


def stop_all(*procs: NodeProcess) -> None:
    """Stop the nodes under test (SIGINT) and the recorder (SIGTERM finishes its bag)."""
    for proc in procs:
        proc.stop(STOP_TIMEOUT_S, signal.SIGTERM if proc.name == "recorder_node" else signal.SIGINT)


def play_into(golden: str, node: NodeProcess, participant: str, inputs: Sequence[str],
              outputs: Dict[str, type], expected: int) -> Dict[str, list]:
    """Play the golden bag's ``inputs`` into the node under test (already started as
    ``node``, lockstep participant ``participant``) as fast as it acks, and collect its
    ``outputs`` until the first of them has ``expected`` messages (or 2.5 s after the
    player ends). The node is stopped afterwards."""
    got: Dict[str, list] = {t: [] for t in outputs}
    first = next(iter(outputs))
    try:
        with ros_node("regression_listener") as (listener, executor):
            subs = [listener.create_subscription(msg_type, topic, got[topic].append, QOS)
                    for topic, msg_type in outputs.items()]
            # the player starts once the node acks; its outputs must already reach us
            wait_matched(executor, subscriptions=subs, timeout=30.0, proc=node,
                         what=f"the {participant} node's publishers")
            play = NodeProcess("navgrasp_bag", "ros2_bag_play",
                               args=[golden, "--topics", *inputs, "--lockstep-participants", participant])
            while play.alive():
                executor.spin_once(timeout_sec=0.05)
            if play.stop() != 0:
                raise RuntimeError(f"player exited with {play.proc.returncode}:\n{play.log()[-2000:]}")
            deadline = 50  # x 0.05 s for the last outputs in flight
            while len(got[first]) < expected and deadline:
                executor.spin_once(timeout_sec=0.05)
                deadline -= 1
    finally:
        node.stop(STOP_TIMEOUT_S)
    return got


# ---------------------------------------------------------------------- the cases
@dataclass
class Case:
    """A golden bag: how it is recorded, how its inputs are replayed, what is compared.

    ``golden(bag)`` gives the golden outputs a replay can reproduce; ``counts`` are the
    message counts they must have (a bag that lost messages is no reference), and
    ``nonempty`` topics must have at least one."""
    name: str
    outputs: Dict[str, Tolerance]
    record: Callable[[str], None]
    replay: Callable[[str], Dict[str, list]]
    counts: Dict[str, int]
    nonempty: Tuple[str, ...] = ()
    golden: Optional[Callable[[str], Dict[str, list]]] = None

    def golden_outputs(self, bag: str) -> Dict[str, list]:
        return self.golden(bag) if self.golden else load(bag, self.outputs)

    @property
    def bag(self) -> str:
        return os.path.join(GOLDEN_DIR, self.name)


# -- the sim bridge on a scripted drive: its /cmd_vel go back into a fresh bridge by stamp
SIM_BRIDGE_SEED = 11
SIM_BRIDGE_DURATION = 8.0
SIM_BRIDGE_OUTPUTS = {  # physics is deterministic, so these are tight
    "/ground_truth/odom": Tolerance({"": 1e-9}),
    "/joint_states": Tolerance({"": 1e-9}),
    "/scan": Tolerance({"": 1e-6}),
    "/imu": Tolerance({"": 1e-9}),
}


def record_sim_bridge(out_dir: str) -> None:
    """Scripted drive (straight, turn, arc) with the recorder in lockstep."""
    rec = start_recorder(out_dir, ["/cmd_vel", *SIM_BRIDGE_OUTPUTS, "/clock", "/semantic_map"])
    try:
        with ros_node() as (node, executor), bridge(seed=SIM_BRIDGE_SEED, duration_s=SIM_BRIDGE_DURATION,
                                                   lockstep_participants=[DRIVER, "recorder"]) as proc:
            run_lockstep(node, executor, proc, cmd_vel_driver(node, MIXED))
    finally:
        stop_all(rec)


def replay_sim_bridge(golden: str) -> Dict[str, list]:
    """Feed the golden /cmd_vel into a fresh bridge, instant by instant (by header stamp),
    and collect the bridge's outputs."""
    from geometry_msgs.msg import TwistStamped
    commands: Dict[int, List[bytes]] = {}
    for m in read_messages(golden, ["/cmd_vel"]):
        msg = rclpy.serialization.deserialize_message(m.data, TwistStamped)
        commands.setdefault(ns_of(msg.header.stamp), []).append(m.data)
    assert commands, "golden bag has no /cmd_vel"
    outputs: Dict[str, list] = {t: [] for t in SIM_BRIDGE_OUTPUTS}
    with ros_node() as (node, executor), bridge(seed=SIM_BRIDGE_SEED, duration_s=SIM_BRIDGE_DURATION,
                                               lockstep_participants=[DRIVER]) as proc:
        for topic in SIM_BRIDGE_OUTPUTS:
            node.create_subscription(type_of(golden, topic), topic, outputs[topic].append, QOS)
        pub = node.create_publisher(TwistStamped, "/cmd_vel", QOS)

        def on_instant(stamp_ns: int) -> None:
            for raw in commands.get(stamp_ns, []):
                pub.publish(raw)  # the recorded bytes

        run_lockstep(node, executor, proc, on_instant)
        executor.spin_once(timeout_sec=0.2)
    return outputs


# -- the particle filter on a 20 s drive: sensors and map played into a fresh filter
LOCALIZATION_SEED = 5
LOCALIZATION_DURATION = 20.0
LOCALIZATION_INPUTS = ("/scan", "/joint_states", "/imu", "/semantic_map")
LOCALIZATION_OUTPUTS = {"/localization/pose": Tolerance({"": 1e-3})}  # within 1 mm / 1 mrad of live
LOCALIZATION_DRIVE = [(1.0, 5.0, 0.0, 0.5), (5.0, 10.0, 0.25, 0.3), (10.0, 16.0, 0.3, 0.0),
                      (16.0, 19.0, 0.0, -0.6)]  # turn in place, arc, straight, turn back


def record_localization(out_dir: str) -> None:
    rec = start_recorder(out_dir, [*LOCALIZATION_INPUTS, *LOCALIZATION_OUTPUTS, "/clock", "/ground_truth/odom"])
    pf = start_filter()
    try:
        with ros_node() as (node, executor), bridge(
                seed=LOCALIZATION_SEED, duration_s=LOCALIZATION_DURATION, camera_rate_hz=1.0,
                lockstep_participants=[DRIVER, "recorder", "particle_filter"]) as proc:
            run_lockstep(node, executor, proc, cmd_vel_driver(node, LOCALIZATION_DRIVE))
    finally:
        stop_all(pf, rec)


def replayable_poses(golden: str) -> Dict[str, list]:
    """The golden poses a replay can reproduce: those stamped at or before the last /clock
    the player sends. A sensor message is recorded on arrival, before the /clock of its
    own instant, so the last instant's scan has the previous log time and no replayed
    /clock ever reaches it."""
    last = max(m.log_time_ns for m in read_messages(golden, list(LOCALIZATION_INPUTS)))
    return {t: [m for m in msgs if ns_of(m.header.stamp) <= last]
            for t, msgs in load(golden, LOCALIZATION_OUTPUTS).items()}


def replay_localization(golden: str) -> Dict[str, list]:
    from geometry_msgs.msg import PoseWithCovarianceStamped
    want = len(replayable_poses(golden)["/localization/pose"])
    return play_into(golden, start_filter(), "particle_filter", LOCALIZATION_INPUTS,
                     {"/localization/pose": PoseWithCovarianceStamped}, want)


# -- perception driving towards the table: images, camera_info, description and poses
#    played into a fresh perception node
PERCEPTION_SEED = 9
PERCEPTION_DURATION = 5.0
PERCEPTION_CAMERA_HZ = 2.5  # a few MB of images: the bag stays small
PERCEPTION_BACK_M = 2.0  # the robot starts this far behind the approach pose, facing the table
PERCEPTION_DRIVE = [(0.5, 4.5, 0.3, 0.0)]  # (t0, t1, v, omega): 1.2 m towards the table
PERCEPTION_INPUTS = ("/camera/color/image_raw", "/camera/depth/image_raw", "/camera/color/camera_info",
                     "/robot_description", "/localization/pose")
PERCEPTION_OUTPUTS = {  # the core is deterministic (seeded per frame): a replay is exact
    "/perception/target_pose": Tolerance({"": 1e-9}),
    "/perception/detections": Tolerance({"": 1e-9}),
}


def perception_spawn() -> Tuple[float, float, float]:
    """(x, y, yaw) PERCEPTION_BACK_M behind the world's approach pose, facing the table."""
    from navgrasp_common.core.world_gen import generate_world
    a = generate_world(PERCEPTION_SEED).approach
    return (a.x - PERCEPTION_BACK_M * math.cos(a.yaw), a.y - PERCEPTION_BACK_M * math.sin(a.yaw), a.yaw)


def record_perception(out_dir: str) -> None:
    """The robot drives towards the table (seed PERCEPTION_SEED) with the bridge, the
    particle filter, perception and the recorder in lockstep."""
    x, y, yaw = perception_spawn()
    rec = start_recorder(out_dir, [*PERCEPTION_INPUTS, *PERCEPTION_OUTPUTS, "/clock",
                                   "/ground_truth/target_pose", "/ground_truth/odom"])
    pf = start_filter(initial_pose=[x, y, yaw])
    perception = start_perception()
    try:
        with ros_node() as (node, executor), bridge(
                seed=PERCEPTION_SEED, duration_s=PERCEPTION_DURATION, camera_rate_hz=PERCEPTION_CAMERA_HZ,
                spawn_x=x, spawn_y=y, spawn_yaw=yaw,
                lockstep_participants=[DRIVER, "recorder", "particle_filter", "perception"]) as proc:
            run_lockstep(node, executor, proc, cmd_vel_driver(node, PERCEPTION_DRIVE))
    finally:
        stop_all(perception, pf, rec)


def replay_perception(golden: str) -> Dict[str, list]:
    from geometry_msgs.msg import PoseStamped
    from visualization_msgs.msg import MarkerArray
    want = len(load(golden, ["/perception/detections"])["/perception/detections"])
    return play_into(golden, start_perception(), "perception", PERCEPTION_INPUTS,
                     {"/perception/detections": MarkerArray, "/perception/target_pose": PoseStamped}, want)


# -- the planner driving to the approach pose: poses, scans, map and the goal played into
#    a fresh planner that waits for the player's acks instead of the filter's
PLANNER_SEED = 3
PLANNER_DURATION = 20.0
PLANNER_GOAL_NS = 500_000_000
PLANNER_ARM = [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]  # lift up: the stowed forearm clears the table edge
PLANNER_INPUTS = ("/localization/pose", "/scan", "/semantic_map", "/navigate/goal", "/clock")
PLANNER_OUTPUTS = {  # the planner is deterministic given its inputs: a replay is exact
    "/cmd_vel": Tolerance({"": 0.0}),
    "/navigate/status": Tolerance({"": 0.0}),
    "/planner/path": Tolerance({"": 0.0}),
}


def start_planner(**params) -> NodeProcess:
    return NodeProcess("planner", "planner_node", {"use_sim_time": True, **params})


def record_planner(out_dir: str) -> None:
    """Bridge, particle filter, planner and recorder in lockstep; the driver sends the
    world's approach pose at PLANNER_GOAL_NS."""
    from geometry_msgs.msg import PoseStamped
    from navgrasp_common.core.pose import quaternion_of_yaw
    from navgrasp_common.stamps import time_of
    from navgrasp_common.core.world_gen import generate_world
    goal = generate_world(PLANNER_SEED).approach
    rec = start_recorder(out_dir, [*PLANNER_INPUTS, *PLANNER_OUTPUTS, "/ground_truth/odom"])
    pf, planner = start_filter(), start_planner(goal_sources=[DRIVER])
    try:
        with ros_node() as (node, executor), bridge(
                seed=PLANNER_SEED, duration_s=PLANNER_DURATION, camera_rate_hz=1.0, initial_arm=PLANNER_ARM,
                lockstep_participants=[DRIVER, "recorder", "particle_filter", "planner"],
                lockstep_followers=["particle_filter", DRIVER]) as proc:
            pub = node.create_publisher(PoseStamped, "/navigate/goal", QOS)
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = time_of(PLANNER_GOAL_NS), "map"
            msg.pose.position.x, msg.pose.position.y = goal.x, goal.y
            o = msg.pose.orientation
            o.x, o.y, o.z, o.w = quaternion_of_yaw(goal.yaw)
            sent = []

            def on_instant(stamp_ns: int) -> None:
                if stamp_ns >= PLANNER_GOAL_NS and not sent:
                    sent.append(stamp_ns)
                    pub.publish(msg)

            run_lockstep(node, executor, proc, on_instant)
    finally:
        stop_all(planner, pf, rec)


def _planner_stamped(msgs: Dict[str, list], last_ns: int) -> Dict[str, list]:
    """The outputs of instants 1 ns .. last_ns: what both a live run and a replay (which
    ends with a closing instant after the last) computed. Statuses from the goal on: the
    idle ones before it depend on the first instant (the bridge's first is 12.5 ms, a
    replay's the log time of the latched map, 0)."""
    def stamp(topic, m):
        return json.loads(m.data)["stamp"] if topic == "/navigate/status" else ns_of(m.header.stamp)
    first = {"/navigate/status": PLANNER_GOAL_NS}
    return {t: [m for m in ms if max(1, first.get(t, 1)) <= stamp(t, m) <= last_ns] for t, ms in msgs.items()}


def _last_clock(golden: str) -> int:
    return max(m.log_time_ns for m in read_messages(golden, ["/clock"]))


def golden_planner(golden: str) -> Dict[str, list]:
    return _planner_stamped(load(golden, PLANNER_OUTPUTS), _last_clock(golden))


def replay_planner(golden: str) -> Dict[str, list]:
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Path
    from std_msgs.msg import String
    last = _last_clock(golden)
    want = len(golden_planner(golden)["/cmd_vel"])
    got = play_into(golden, start_planner(pose_source="player", goal_sources=["player"]), "planner",
                    PLANNER_INPUTS, {"/cmd_vel": TwistStamped, "/navigate/status": String,
                                     "/planner/path": Path}, want + 1)
    return _planner_stamped(got, last)


# -- the mission's state machine over its first FSM_CUT_NS of seed FSM_SEED (idle, search,
#    the target found, navigate, approach): the whole graph live, then everything the FSM
#    reads played into a fresh fsm_node that waits for the player's acks instead of its
#    sources'. Its goals, commands, state and knowledge must be the live ones, exactly.
FSM_SEED = 3
FSM_DURATION = 27.0  # s the live graph runs
FSM_CUT_NS = 25_000_000_000  # the golden segment: inputs and outputs stamped up to here
FSM_INPUTS = ("/clock", "/semantic_map", "/localization/pose", "/perception/target_pose",
              "/perception/detections", "/navigate/status", "/arm/status", "/arm/base_goal")
FSM_OUTPUTS = {  # a pure transition function over stamped inputs: a replay is exact
    "/fsm/state": Tolerance({"": 0.0}),
    "/navigate/goal": Tolerance({"": 0.0}),
    "/navigate/cancel": Tolerance({"": 0.0}),
    "/arm/goal": Tolerance({"": 0.0}),
    "/arm/command": Tolerance({"": 0.0}),
    "/fsm/knowledge": Tolerance({"": 0.0}),
}
FSM_EXTRA = ("/ground_truth/odom",)  # kept for viewing (the plot of a run), not replayed


def start_fsm(**params) -> NodeProcess:
    return NodeProcess("fsm", "fsm_node", {"use_sim_time": True, **params})


def stamp_of(msg) -> Optional[int]:
    """The sim time a message refers to (ns): its header's stamp, a marker array's first
    marker's, a JSON text's "stamp"; None when it has none (an empty marker array, the
    semantic map)."""
    if hasattr(msg, "header"):
        return ns_of(msg.header.stamp)
    if hasattr(msg, "markers"):
        return ns_of(msg.markers[0].header.stamp) if msg.markers else None
    if hasattr(msg, "clock"):
        return ns_of(msg.clock)
    if hasattr(msg, "stamp"):
        return ns_of(msg.stamp)
    try:
        doc = json.loads(msg.data)
    except (TypeError, ValueError):  # not text (a Float64, a Bool), or not JSON
        return None
    return int(doc["stamp"]) if isinstance(doc, dict) and "stamp" in doc else None


def golden_by_stamp(raw: str, out_dir: str, topics_kept: Sequence[str], cut_ns: int,
                    paired: Optional[Dict[str, str]] = None) -> None:
    """The golden bag from a live recording: every message of ``topics_kept`` stamped up to
    ``cut_ns``, each logged at the first instant (/clock) at or after its stamp. The
    recorder logs a message when it takes it, a few instants after its stamp at random
    (the recorder acks ahead); the nodes read their inputs by stamp, so in a replay each
    input must be there by the instant of its stamp, as it was for the live node, which
    waited for its sources' acks. ``paired`` {topic: stamped topic}: an unstamped topic the
    bridge publishes in the same instants as a stamped one (/gripper/touch with
    /joint_states, both 50 Hz): its k-th message takes the k-th stamp of the other (DDS
    keeps each writer's order), so that a replay publishes it before the /clock of its
    instant, as the bridge did. Other messages without a stamp (the latched map, empty
    marker arrays) keep their log time, moved to the first instant at the earliest."""
    import bisect
    topics = read_topics(raw)
    clocks = sorted(m.log_time_ns for m in read_messages(raw, ["/clock"]) if m.log_time_ns <= cut_ns)
    assert clocks, f"{raw} has no /clock"
    paired = paired or {}
    pair_stamps = {t: [stamp_of(rclpy.serialization.deserialize_message(m.data, message_class(m.type)))
                       for m in read_messages(raw, [other])] for t, other in paired.items()}
    seen = {t: 0 for t in paired}
    rows = []
    for i, m in enumerate(read_messages(raw, topics_kept)):
        stamp = stamp_of(rclpy.serialization.deserialize_message(m.data, message_class(m.type)))
        if m.topic in paired:
            stamps, k = pair_stamps[m.topic], seen[m.topic]
            assert k < len(stamps), f"{raw}: more {m.topic} than {paired[m.topic]} messages"
            stamp, seen[m.topic] = stamps[k], k + 1
        if stamp is not None and stamp > cut_ns:
            continue
        at = bisect.bisect_left(clocks, m.log_time_ns if stamp is None else stamp)
        if at == len(clocks):
            continue  # after the segment's last instant
        rows.append((clocks[at], i, m))
    from navgrasp_bag.core.bagfile import BagWriter
    if os.path.exists(out_dir):
        shutil.rmtree(out_dir)
    writer = BagWriter(out_dir)
    for info in topics.values():
        writer.add_topic(info.name, info.type, info.qos, info.type_hash)
    for log_ns, _, m in sorted(rows, key=lambda r: r[:2]):
        writer.write(m.topic, m.data, log_ns)
    writer.close()


def record_fsm(out_dir: str) -> None:
    """The mission graph of scripts/run_mission.sh (without the referee) on seed FSM_SEED
    for FSM_DURATION sim-s, in lockstep, the FSM's topics recorded; then the golden bag."""
    raw = out_dir.rstrip("/") + "_raw"
    rec = start_recorder(raw, [*FSM_INPUTS, *FSM_OUTPUTS, *FSM_EXTRA])
    nodes = [start_filter(), start_perception(), start_planner(goal_sources=["fsm"]),
             NodeProcess("arm_control", "arm_control_node", {"use_sim_time": True, "goal_sources": ["fsm"]}),
             start_fsm()]
    try:
        with bridge(seed=FSM_SEED, duration_s=FSM_DURATION,
                    lockstep_participants=["recorder", "particle_filter", "perception", "planner",
                                           "arm_control", "fsm"],
                    lockstep_followers=["recorder", "particle_filter", "perception"]) as proc:
            code = proc.wait(FSM_DURATION * 40 + 120)
            assert code == 0, f"sim bridge exited with {code}:\n{proc.log()[-2000:]}"
    finally:
        stop_all(*reversed(nodes), rec)
    try:
        golden_by_stamp(raw, out_dir, [*FSM_INPUTS, *FSM_OUTPUTS, *FSM_EXTRA], FSM_CUT_NS)
    finally:
        shutil.rmtree(raw, ignore_errors=True)


def _fsm_window(msgs: Dict[str, list], first_ns: int) -> Dict[str, list]:
    """The outputs of the segment's instants: stamped from its first instant (not the
    node's state at start-up, stamp 0, which a replay's listener may miss) to FSM_CUT_NS
    (not the replay's closing instant)."""
    return {t: [m for m in ms if first_ns <= stamp_of(m) <= FSM_CUT_NS] for t, ms in msgs.items()}


def _first_clock(golden: str) -> int:
    return min(m.log_time_ns for m in read_messages(golden, ["/clock"]))


def golden_fsm(golden: str) -> Dict[str, list]:
    return _fsm_window(load(golden, FSM_OUTPUTS), _first_clock(golden))


def replay_fsm(golden: str) -> Dict[str, list]:
    from geometry_msgs.msg import PoseStamped
    from std_msgs.msg import Header, String
    want = len(golden_fsm(golden)["/fsm/state"])
    node = start_fsm(pose_source="player", target_source="player", nav_source="player", arm_source="player")
    got = play_into(golden, node, "fsm", FSM_INPUTS,
                    {"/fsm/state": String, "/navigate/goal": PoseStamped, "/navigate/cancel": Header,
                     "/arm/goal": PoseStamped, "/arm/command": String, "/fsm/knowledge": String}, want)
    return _fsm_window(got, _first_clock(golden))


# -- one grasp: arm_control with the filter (no perception: the goal is the true cylinder
#    centre, sent by the driver), the robot spawned where arm_control's own placement stands
#    it for world ARM_SEED; /joint_states, /gripper/touch, /diagnostics, the poses, the goal,
#    the URDF and the map played into a fresh arm_control that waits for the player's acks.
#    Its trajectories, gripper commands and statuses must be the live ones, exactly.
ARM_SEED = 3
ARM_DURATION = 13.0
ARM_GOAL_NS = 1_000_000_000
ARM_CUT_NS = 12_500_000_000
ARM_INPUTS = ("/clock", "/robot_description", "/semantic_map", "/joint_states", "/gripper/touch", "/diagnostics",
              "/localization/pose", "/arm/goal")
ARM_OUTPUTS = {  # a pure phase machine over stamped inputs: a replay is exact
    "/arm_controller/joint_trajectory": Tolerance({"": 0.0}),
    "/gripper_controller/command": Tolerance({"": 0.0}),
    "/arm/status": Tolerance({"": 0.0}),
}
ARM_CARRY = [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]


def start_arm(**params) -> NodeProcess:
    return NodeProcess("arm_control", "arm_control_node", {"use_sim_time": True, "target_sources": [],
                                                           "publish_base_goal": False, **params})


def arm_spawn():
    """(world spec, the true cylinder centre, the base pose arm_control's placement picks)."""
    from arm_control.core.arm import make_arm
    from sim_bridge.core import robot_model as rm
    from navgrasp_common.core.world_gen import generate_world
    spec = generate_world(ARM_SEED)
    smap = spec.semantic_map()
    truth = [*spec.target_xy, spec.target_z]
    placement = make_arm(rm.build_urdf()).placer.place(truth, smap.table, smap)
    assert placement.ok, placement.reason
    return spec, truth, placement.pose


def record_arm(out_dir: str) -> None:
    """Bridge, particle filter, arm_control and recorder in lockstep; the driver sends the
    true cylinder centre at ARM_GOAL_NS; then the golden bag (log times moved to stamps)."""
    from geometry_msgs.msg import PoseStamped
    from navgrasp_common.stamps import time_of
    _, truth, spawn = arm_spawn()
    raw = out_dir.rstrip("/") + "_raw"
    rec = start_recorder(raw, [*ARM_INPUTS, *ARM_OUTPUTS])
    pf = start_filter(initial_pose=[spawn.x, spawn.y, spawn.yaw])
    arm = start_arm(goal_sources=[DRIVER])
    try:
        with ros_node() as (node, executor), bridge(
                seed=ARM_SEED, duration_s=ARM_DURATION, camera_rate_hz=1.0, initial_arm=ARM_CARRY,
                spawn_x=spawn.x, spawn_y=spawn.y, spawn_yaw=spawn.yaw,
                lockstep_participants=[DRIVER, "recorder", "particle_filter", "arm_control"],
                lockstep_followers=["particle_filter", DRIVER]) as proc:
            pub = node.create_publisher(PoseStamped, "/arm/goal", QOS)
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = time_of(ARM_GOAL_NS), "map"
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in truth)
            msg.pose.orientation.w = 1.0
            sent = []

            def on_instant(stamp_ns: int) -> None:
                if stamp_ns >= ARM_GOAL_NS and not sent:
                    sent.append(stamp_ns)
                    pub.publish(msg)

            run_lockstep(node, executor, proc, on_instant)
    finally:
        stop_all(arm, pf, rec)
    try:
        golden_by_stamp(raw, out_dir, [*ARM_INPUTS, *ARM_OUTPUTS], ARM_CUT_NS,
                        paired={"/gripper/touch": "/joint_states"})
    finally:
        shutil.rmtree(raw, ignore_errors=True)


def _arm_window(msgs: Dict[str, list], first_ns: int) -> Dict[str, list]:
    """The outputs of the segment's instants (the gripper's Float64 has no stamp: all of
    them; the idle statuses before the goal depend on the first instant: left out)."""
    def keep(topic, m):
        stamp = stamp_of(m)
        if stamp is None:
            return True
        return (ARM_GOAL_NS if topic == "/arm/status" else first_ns) <= stamp <= ARM_CUT_NS
    return {t: [m for m in ms if keep(t, m)] for t, ms in msgs.items()}


def golden_arm(golden: str) -> Dict[str, list]:
    return _arm_window(load(golden, ARM_OUTPUTS), _first_clock(golden))


def replay_arm(golden: str) -> Dict[str, list]:
    from std_msgs.msg import Float64, String
    from trajectory_msgs.msg import JointTrajectory
    want = len(golden_arm(golden)["/arm_controller/joint_trajectory"])
    got = play_into(golden, start_arm(pose_sources=["player"], goal_sources=["player"]), "arm_control",
                    ARM_INPUTS, {"/arm_controller/joint_trajectory": JointTrajectory,
                                 "/gripper_controller/command": Float64, "/arm/status": String}, want)
    return _arm_window(got, _first_clock(golden))


CASES: Dict[str, Case] = {c.name: c for c in (
    Case("sim_bridge_drive", SIM_BRIDGE_OUTPUTS, record_sim_bridge, replay_sim_bridge,
         counts={"/ground_truth/odom": int(SIM_BRIDGE_DURATION * 50)}),
    Case("localization_drive", LOCALIZATION_OUTPUTS, record_localization, replay_localization,
         counts={"/localization/pose": int(LOCALIZATION_DURATION * 20) - 1}, golden=replayable_poses),
    Case("perception_view", PERCEPTION_OUTPUTS, record_perception, replay_perception,
         counts={"/perception/detections": int(PERCEPTION_DURATION * PERCEPTION_CAMERA_HZ)},
         nonempty=("/perception/target_pose",)),
    Case("planner_drive", PLANNER_OUTPUTS, record_planner, replay_planner,
         counts={"/cmd_vel": int(round(PLANNER_DURATION / FollowerConfig().control_period))},  # one a period
         nonempty=("/planner/path", "/navigate/status"),
         golden=golden_planner),
    Case("arm_grasp", ARM_OUTPUTS, record_arm, replay_arm,
         counts={}, nonempty=("/arm_controller/joint_trajectory", "/gripper_controller/command", "/arm/status"),
         golden=golden_arm),
    Case("fsm_mission", FSM_OUTPUTS, record_fsm, replay_fsm,
         counts={}, nonempty=("/fsm/state", "/navigate/goal", "/navigate/cancel", "/arm/command"),
         golden=golden_fsm),
)}


def main(argv: Optional[Sequence[str]] = None) -> None:
    parser = argparse.ArgumentParser(description="Regenerate a golden bag on purpose.")
    parser.add_argument("case", choices=sorted(CASES))
    opts = parser.parse_args(argv)
    case = CASES[opts.case]
    case.record(case.bag)
    print(f"golden bag written: {os.path.relpath(case.bag, ROOT)}")


if __name__ == "__main__":
    main()
