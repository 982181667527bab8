"""Regression replay against golden bags (bags/golden/<name>/).

A golden bag holds a run's inputs and the outputs of the node(s) under test. The harness
replays the inputs into a fresh graph, collects the outputs, and compares them with the
golden ones message by message: integers and strings exactly, floats within a stated
tolerance per field, angles wrapped. A mismatch names the topic, the message, the field
and by how much.

Regenerate a golden bag on purpose (and commit it):

    scripts/regen_golden.sh sim_bridge_drive
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import rclpy.serialization
from rclpy.qos import QoSProfile, ReliabilityPolicy

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from drive_scripts import MIXED, cmd_vel_driver  # noqa: E402
from ros_harness import (DRIVER, ROOT, bridge, interrupt, ros_env, ros_node, run_lockstep,  # noqa: E402
                         spin_until)
from sim_bridge.lockstep_participant import ns_of  # noqa: E402
from navgrasp_bag.core.bagfile import read_messages  # noqa: E402
from navgrasp_bag.recorder_node import message_class  # noqa: E402

GOLDEN_DIR = os.path.join(ROOT, "bags", "golden")
RECORDER = os.path.join(ROOT, "ros_ws", "install", "navgrasp_bag", "lib", "navgrasp_bag",
                        "recorder_node")
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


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


# ---------------------------------------------------------------------- the sim bridge case
SIM_BRIDGE_DRIVE = "sim_bridge_drive"
SIM_BRIDGE_SEED = 11
SIM_BRIDGE_DURATION = 8.0
SIM_BRIDGE_INPUTS = ("/cmd_vel",)
# outputs compared, with tolerances: physics is deterministic, so these are tight
SIM_BRIDGE_OUTPUTS = {
    "/ground_truth/odom": Tolerance({"": 1e-9}),
    "/joint_states": Tolerance({"": 1e-9}),
    "/scan": Tolerance({"": 1e-6}),
    "/imu": Tolerance({"": 1e-9}),
}
SIM_BRIDGE_TOPICS = SIM_BRIDGE_INPUTS + tuple(SIM_BRIDGE_OUTPUTS) + ("/clock", "/semantic_map")


def record_sim_bridge_golden(out_dir: str) -> None:
    """Scripted drive (straight, turn, arc) with the recorder in lockstep."""
    if os.path.exists(out_dir):
        shutil.rmtree(out_dir)
    rec = subprocess.Popen([RECORDER, "--ros-args", "-p", f"output:={out_dir}", "-p", "lockstep:=true",
                            "-p", "use_sim_time:=true",
                            "-p", "topics:=[" + ",".join(SIM_BRIDGE_TOPICS) + "]"], env=ros_env())
    try:
        with ros_node() as (node, executor), bridge(seed=SIM_BRIDGE_SEED, duration_s=SIM_BRIDGE_DURATION,
                                                   lockstep_participants=[DRIVER, "recorder"]) as proc:
            run_lockstep(node, executor, proc, cmd_vel_driver(node, MIXED))
    finally:
        rec.send_signal(signal.SIGTERM)
        rec.wait(30)


def replay_sim_bridge(golden: str) -> Dict[str, list]:
    """Feed the golden /cmd_vel into a fresh bridge, instant by instant (by header stamp),
    and collect the bridge's outputs."""
    from geometry_msgs.msg import TwistStamped
    commands: Dict[int, List[bytes]] = {}
    for m in read_messages(golden, list(SIM_BRIDGE_INPUTS)):
        msg = rclpy.serialization.deserialize_message(m.data, TwistStamped)
        commands.setdefault(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, []).append(m.data)
    outputs: Dict[str, list] = {t: [] for t in SIM_BRIDGE_OUTPUTS}
    with ros_node() as (node, executor), bridge(seed=SIM_BRIDGE_SEED, duration_s=SIM_BRIDGE_DURATION,
                                               lockstep_participants=[DRIVER]) as proc:
        for topic in SIM_BRIDGE_OUTPUTS:
            node.create_subscription(message_class(_type_of(golden, topic)), topic,
                                     outputs[topic].append, QOS)
        pub = node.create_publisher(TwistStamped, "/cmd_vel", QOS)

        def on_instant(stamp_ns: int) -> None:
            for raw in commands.get(stamp_ns, []):
                pub.publish(raw)  # the recorded bytes

        run_lockstep(node, executor, proc, on_instant)
        executor.spin_once(timeout_sec=0.2)
    return outputs


