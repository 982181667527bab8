"""player: publish a bag's recorded bytes with their recorded QoS, and /clock from log_time.

    ros2_bag_play <bag> [--rate R] [--topics T ...] [--remap FROM:=TO ...]
                  [--lockstep-participants NAME ...] [--no-clock] [--ros-args ...]

Messages sharing a log_time form one instant: they are published, then /clock for it.
At ``--rate R`` instants are paced to R x the recorded time line. With lockstep
participants the player goes as fast as the consumers allow: after each instant it
waits for every participant's ack, like the sim bridge, so a node under test sees the
same inputs in the same order on every replay. It also acks each instant as node
``player`` ("published everything up to it") on /lockstep/ack/player, the ack topic of a
participant for the nodes reading its outputs, so a node that waits for an upstream
node's acks can name the player as that node in a replay. The recorded
/clock is not republished, but its times are instants too (when /clock is among the
played topics, as by default): a node under test runs at the recorded control rate.

At the end the player waits until every reader has acknowledged every sample
(``--exit-flush-timeout``): an exiting process takes its unacknowledged samples with it
(measured: the last camera frame of a replay lost in 3 of 70 replays). With lockstep
participants it then publishes one closing instant, 1 ns after the last, so that what
was repaired after the last /clock (DDS orders one writer's samples, not samples
across topics) is still handled. A sample lost mid-replay is repaired within the
leaders' 50 ms heartbeat and handled at a later instant.
"""
from __future__ import annotations

import argparse
import itertools
import time
from typing import Dict, List, Optional, Tuple

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from navgrasp_common import qos
from navgrasp_common.lockstep import LockstepLeader, ack_topic_of
from navgrasp_common.node_support import flush_publishers, run_node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from navgrasp_common.stamps import time_of
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from .core.bagfile import read_messages, read_topics
from .recorder_node import message_class

LOCKSTEP_TIMEOUT_S = 10.0
DEFAULT_DEPTH = 100


def parse_remaps(items: List[str]) -> Dict[str, str]:
    out = {}
    for item in items:
        if ":=" not in item:
            raise ValueError(f"remap {item!r} is not FROM:=TO")
        a, b = item.split(":=", 1)
        out[a] = b
    return out


