"""recorder: every topic (or a chosen list) to one rosbag2-layout MCAP bag, raw CDR.

Subscribes with ``raw=True`` (the bytes as they arrived, never re-serialized), matches
each topic's publishers' reliability and durability, finds topics that appear later, and
with ``lockstep: true`` takes part in the bridge's barrier so the simulation never
outruns it. log_time is sim time (latest /clock) when use_sim_time is on, else wall
time, and never decreases. SIGINT or SIGTERM finish a valid file.
"""
from __future__ import annotations

import importlib
import os
import re
import signal
import struct
import time
from typing import Dict, List, Optional

from navgrasp_common import qos
from navgrasp_common.lockstep import ACK_TOPIC, LockstepJoin, LockstepParticipant
from navgrasp_common.node_support import EXIT_FATAL, NavgraspNode, NodeFatal, run_node, spin
from navgrasp_common.sim_clock import take_over_sim_clock
from navgrasp_common.stamps import ns_of
from rclpy.clock import Clock as RosClock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from .core.bagfile import BagWriter, QosProfile
from .parameters import PARAMS

JOIN_SETTLE_S = 0.2  # wall s the set of matched topics must stay the same before joining
STOP_CHECK_S = 0.1  # wall s an idle spin waits: how late SIGINT/SIGTERM may be noticed
# No default QoS-event handlers: each adds waitables that every executor wait walks
# (measured: most of the recorder's CPU); the QoS is matched to the publishers anyway.
QUIET = SubscriptionEventCallbacks(use_default_callbacks=False)