def _type_of(bag: str, topic: str) -> str:
    from navgrasp_bag.core.bagfile import read_topics
    return read_topics(bag)[topic].type


# ---------------------------------------------------------------------- the localization case
LOCALIZATION_DRIVE = "localization_drive"
LOCALIZATION_SEED = 5
LOCALIZATION_DURATION = 20.0
LOCALIZATION_INPUTS = ("/scan", "/joint_states", "/imu", "/semantic_map")
LOCALIZATION_OUTPUTS = {  # floats within 1 mm / 1 mrad of the golden run (the bound)
    "/localization/pose": Tolerance({"": 1e-3}),
}
LOCALIZATION_TOPICS = LOCALIZATION_INPUTS + tuple(LOCALIZATION_OUTPUTS) + ("/clock", "/ground_truth/odom")
PF_EXE = os.path.join(ROOT, "ros_ws", "install", "localization", "lib", "localization",
                      "particle_filter_node")
PLAYER = os.path.join(ROOT, "ros_ws", "install", "navgrasp_bag", "lib", "navgrasp_bag", "ros2_bag_play")


def _start_filter() -> subprocess.Popen:
    return subprocess.Popen([PF_EXE, "--ros-args", "-p", "use_sim_time:=true"], env=ros_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def record_localization_golden(out_dir: str) -> None:
    """The particle filter on a scripted drive (a turn in place, an arc, a straight run)
    with the bridge, the filter and the recorder in lockstep."""
    if os.path.exists(out_dir):
        shutil.rmtree(out_dir)
    rec = subprocess.Popen([RECORDER, "--ros-args", "-p", f"output:={out_dir}", "-p", "lockstep:=true",
                            "-p", "use_sim_time:=true",
                            "-p", "topics:=[" + ",".join(LOCALIZATION_TOPICS) + "]"], env=ros_env())
    pf = _start_filter()
    drive = [(1.0, 5.0, 0.0, 0.5), (5.0, 10.0, 0.25, 0.3), (10.0, 16.0, 0.3, 0.0), (16.0, 19.0, 0.0, -0.6)]
    try:
        with ros_node() as (node, executor), bridge(
                seed=LOCALIZATION_SEED, duration_s=LOCALIZATION_DURATION, camera_rate_hz=1.0,
                lockstep_participants=[DRIVER, "recorder", "particle_filter"]) as proc:
            run_lockstep(node, executor, proc, cmd_vel_driver(node, drive))
    finally:
        interrupt(pf, 20.0)
        rec.send_signal(signal.SIGTERM)
        rec.wait(30)


def replayable(golden: str, outputs: Dict[str, list]) -> Dict[str, list]:
    """The golden outputs a replay can reproduce: those stamped at or before the last
    /clock the player sends. A sensor message is recorded on arrival, before the /clock
    of its own instant, so the last instant's scan has the previous log time and no
    replayed /clock ever reaches it."""
    last = max(m.log_time_ns for m in read_messages(golden, list(LOCALIZATION_INPUTS)))
    return {t: [m for m in msgs if ns_of(m.header.stamp) <= last]
            for t, msgs in outputs.items()}


def play_into(golden: str, node_proc: subprocess.Popen, participant: str, inputs: Sequence[str],
              outputs: Dict[str, type], expected: int) -> Dict[str, list]:
    """Play the golden bag's ``inputs`` into the node under test (already started as
    ``node_proc``, lockstep participant ``participant``) as fast as it acks, and collect
    its ``outputs`` until the first of them has ``expected`` messages (or 2.5 s after
    the player ends). The node is stopped afterwards."""
    got: Dict[str, list] = {t: [] for t in outputs}
    first = next(iter(outputs))
    try:
        with ros_node("regression_listener") as (node, executor):
            subs = [node.create_subscription(msg_type, topic, got[topic].append, QOS)
                    for topic, msg_type in outputs.items()]
            # the player starts once the node acks; its outputs must already reach us
            spin_until(executor, lambda: all(s.get_publisher_count() for s in subs), 30.0,
                       what=f"the {participant} node's publishers")
            play = subprocess.Popen([PLAYER, golden, "--topics", *inputs,
                                     "--lockstep-participants", participant], env=ros_env(),
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            while play.poll() is None:
                executor.spin_once(timeout_sec=0.05)
            log = play.stdout.read()
            if play.returncode != 0:
                raise RuntimeError(f"player exited with {play.returncode}:\n{log[-2000:]}")
            deadline = 50  # x 0.05 s for the last outputs in flight
            while len(got[first]) < expected and deadline:
                executor.spin_once(timeout_sec=0.05)
                deadline -= 1
    finally:
        interrupt(node_proc, 20.0)
    return got


def replay_localization(golden: str) -> Dict[str, list]:
    """Play the golden sensor inputs into a fresh particle filter and collect its poses."""
    from geometry_msgs.msg import PoseWithCovarianceStamped
    want = len(replayable(golden, load(golden, list(LOCALIZATION_OUTPUTS)))["/localization/pose"])
    return play_into(golden, _start_filter(), "particle_filter", LOCALIZATION_INPUTS,
                     {"/localization/pose": PoseWithCovarianceStamped}, want)


# ---------------------------------------------------------------------- the perception case
PERCEPTION_VIEW = "perception_view"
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
PERCEPTION_TOPICS = PERCEPTION_INPUTS + tuple(PERCEPTION_OUTPUTS) + (
    "/clock", "/ground_truth/target_pose", "/ground_truth/odom")
PERCEPTION_EXE = os.path.join(ROOT, "ros_ws", "install", "perception", "lib", "perception",
                              "perception_node")


def perception_spawn() -> Tuple[float, float, float]:
    """(x, y, yaw) PERCEPTION_BACK_M behind the world's approach pose, facing the table."""
    from sim_bridge.core.world_gen import generate_world
    a = generate_world(PERCEPTION_SEED).approach
    return (a.x - PERCEPTION_BACK_M * math.cos(a.yaw), a.y - PERCEPTION_BACK_M * math.sin(a.yaw), a.yaw)


def _start_perception(**params) -> subprocess.Popen:
    args = [PERCEPTION_EXE, "--ros-args", "-p", "use_sim_time:=true"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return subprocess.Popen(args, env=ros_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def record_perception_golden(out_dir: str) -> None:
    """The robot drives towards the table (seed PERCEPTION_SEED) with the bridge, the
    particle filter, perception and the recorder in lockstep."""
    if os.path.exists(out_dir):
        shutil.rmtree(out_dir)
    x, y, yaw = perception_spawn()
    rec = subprocess.Popen([RECORDER, "--ros-args", "-p", f"output:={out_dir}", "-p", "lockstep:=true",
                            "-p", "use_sim_time:=true",
                            "-p", "topics:=[" + ",".join(PERCEPTION_TOPICS) + "]"], env=ros_env())
    pf = subprocess.Popen([PF_EXE, "--ros-args", "-p", "use_sim_time:=true",
                           "-p", f"initial_pose:=[{x!r},{y!r},{yaw!r}]"], env=ros_env(),
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    perception = _start_perception()
    try:
        with ros_node() as (node, executor), bridge(
                seed=PERCEPTION_SEED, duration_s=PERCEPTION_DURATION, camera_rate_hz=PERCEPTION_CAMERA_HZ,
                spawn_x=x, spawn_y=y, spawn_yaw=yaw,
                lockstep_participants=[DRIVER, "recorder", "particle_filter", "perception"]) as proc:
            run_lockstep(node, executor, proc, cmd_vel_driver(node, PERCEPTION_DRIVE))
    finally:
        interrupt(perception, 20.0)
        interrupt(pf, 20.0)
        rec.send_signal(signal.SIGTERM)
        rec.wait(30)


def replay_perception(golden: str) -> Dict[str, list]:
    """Play the golden camera, pose and robot description into a fresh perception node
    and collect its outputs."""
    from geometry_msgs.msg import PoseStamped
    from visualization_msgs.msg import MarkerArray
    want = len(load(golden, ["/perception/detections"])["/perception/detections"])
    return play_into(golden, _start_perception(), "perception", PERCEPTION_INPUTS,
                     {"/perception/detections": MarkerArray, "/perception/target_pose": PoseStamped}, want)


CASES = {SIM_BRIDGE_DRIVE: record_sim_bridge_golden, LOCALIZATION_DRIVE: record_localization_golden,
         PERCEPTION_VIEW: record_perception_golden}


def main(argv: Optional[Sequence[str]] = None) -> None:
    parser = argparse.ArgumentParser(description="Regenerate a golden bag on purpose.")
    parser.add_argument("case", choices=sorted(CASES))
    opts = parser.parse_args(argv)
    out = os.path.join(GOLDEN_DIR, opts.case)
    CASES[opts.case](out)
    print(f"golden bag written: {os.path.relpath(out, ROOT)}")


if __name__ == "__main__":
    main()
