"""Recorder and player against live publishers in separate processes.

- nothing lost: known sequences on several topics (an image stream included) at the
  default sensor rates all arrive in the file, in order, and readers this project did not
  write (rosbags, mcap + mcap-ros2-support) agree with what was published;
- SIGTERM and SIGINT finish a valid file; after SIGKILL, ``ros2_bag_recover`` gets back a
  gap-free prefix;
- the player republishes the recorded bytes, with /clock from log_time, remapped on request.
"""
import signal
import subprocess
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, Imu, LaserScan

from navgrasp_common.launch import executable, ros_env, scratch_path
from navgrasp_eval.harness import DRIVER, ros_node, spin_for, spin_until, wait_matched
from navgrasp_common.lockstep import LockstepParticipant
from navgrasp_common.stamps import time_of

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
STREAMS = {"/test/image": (Image, 10.0), "/test/imu": (Imu, 100.0), "/test/scan": (LaserScan, 20.0)}
SECONDS = 3.0
EXCLUDE = "^/(rosout|parameter_events)$"


def start(exe, *args):
    log = open(scratch_path(f"{exe}_", ".log"), "w")  # removed with the scratch directory
    proc = subprocess.Popen([executable("navgrasp_bag", exe), *args], env=ros_env(), stdout=log,
                            stderr=subprocess.STDOUT)
    proc.log_path = log.name
    return proc


def stop(proc, sig=signal.SIGINT, timeout=20):
    proc.send_signal(sig)
    rc = proc.wait(timeout)
    return rc, open(proc.log_path).read()


def frames_by_topic(path) -> dict:
    """Each topic's header frame_ids (the sequence numbers _make writes), in log-time order,
    as rosbags reads the bag or .mcap file at ``path``."""
    frames = {}
    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for c, _, raw in r.messages():
            frames.setdefault(c.topic, []).append(int(r.deserialize(raw, c.msgtype).header.frame_id))
    return frames


def _make(msg_type, i):
    m = msg_type()
    m.header.frame_id = str(i)
    m.header.stamp.sec = i
    if msg_type is Image:
        m.height, m.width, m.encoding, m.step = 240, 320, "rgb8", 960
        m.data = bytes([i % 251]) * (240 * 960)
    elif msg_type is LaserScan:
        m.ranges = [float(i)] * 36
    else:
        m.linear_acceleration.z = float(i)
    return m


def publish_streams(node, executor, pubs, seconds):
    """Publish each stream at its rate for ``seconds`` of wall time; returns counts."""
    counts = {t: 0 for t in pubs}
    start_t = time.monotonic()
    while time.monotonic() - start_t < seconds:
        now = time.monotonic() - start_t
        for topic, (msg_type, rate) in STREAMS.items():
            while counts[topic] <= now * rate:
                pubs[topic].publish(_make(msg_type, counts[topic]))
                counts[topic] += 1
        executor.spin_once(timeout_sec=0.002)
    return counts


def publish_numbered(executor, pub, n: int, settle_s: float) -> None:
    """Once the recorder subscribes to ``pub``: Imu messages numbered 0 .. n-1 on it, then
    ``settle_s`` wall seconds for them to arrive."""
    wait_matched(executor, [pub], what=f"the recorder to subscribe to {pub.topic_name}")
    for i in range(n):
        pub.publish(_make(Imu, i))
    spin_for(executor, settle_s)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    bag = tmp_path_factory.mktemp("rec") / "streams"
    with ros_node("test_publisher") as (node, executor):
        pubs = {t: node.create_publisher(mt, t, QOS) for t, (mt, _) in STREAMS.items()}
        rec = start("ros2_bag_record", "-a", "-o", str(bag), "-x", EXCLUDE)
        wait_matched(executor, pubs.values(), what="the recorder to subscribe")
        counts = publish_streams(node, executor, pubs, SECONDS)
        late = node.create_publisher(Imu, "/test/late", QOS)  # a topic that appears later
        publish_numbered(executor, late, 5, 1.0)
        rc, log = stop(rec, signal.SIGTERM)
    assert rc == 0, log
    counts["/test/late"] = 5
    return bag, counts