def message_class(type_name: str):
    """'pkg/msg/Type' -> the Python message class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _policy_name(value) -> str:
    return value.name.lower()


class Recorder(NavgraspNode):
    def __init__(self) -> None:
        super().__init__(PARAMS)
        p = self.p
        if p["lockstep"] and p["lockstep_lead_s"] <= 0:
            raise ValueError(f"lockstep_lead_s must be > 0 (got {p['lockstep_lead_s']}): the "
                             "recorder acks ahead, it never holds an instant back")
        out = p["output"] or os.path.join("bags", time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S",
                                                                 time.gmtime()))
        self.output_error = ""  # one line, once an output error stopped the recording
        try:
            self.writer = BagWriter(out, chunk_size=int(p["chunk_size"]))
        except OSError as exc:
            raise NodeFatal(f"cannot create the bag {out!r}: {exc}") from None
        self.exclude = re.compile(p["exclude_regex"]) if p["exclude_regex"] else None
        self.wanted = set(p["topics"])
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.clock_ns = 0
        self.last_ns = 0
        self._subs: Dict[str, object] = {}
        self._lockstep: Optional[LockstepParticipant] = None
        # /clock stamps the messages (sim time) and paces the lockstep acks. One subscription
        # serves both: the raw recording callback when /clock is recorded, otherwise one of
        # its own. Each more would be one more reader for the bridge to serve every instant.
        if (self.sim_time or p["lockstep"]) and not self._records("/clock"):
            self.create_subscription(Clock, "/clock", self._on_clock, qos.CLOCK, event_callbacks=QUIET)
        take_over_sim_clock(self)  # the recorder keeps its own sim time: no TimeSource reader
        self._discover()
        # a wall-clock timer: with use_sim_time a ROS timer would wait for the first /clock,
        # which the bridge only sends once we have joined
        self.create_timer(p["discovery_period_s"], self._discover,
                          clock=RosClock(clock_type=ClockType.STEADY_TIME))
        if p["lockstep"]:
            self.lockstep_join = LockstepJoin(self, self._make_participant, ready=self._join_state,
                                              settle_s=JOIN_SETTLE_S)
        self.get_logger().info(f"recording to {self.writer.directory} "
                               f"({'sim' if self.sim_time else 'wall'} time)")

    def _join_state(self):
        """What must settle before joining (None: not ready). Ack nothing before the sim's
        topics are subscribed and matched: the bridge starts stepping when it sees our ack
        publisher, and nothing it sends may be missed."""
        if self.count_publishers("/clock") == 0:
            return None
        self._discover()
        live = [s for s in self._subs.values() if s is not None]
        if not live or any(s.get_publisher_count() == 0 for s in live):
            return None
        if self.wanted - set(self._subs):
            return None  # an explicit topic list: wait until every listed topic is there
        # a remote node's endpoints are discovered one by one: the set must settle
        return tuple(sorted((t, s.get_publisher_count()) for t, s in self._subs.items() if s))

    def _make_participant(self) -> LockstepParticipant:
        self._lockstep = LockstepParticipant(self, name="recorder", subscribe_clock=False,
                                             ack_ahead_ns=int(self.p["lockstep_lead_s"] * 1e9))
        self.get_logger().info(f"joining lockstep with {sum(1 for s in self._subs.values() if s)} "
                               "topics subscribed")
        return self._lockstep

    def _on_clock(self, msg: Clock) -> None:
        self._take_clock(ns_of(msg.clock))

    def _record_clock(self, data: bytes) -> None:
        """The raw /clock: take its stamp (CDR: 4-byte encapsulation header, then int32
        sec and uint32 nanosec in the byte order the header names) and write it."""
        sec, nanosec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)
        self._take_clock(sec * 1_000_000_000 + nanosec)
        self._write("/clock", data)

    def _write(self, topic: str, data: bytes) -> None:
        """Write one message; an output error (disk full, a vanished directory) stops the
        recording with one line (the main loop sees ``output_error``)."""
        if self.output_error:
            return
        try:
            self.writer.write(topic, data, self._now_ns())
        except OSError as exc:
            self.output_error = f"bag output failed on {topic}: {exc}"
            _STOP.append("output_error")

    def _take_clock(self, ns: int) -> None:
        """A /clock stamp: the latest sim time, and (once joined) an instant to ack ahead."""
        self.clock_ns = max(self.clock_ns, ns)
        if self._lockstep is not None:
            self._lockstep.on_clock(ns)

    def _records(self, topic: str) -> bool:
        if topic.startswith(ACK_TOPIC + "/"):  # a participant's own ack topic: copies of /lockstep/ack's
            return False
        return ((not self.wanted or topic in self.wanted)
                and not (self.exclude is not None and self.exclude.search(topic)))

    def _now_ns(self) -> int:
        now = self.clock_ns if self.sim_time else time.time_ns()
        self.last_ns = max(self.last_ns, now)
        return self.last_ns

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subs or not self._records(topic):
                continue
            if len(types) != 1:
                self.get_logger().warning(f"{topic} has several types {types}: not recorded")
                self._subs[topic] = None
                continue
            pubs = self.get_publishers_info_by_topic(topic)
            if not pubs:
                continue
            self._subscribe(topic, types[0], pubs)

    def _subscribe(self, topic: str, type_name: str, pubs) -> None:
        try:
            cls = message_class(type_name)
        except (ImportError, AttributeError, ValueError) as exc:
            self.get_logger().warning(f"{topic}: type {type_name} not importable ({exc})")
            self._subs[topic] = None
            return
        offered = [QosProfile(history=_policy_name(i.qos_profile.history), depth=i.qos_profile.depth,
                              reliability=_policy_name(i.qos_profile.reliability),
                              durability=_policy_name(i.qos_profile.durability),
                              liveliness=_policy_name(i.qos_profile.liveliness)) for i in pubs]
        reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in pubs)
        latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in pubs)
        qos = QoSProfile(depth=int(self.p["queue_depth"]), history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        type_hash = str(pubs[0].topic_type_hash) if hasattr(pubs[0], "topic_type_hash") else ""
        self.writer.add_topic(topic, type_name, offered, type_hash)
        if topic == "/clock":
            record = self._record_clock
        else:
            def record(data, t=topic):
                self._write(t, data)
        self._subs[topic] = self.create_subscription(cls, topic, record, qos, raw=True,
                                                     event_callbacks=QUIET)
        self.get_logger().info(f"subscribed to {topic} [{type_name}]")

    def close(self) -> None:
        try:
            self.writer.close()
        except OSError as exc:
            self.output_error = self.output_error or f"bag output failed at close: {exc}"
        if self.output_error:
            self.get_logger().fatal(self.output_error)
            return
        counts = {t.name: t.count for t in self.writer.topics.values()}
        self.get_logger().info(f"bag finished: {self.writer.directory}, "
                               f"{sum(counts.values())} messages on {len(counts)} topics")


_STOP = []  # set by SIGINT/SIGTERM or an output error; the main loop finishes the bag


def _interrupt(signum, frame) -> None:
    # a flag, not an exception: raised inside a callback, rclpy's EventsExecutor would
    # report the KeyboardInterrupt as a failed callback
    _STOP.append(signum)


def main(args: Optional[List[str]] = None) -> None:
    # own SIGINT/SIGTERM handling: the bag is finished while the node can still log.
    # rclpy's EventsExecutor (node_support.spin): no wait set rebuilt for every message (the
    # single-threaded executor's per-message overhead was most of the recorder's CPU). The
    # lockstep acks are sent from the /clock callback, so no guard condition needs the
    # single-threaded executor's ordering.
    def make() -> Recorder:
        signal.signal(signal.SIGINT, _interrupt)
        signal.signal(signal.SIGTERM, _interrupt)
        return Recorder()

    run_node(make, lambda node: spin(node, stop=lambda: bool(_STOP), idle_s=STOP_CHECK_S), args,
             close=Recorder.close, params=PARAMS, signal_handler_options=SignalHandlerOptions.NO)
    if "output_error" in _STOP:
        raise SystemExit(EXIT_FATAL)

if __name__ == "__main__":
    main()
