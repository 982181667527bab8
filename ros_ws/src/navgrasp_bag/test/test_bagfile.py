"""Pure tests of the bag core: definitions, QoS text, writing, reading, recovering."""
import os
from pathlib import Path

import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from navgrasp_bag.core import bagfile as bf
from navgrasp_bag.core.msgdefs import SEPARATOR, dependencies, full_definition, prefix_finder

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FIND = prefix_finder()
IMU_HASH = TYPESTORE.hash_rihs01("sensor_msgs/msg/Imu")  # rosbags checks it against the schema


def _imu(i):
    Imu = TYPESTORE.types["sensor_msgs/msg/Imu"]
    Header = TYPESTORE.types["std_msgs/msg/Header"]
    Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
    Vec = TYPESTORE.types["geometry_msgs/msg/Vector3"]
    Quat = TYPESTORE.types["geometry_msgs/msg/Quaternion"]
    import numpy as np
    z9 = np.zeros(9)
    return Imu(Header(Time(i, 0), f"seq{i}"), Quat(0.0, 0.0, 0.0, 1.0), z9, Vec(float(i), 0.0, 0.0), z9,
               Vec(0.0, 0.0, 9.81), z9)


def test_definition_is_concatenated_with_each_dependency_once():
    text = full_definition("nav_msgs/msg/Odometry", FIND)
    assert text.startswith(FIND("nav_msgs", "Odometry").rstrip("\n"))
    blocks = text.split(SEPARATOR + "\n")
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert len(names) == len(set(names))
    for dep in ("std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/PoseWithCovariance",
                "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
                "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist", "geometry_msgs/Vector3"):
        assert f"MSG: {dep}" in names
    assert dependencies("uint8 FOO=1\nstring<=5 name\nHeader header\nPoint[] pts  # c\n", "geometry_msgs") == \
        ["std_msgs/Header", "geometry_msgs/Point"]


def test_qos_text_round_trip():
    profiles = [bf.QosProfile(depth=5, reliability="best_effort"), bf.QosProfile(durability="transient_local")]
    assert bf.parse_qos(bf.dump_qos(profiles)) == profiles
    assert bf.parse_qos("") == [] and bf.dump_qos([]) == ""
    old = "- history: 1\n  depth: 7\n  reliability: 2\n  durability: 1\n  liveliness: 1\n"
    assert bf.parse_qos(old) == [bf.QosProfile(depth=7, reliability="best_effort", durability="transient_local")]


def _write_bag(path, n=50, chunk_size=bf.DEFAULT_CHUNK_SIZE):
    w = bf.BagWriter(str(path), chunk_size=chunk_size, definition=lambda t: full_definition(t, FIND))
    w.add_topic("/imu", "sensor_msgs/msg/Imu", [bf.QosProfile()], IMU_HASH)
    for i in range(n):
        w.write("/imu", bytes(TYPESTORE.serialize_cdr(_imu(i), "sensor_msgs/msg/Imu")), 1000 + i * 10)
    return w


def test_written_bag_opens_with_rosbags_and_mcap(tmp_path):
    bag = tmp_path / "run_1"
    w = _write_bag(bag)
    with pytest.raises(ValueError):
        w.write("/imu", b"", 5)  # log_time going back
    w.close()
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["run_1_0.mcap"] and meta["message_count"] == 50
    tm = meta["topics_with_message_count"][0]
    assert tm["topic_metadata"]["type_description_hash"] == IMU_HASH and tm["message_count"] == 50
    for target in (bag, bag / "run_1_0.mcap"):  # directory mode and the file alone
        with AnyReader([Path(target)], default_typestore=TYPESTORE) as r:
            got = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages()]
        assert [m.header.frame_id for m in got] == [f"seq{i}" for i in range(50)]
        assert got[7].linear_acceleration.z == 9.81
    topics = bf.read_topics(str(bag))
    assert topics["/imu"].count == 50 and topics["/imu"].qos == [bf.QosProfile()]
    assert [m.log_time_ns for m in bf.read_messages(str(bag))] == [1000 + i * 10 for i in range(50)]


def test_unfinished_file_is_recovered_up_to_the_last_chunk(tmp_path):
    w = _write_bag(tmp_path / "crash", n=400, chunk_size=4096)
    w._fh.flush()  # as a killed process leaves it: whole chunks written, no summary
    size = os.path.getsize(w.path)
    assert size > 4096  # chunks reached the disk, no summary
    with pytest.raises(Exception):
        bf.read_topics(w.path)
    count, topics = bf.recover(w.path, str(tmp_path / "fixed"))
    assert topics == 1 and 300 < count < 400
    seqs = [int(TYPESTORE.deserialize_cdr(m.data, "sensor_msgs/msg/Imu").header.frame_id[3:])
            for m in bf.read_messages(str(tmp_path / "fixed"))]
    assert seqs == list(range(count))  # a gap-free prefix, in order
