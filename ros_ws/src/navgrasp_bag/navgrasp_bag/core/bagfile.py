"""Writing and reading rosbag2-layout MCAP bags (pure: no ROS imports).

A bag is a directory ``<name>/`` with ``<name>_0.mcap`` and ``metadata.yaml`` (rosbag2
version 9), written the way ROS 2 Jazzy's rosbag2_storage_mcap writes them:

- MCAP profile ``ros2``; one schema per type (encoding ``ros2msg``, the full concatenated
  definition); channels with message encoding ``cdr`` and metadata
  ``offered_qos_profiles`` (YAML) and ``topic_type_hash``; each schema and channel written
  just before its first message;
- zstd chunks with chunk and message indexes and statistics;
- a metadata record ``rosbag2`` with ``serialized_metadata`` (the metadata.yaml body).

Chunks are flushed to disk as they fill, so after a crash (SIGKILL) everything up to the
last full chunk is still in the file: :func:`recover` rewrites such a file complete.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Callable, Dict, Iterator, List, Optional, Sequence, Tuple

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, IndexType, Writer
from navgrasp_common.core.text_input import guarded_parse

from .msgdefs import full_definition

ROSBAG2_VERSION = 9
DEFAULT_CHUNK_SIZE = 1024 * 1024  # bytes of uncompressed messages per chunk
_DURATION_INFINITE = {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE, as Jazzy writes it


@dataclass(frozen=True)
class QosProfile:
    """A publisher's offered QoS, as rosbag2 records it (names in lower case)."""
    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    liveliness: str = "automatic"

    def as_dict(self) -> dict:
        return {"history": self.history, "depth": self.depth, "reliability": self.reliability,
                "durability": self.durability, "deadline": dict(_DURATION_INFINITE),
                "lifespan": dict(_DURATION_INFINITE), "liveliness": self.liveliness,
                "liveliness_lease_duration": dict(_DURATION_INFINITE),
                "avoid_ros_namespace_conventions": False}


def dump_qos(profiles: Sequence[QosProfile]) -> str:
    """offered_qos_profiles as the YAML text stored in the channel metadata."""
    return yaml.safe_dump([p.as_dict() for p in profiles], default_flow_style=False,
                          sort_keys=False).strip() if profiles else ""


def parse_qos(text: str) -> List[QosProfile]:
    """Inverse of :func:`dump_qos`; accepts rosbag2's older integer enums too."""
    if not text:
        return []
    return guarded_parse(text, "offered_qos_profiles", lambda t: _qos_of(yaml.safe_load(t)), error=ValueError)


def _qos_of(doc) -> List[QosProfile]:
    names = {"history": {1: "keep_last", 2: "keep_all"},
             "reliability": {1: "reliable", 2: "best_effort"},
             "durability": {1: "transient_local", 2: "volatile"},
             "liveliness": {1: "automatic", 3: "manual_by_topic"}}
    out = []
    for d in doc or []:
        kw = {}
        for key, table in names.items():
            v = d.get(key, QosProfile.__dataclass_fields__[key].default)
            kw[key] = table.get(v, "system_default") if isinstance(v, int) else str(v)
        out.append(QosProfile(depth=int(d.get("depth", 10)), **kw))
    return out


@dataclass
class TopicInfo:
    name: str
    type: str  # e.g. sensor_msgs/msg/Image
    qos: List[QosProfile] = field(default_factory=list)
    type_hash: str = ""
    count: int = 0
    channel_id: int = -1


class BagWriter:
    """Streams messages into ``<directory>/<name>_0.mcap``; :meth:`close` adds metadata.yaml."""

    def __init__(self, directory: str, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 definition: Callable[[str], str] = full_definition) -> None:
        self.directory = directory
        self.file_name = f"{os.path.basename(os.path.normpath(directory))}_0.mcap"
        self.path = os.path.join(directory, self.file_name)
        for name in (self.file_name, "metadata.yaml"):  # other files (logs) may sit beside
            if os.path.exists(os.path.join(directory, name)):
                raise FileExistsError(f"{directory} already holds a bag ({name})")
        os.makedirs(directory, exist_ok=True)
        self._fh = open(self.path, "wb")
        self._writer = Writer(self._fh, chunk_size=chunk_size, compression=CompressionType.ZSTD,
                              index_types=IndexType.ALL, use_chunking=True,
                              use_statistics=True, enable_crcs=True)
        self._writer.start(profile="ros2", library="navgrasp_bag")
        self._definition = definition
        self._schemas: Dict[str, int] = {}
        self.topics: Dict[str, TopicInfo] = {}
        self._sequence: Dict[str, int] = {}
        self.first_ns: Optional[int] = None
        self.last_ns: Optional[int] = None
        self.closed = False

    def add_topic(self, name: str, type_name: str, qos: Sequence[QosProfile] = (),
                  type_hash: str = "") -> None:
        """Declare a topic; its schema and channel are written with its first message."""
        if name not in self.topics:
            self.topics[name] = TopicInfo(name, type_name, list(qos), type_hash)

    def _channel(self, info: TopicInfo) -> int:
        if info.type not in self._schemas:
            self._schemas[info.type] = self._writer.register_schema(
                info.type, "ros2msg", self._definition(info.type).encode())
        info.channel_id = self._writer.register_channel(
            info.name, "cdr", self._schemas[info.type],
            metadata={"offered_qos_profiles": dump_qos(info.qos), "topic_type_hash": info.type_hash})
        return info.channel_id

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: Optional[int] = None) -> None:
        """Append one serialized (CDR) message; log times must not decrease."""
        info = self.topics[topic]
        if self.last_ns is not None and log_time_ns < self.last_ns:
            raise ValueError(f"log_time {log_time_ns} before previous {self.last_ns}")
        cid = info.channel_id if info.channel_id >= 0 else self._channel(info)
        seq = self._sequence.get(topic, 0)
        self._sequence[topic] = seq + 1
        self._writer.add_message(cid, log_time=log_time_ns, data=data,
                                 publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
                                 sequence=seq)
        info.count += 1
        self.first_ns = log_time_ns if self.first_ns is None else self.first_ns
        self.last_ns = log_time_ns

    def metadata(self) -> dict:
        return bag_metadata(self.file_name, list(self.topics.values()), self.first_ns or 0,
                            self.last_ns or 0)

    def close(self) -> None:
        """Finish the MCAP (summary, indexes, rosbag2 record) and write metadata.yaml."""
        if self.closed:
            return
        meta = self.metadata()
        body = yaml.safe_dump(meta["rosbag2_bagfile_information"], sort_keys=False)
        self._writer.add_metadata("rosbag2", {"serialized_metadata": body})
        self._writer.finish()
        self._fh.close()
        with open(os.path.join(self.directory, "metadata.yaml"), "w", encoding="utf-8") as fh:
            yaml.safe_dump(meta, fh, sort_keys=False)
        self.closed = True