def playback_qos(info) -> QoSProfile:
    """The recorded publishers' reliability and durability (the strictest offered)."""
    offered = info.qos
    reliable = not offered or all(q.reliability == "reliable" for q in offered)
    latched = bool(offered) and all(q.durability == "transient_local" for q in offered)
    return QoSProfile(depth=max([DEFAULT_DEPTH] + [q.depth for q in offered]),
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class Player(Node):
    def __init__(self, opts) -> None:
        super().__init__("player")
        self.opts = opts
        topics = read_topics(opts.bag)
        remaps = parse_remaps(opts.remap)
        wanted = set(opts.topics) if opts.topics else set(topics)
        unknown = wanted - set(topics)
        if unknown:
            raise ValueError(f"topics not in the bag: {sorted(unknown)}")
        # the player's own /clock replaces the recorded one; the recorded clock's times are
        # still instants (a node under test then runs at the recorded control rate)
        self.clock_instants = opts.clock and "/clock" in wanted
        if opts.clock:
            wanted.discard("/clock")
        self.topics = sorted(wanted)
        self.pubs = {t: self.create_publisher(message_class(topics[t].type), remaps.get(t, t),
                                              playback_qos(topics[t])) for t in self.topics}
        self.clock_pub = self.create_publisher(Clock, "/clock", qos.CLOCK)
        self.lockstep = LockstepLeader(self, opts.lockstep_participants, self.clock_pub,
                                       LOCKSTEP_TIMEOUT_S, opts.settle)
        # "done up to" acks under the player's name (on its own ack topic, which the nodes
        # reading its outputs subscribe to): a node under test that waits for an upstream
        # node's acks (the planner for the filter's) names the player instead
        self.ack_pub = self.create_publisher(Header, ack_topic_of(self.get_name()), qos.ACK)
        self.published = 0
        self.last_ns: Optional[int] = None  # log_time of the last instant played

    def play(self, executor: SingleThreadedExecutor) -> None:
        lockstep = bool(self.lockstep.participants)
        early, early_ns = set(), None
        if lockstep:
            early, early_ns = self._publish_latched_first(executor)
            self.lockstep.wait_for_discovery(executor)
        else:
            self._wait_for_subscribers(executor)
        start_wall, start_log = time.monotonic(), None
        messages = read_messages(self.opts.bag, self.topics + (["/clock"] if self.clock_instants else []))
        for log_ns, group in itertools.groupby(messages, key=lambda m: m.log_time_ns):
            if not rclpy.ok():
                return
            start_log = log_ns if start_log is None else start_log
            self.last_ns = log_ns
            if not lockstep:
                due = start_wall + (log_ns - start_log) / 1e9 / self.opts.rate
                while rclpy.ok() and time.monotonic() < due:
                    executor.spin_once(timeout_sec=max(0.0, due - time.monotonic()))
            for m in group:
                if log_ns == early_ns and m.topic in early:
                    continue  # published before the first instant
                if m.topic in self.pubs:
                    self.pubs[m.topic].publish(m.data)  # raw bytes, as recorded
                    self.published += 1
            if lockstep:
                self.ack_pub.publish(Header(stamp=time_of(log_ns), frame_id=self.get_name()))
            if self.opts.clock:
                self.lockstep.publish_instant(log_ns)
            if lockstep:
                self.lockstep.wait(executor)

    def _publish_latched_first(self, executor: SingleThreadedExecutor) -> Tuple[set, Optional[int]]:
        """Publish the first instant's messages of latched (transient_local) topics before
        waiting for the participants, as the bridge publishes /robot_description and
        /semantic_map before its first instant: a node that joins the lockstep only once it
        has them (arm_control) would otherwise never join. Returns (those topics, the log
        time they were recorded at)."""
        latched = {t for t, p in self.pubs.items() if p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL}
        first = next(iter(read_messages(self.opts.bag, self.topics)), None)
        if first is None or not latched:
            return set(), None
        done = set()
        for m in read_messages(self.opts.bag, sorted(latched)):
            if m.log_time_ns != first.log_time_ns:
                break
            self.pubs[m.topic].publish(m.data)
            self.published += 1
            done.add(m.topic)
        executor.spin_once(timeout_sec=0.0)
        return done, first.log_time_ns

    def finish(self, executor: SingleThreadedExecutor) -> None:
        """Wait until every reader has every sample, then (lockstep) publish the closing
        instant and wait for its acks."""
        flush_publishers(self, [*self.pubs.values(), self.clock_pub, self.ack_pub], self.opts.exit_flush_timeout)
        if self.last_ns is not None and self.lockstep.participants and self.opts.clock:
            self.ack_pub.publish(Header(stamp=time_of(self.last_ns + 1), frame_id=self.get_name()))
            self.lockstep.publish_instant(self.last_ns + 1)
            self.lockstep.wait(executor)

    def _wait_for_subscribers(self, executor, timeout_s: float = 2.0) -> None:
        """Give late subscribers a moment to match (discovery takes up to ~3 s)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not all(p.get_subscription_count() for p in self.pubs.values()):
            executor.spin_once(timeout_sec=0.05)


def parse_args(argv: Optional[List[str]]) -> tuple:
    parser = argparse.ArgumentParser(prog="ros2 bag play", description="Replay a bag.")
    parser.add_argument("bag", help="bag directory or .mcap file")
    parser.add_argument("--rate", "-r", type=float, default=1.0, help="speed factor (default 1)")
    parser.add_argument("--topics", nargs="+", default=[], help="only these topics")
    parser.add_argument("--remap", "-m", nargs="+", default=[], help="FROM:=TO topic remaps")
    parser.add_argument("--lockstep-participants", nargs="+", default=[],
                        help="wait for these nodes' acks after each instant (as fast as they allow)")
    parser.add_argument("--settle", type=float, default=1.0, metavar="S",
                        help="with lockstep participants: before the first instant, wait until "
                             "the graph has not changed for S s (default 1)")
    parser.add_argument("--exit-flush-timeout", type=float, default=2.0, metavar="S",
                        help="before exiting, wait up to S s until every sample is acknowledged")
    parser.add_argument("--no-clock", dest="clock", action="store_false",
                        help="do not publish /clock from log_time")
    opts, ros_args = parser.parse_known_args(argv)
    if opts.rate <= 0:
        parser.error("--rate must be positive")
    if opts.exit_flush_timeout < 0 or opts.settle < 0:
        parser.error("--exit-flush-timeout and --settle must not be negative")
    return opts, ros_args


def main(argv: Optional[List[str]] = None) -> None:
    import sys
    opts, ros_args = parse_args(sys.argv[1:] if argv is None else argv)
    try:  # leader: fast repair of a sample lost on the way (a leader's writers)
        run_node(lambda: Player(opts), _play, ["player"] + ros_args, leader=True, own_signals=True)
    except (FileNotFoundError, ValueError) as exc:
        print(f"ros2 bag play: {exc}", file=sys.stderr)
        raise SystemExit(1)


def _play(node: Player) -> None:
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    node.play(executor)
    node.finish(executor)
    node.get_logger().info(f"played {node.published} messages on {len(node.topics)} topics")