def test_nothing_lost_and_readers_agree(recorded):
    bag, counts = recorded
    assert counts["/test/imu"] >= 0.9 * SECONDS * 100
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for target in (bag, bag / "streams_0.mcap"):
        with AnyReader([Path(target)], default_typestore=typestore) as r:
            assert {c.topic for c in r.connections} == set(counts)  # exclusion worked
            seen = {t: [] for t in counts}
            last = -1
            for c, t_ns, raw in r.messages():
                assert t_ns >= last
                last = t_ns
                m = r.deserialize(raw, c.msgtype)
                seen[c.topic].append(m)
        for topic, n in counts.items():
            assert [int(m.header.frame_id) for m in seen[topic]] == list(range(n)), topic
        img = seen["/test/image"][7]
        assert (img.width, img.height, len(img.data), int(img.data[100])) == (320, 240, 240 * 960, 7)
        assert seen["/test/scan"][3].ranges[0] == 3.0
    with open(bag / "streams_0.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        decoded = {}
        for schema, channel, message, msg in reader.iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert "offered_qos_profiles" in channel.metadata and channel.metadata["topic_type_hash"].startswith("RIHS01_")
            decoded.setdefault(channel.topic, []).append(int(msg.header.frame_id))
        summary = reader.get_summary()
        assert summary.chunk_indexes and summary.statistics.message_count == sum(counts.values())
        assert "rosbag2" in {m.name for m in reader.iter_metadata()}
    assert {t: len(v) for t, v in decoded.items()} == counts
    # metadata.yaml (what `ros2 bag play <dir>` reads) agrees with the channels
    import yaml
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["relative_file_paths"] == ["streams_0.mcap"]
    by_topic = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert {t: v["message_count"] for t, v in by_topic.items()} == counts
    for ch in summary.channels.values():
        tm = by_topic[ch.topic]["topic_metadata"]
        assert tm["type"] == summary.schemas[ch.schema_id].name
        assert tm["type_description_hash"] == ch.metadata["topic_type_hash"]
        assert yaml.safe_load(ch.metadata["offered_qos_profiles"]) == tm["offered_qos_profiles"]


def test_sigkill_leaves_a_recoverable_prefix(tmp_path):
    bag = tmp_path / "killed"
    with ros_node("test_publisher") as (node, executor):
        pubs = {t: node.create_publisher(mt, t, QOS) for t, (mt, _) in STREAMS.items()}
        rec = start("recorder_node", "--ros-args", "-p", f"output:={bag}", "-p", "chunk_size:=65536",
                    "-p", f"exclude_regex:={EXCLUDE}")
        wait_matched(executor, pubs.values(), what="the recorder to subscribe")
        counts = publish_streams(node, executor, pubs, 2.0)
        spin_for(executor, 0.5)
        rec.kill()
        rec.wait(10)
    fixed = tmp_path / "fixed"
    out = subprocess.run([executable("navgrasp_bag", "ros2_bag_recover"), str(bag / "killed_0.mcap"),
                          "-o", str(fixed)], env=ros_env(), capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    got = frames_by_topic(fixed)
    for topic, seq in got.items():
        assert seq == list(range(len(seq))), f"{topic}: recovered messages have gaps"
    assert sum(map(len, got.values())) > 0.5 * sum(counts.values()), (got.keys(), counts)


def test_player_republishes_bytes_with_clock_and_remap(recorded):
    bag, counts = recorded
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([bag], default_typestore=typestore) as r:
        conns = [c for c in r.connections if c.topic == "/test/imu"]
        expected = [(t, bytes(raw)) for _, t, raw in r.messages(connections=conns)]
    with ros_node(DRIVER) as (node, executor):
        got, clocks = [], []
        node.create_subscription(Imu, "/replayed/imu", lambda raw: got.append(bytes(raw)), QOS, raw=True)
        node.create_subscription(Clock, "/clock", lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec), QOS)
        LockstepParticipant(node)
        play = start("ros2_bag_play", str(bag), "--topics", "/test/imu", "--remap", "/test/imu:=/replayed/imu",
                     "--lockstep-participants", DRIVER)
        spin_until(executor, lambda: play.poll() is not None, 120, what="the player to finish")
        executor.spin_once(timeout_sec=0.2)
        assert play.returncode == 0, open(play.log_path).read()
    assert got == [raw for _, raw in expected]
    # one instant per distinct log_time, then the closing instant 1 ns after the last
    assert clocks == [t for t, _ in expected] + [expected[-1][0] + 1]


def test_sigint_finishes_a_valid_bag(tmp_path):
    bag = tmp_path / "interrupted"
    with ros_node("test_publisher") as (node, executor):
        pub = node.create_publisher(Imu, "/test/imu", QOS)
        rec = start("ros2_bag_record", "/test/imu", "-o", str(bag))
        publish_numbered(executor, pub, 20, 0.5)
        rc, log = stop(rec, signal.SIGINT)
    assert rc == 0, log
    assert frames_by_topic(bag) == {"/test/imu": list(range(20))}


@pytest.mark.parametrize("exclude", ["", "^/clock$"], ids=["all", "without_clock"])
def test_recorder_in_lockstep_keeps_every_sim_message(tmp_path, exclude):
    """The recorder acks ahead of the clock: the bridge must still never outrun it. Its
    acks are paced by the /clock it records or, with /clock excluded, by a subscription
    of its own."""
    from navgrasp_eval.harness import bridge
    out = tmp_path / "sim"
    rec = start("ros2_bag_record", "-a", "-o", str(out), "--lockstep", "--use-sim-time",
                *(["-x", exclude] if exclude else []))
    duration = 3.0
    with bridge(seed=5, duration_s=duration, lockstep_participants=["recorder"]) as proc:
        proc.wait(120)
        assert proc.proc.returncode == 0, proc.log()[-2000:]
    rc, log = stop(rec, signal.SIGTERM)
    assert rc == 0, log
    from navgrasp_bag.core.bagfile import read_messages, read_topics
    counts = {t.name: t.count for t in read_topics(str(out)).values()}
    want = {"/clock": 100, "/imu": 100, "/joint_states": 50, "/scan": 20, "/camera/color/image_raw": 10,
            "/camera/depth/image_raw": 10, "/ground_truth/odom": 50}
    if exclude:
        assert "/clock" not in counts
        want.pop("/clock")
    assert {t: counts.get(t) for t in want} == {t: int(r * duration) for t, r in want.items()}
    if exclude:
        return
    clocks = [m.log_time_ns for m in read_messages(str(out), ["/clock"])]
    from sim_bridge.core.lockstep import control_instant_step
    instants = [control_instant_step(k, 240, 100) * 1_000_000_000 // 240 for k in range(1, len(clocks) + 1)]
    # log_time is sim time (the latest /clock the recorder had taken): each /clock message is
    # logged at its own stamp or, when it is taken first, at the instant before
    assert clocks == sorted(clocks)
    assert all(prev <= t <= now for t, now, prev in zip(clocks, instants, [0] + instants))


def test_lockstep_without_lead_is_refused(tmp_path):
    """An acking-ahead recorder needs a positive lead: 0 is a clear error, not a hang."""
    rec = start("recorder_node", "--ros-args", "-p", f"output:={tmp_path / 'no_lead'}",
                "-p", "lockstep:=true", "-p", "lockstep_lead_s:=0.0")
    rc = rec.wait(30)
    log = open(rec.log_path).read()
    assert rc != 0 and "lockstep_lead_s must be > 0 (got 0.0)" in log, log
    assert not (tmp_path / "no_lead").exists()  # refused before any file is made


def test_a_participants_own_ack_topic_is_not_recorded(tmp_path):
    """``-a`` records /lockstep/ack, not the copies on a participant's own ack topic."""
    from navgrasp_bag.core.bagfile import read_topics
    from navgrasp_common.lockstep import ACK_TOPIC, ack_topic_of
    bag = tmp_path / "acks"
    with ros_node(DRIVER) as (node, executor):
        clock = node.create_publisher(Clock, "/clock", QOS)
        LockstepParticipant(node)
        rec = start("ros2_bag_record", "-a", "-o", str(bag))
        spin_until(executor, lambda: clock.get_subscription_count() > 0
                   and node.count_subscribers(ACK_TOPIC) > 0, 60, what="the recorder to subscribe")
        spin_for(executor, 1.0)  # its discovery period: every topic subscribed
        for k in range(1, 21):
            clock.publish(Clock(clock=time_of(k * 10_000_000)))
            spin_for(executor, 0.02)
        spin_for(executor, 0.5)
        rc, log = stop(rec, signal.SIGINT)
    assert rc == 0, log
    counts = {t.name: t.count for t in read_topics(str(bag)).values()}
    assert counts.get(ACK_TOPIC) == 20 and ack_topic_of(DRIVER) not in counts, counts