def bag_metadata(file_name: str, topics: Sequence[TopicInfo], first_ns: int, last_ns: int) -> dict:
    """rosbag2 metadata.yaml (version 9) content."""
    count = sum(t.count for t in topics)
    duration = {"nanoseconds": max(0, last_ns - first_ns)}
    start = {"nanoseconds_since_epoch": first_ns}
    return {"rosbag2_bagfile_information": {
        "version": ROSBAG2_VERSION,
        "storage_identifier": "mcap",
        "duration": duration,
        "starting_time": start,
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                "offered_qos_profiles": [q.as_dict() for q in t.qos],
                                "type_description_hash": t.type_hash},
             "message_count": t.count} for t in topics if t.count],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": start, "duration": duration,
                   "message_count": count}],
        "custom_data": {},
        "ros_distro": "jazzy",
    }}


# ---------------------------------------------------------------------- reading
def mcap_path(bag: str) -> str:
    """The .mcap of a bag given as a directory or as the file itself."""
    if os.path.isdir(bag):
        files = sorted(f for f in os.listdir(bag) if f.endswith(".mcap"))
        if not files:
            raise FileNotFoundError(f"no .mcap file in {bag}")
        return os.path.join(bag, files[0])
    if not os.path.isfile(bag):
        raise FileNotFoundError(f"no bag at {bag}")
    return bag


@dataclass
class BagMessage:
    topic: str
    type: str
    log_time_ns: int
    data: bytes


def read_messages(bag: str, topics: Optional[Sequence[str]] = None) -> Iterator[BagMessage]:
    """Messages in log-time order (uses the index; works on complete files)."""
    with open(mcap_path(bag), "rb") as fh:
        reader = make_reader(fh)
        for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=True):
            yield BagMessage(channel.topic, schema.name if schema else "", message.log_time,
                             message.data)


def read_topics(bag: str) -> Dict[str, TopicInfo]:
    """Topics with type, QoS, type hash and message counts, from the summary."""
    with open(mcap_path(bag), "rb") as fh:
        try:
            summary = make_reader(fh).get_summary()
        except McapError:
            summary = None
    if summary is None:
        raise ValueError(f"{bag} has no summary (unfinished recording? use recover)")
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    out = {}
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        out[ch.topic] = TopicInfo(ch.topic, schema.name if schema else "",
                                  parse_qos(ch.metadata.get("offered_qos_profiles", "")),
                                  ch.metadata.get("topic_type_hash", ""), counts.get(cid, 0), cid)
    return out


def recover(broken: str, directory: str) -> Tuple[int, int]:
    """Rewrite the readable part of an unfinished .mcap as a complete bag in ``directory``.

    Reads records in file order until the data ends (a torn last chunk is dropped).
    Returns (messages recovered, topics).
    """
    schemas: Dict[int, Schema] = {}
    channels: Dict[int, Channel] = {}
    pending: List[Tuple[Channel, Message]] = []
    with open(broken, "rb") as fh:
        try:
            for record in StreamReader(fh, skip_magic=False, emit_chunks=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message) and record.channel_id in channels:
                    pending.append((channels[record.channel_id], record))
        except Exception:  # noqa: BLE001 - truncated or torn data: keep what was read
            pass
    writer = BagWriter(directory, definition=lambda t: _schema_text(schemas, t))
    for ch in channels.values():
        schema = schemas.get(ch.schema_id)
        writer.add_topic(ch.topic, schema.name if schema else "",
                         parse_qos(ch.metadata.get("offered_qos_profiles", "")),
                         ch.metadata.get("topic_type_hash", ""))
    pending.sort(key=lambda cm: cm[1].log_time)
    for ch, msg in pending:
        writer.write(ch.topic, msg.data, msg.log_time, msg.publish_time)
    writer.close()
    return len(pending), len(channels)


def _schema_text(schemas: Dict[int, Schema], type_name: str) -> str:
    for s in schemas.values():
        if s.name == type_name:
            return s.data.decode()
    raise KeyError(type_name)
