"""Leading a lockstep graph: publish an instant, then wait for every participant's ack.

Used by the sim bridge (which owns the physics clock) and by the bag player (which
replays a recording's clock). See DESIGN.md section 5 and ``lockstep_participant``.
"""
from __future__ import annotations

import time
from typing import Iterable

from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from .core.lockstep import AckBarrier
from .lockstep_participant import ns_of, time_of

ACK_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
CLOCK_RESEND_S = 0.5  # wall s without all acks before /clock is published again


class LockstepTimeout(RuntimeError):
    """A lockstep participant was not discovered, or did not ack, in time."""


class LockstepLeader:
    """Barrier side of lockstep. Create it after the node's command subscriptions: the
    executor serves subscriptions in creation order, so a command that arrives together
    with an ack is handled before the ack completes the instant."""

    def __init__(self, node: Node, participants: Iterable[str], clock_publisher,
                 timeout_s: float, settle_s: float = 0.0) -> None:
        self._node = node
        self.barrier = AckBarrier.of(participants)
        self._clock_pub = clock_publisher
        self.timeout_s = timeout_s
        self.settle_s = settle_s
        node.create_subscription(Header, "/lockstep/ack", self._on_ack, ACK_QOS)

    @property
    def participants(self):
        return self.barrier.participants

    def _on_ack(self, msg: Header) -> None:
        self.barrier.ack(msg.frame_id, ns_of(msg.stamp))

    def wait_for_discovery(self, executor: Executor) -> None:
        """Before the first instant: every participant publishes acks and hears /clock,
        and then the graph's topics and endpoint counts stay the same for ``settle_s``
        wall seconds. A participant joins once its own inputs are matched, but nothing
        makes its outputs matched by their consumers: what it publishes before that is
        lost (measured on a loaded machine: the mission's observer and recorder missed
        perception's first 9-12 of 40 outputs)."""
        names = set(self.barrier.participants)
        if not names:
            return
        deadline = time.monotonic() + self.timeout_s
        while True:
            ackers = {i.node_name for i in self._node.get_publishers_info_by_topic("/lockstep/ack")}
            if names <= ackers and self._clock_pub.get_subscription_count() >= len(names):
                break
            if time.monotonic() > deadline:
                raise LockstepTimeout(f"lockstep: participants {sorted(names - ackers)} not "
                                      f"discovered within {self.timeout_s} s")
            executor.spin_once(timeout_sec=0.05)
        self._settle(executor, deadline)
        self._node.get_logger().info(f"lockstep participants present: {sorted(names)}")

    def _graph(self) -> tuple:
        node = self._node
        return tuple(sorted((name, tuple(types), node.count_publishers(name), node.count_subscribers(name))
                            for name, types in node.get_topic_names_and_types()))

    def _settle(self, executor: Executor, deadline: float) -> None:
        """Spin until the graph has not changed for ``settle_s`` (at most until ``deadline``)."""
        graph, since = self._graph(), time.monotonic()
        while time.monotonic() - since < self.settle_s:
            if time.monotonic() > deadline:
                self._node.get_logger().warning(f"lockstep: the graph still changes after "
                                                f"{self.timeout_s} s; starting anyway")
                return
            executor.spin_once(timeout_sec=0.05)
            now = self._graph()
            if now != graph:
                graph, since = now, time.monotonic()

    def publish_instant(self, stamp_ns: int) -> None:
        """Publish /clock for an instant (after its data) and open the barrier for it."""
        self._clock_pub.publish(Clock(clock=time_of(stamp_ns)))
        self.barrier.open(stamp_ns)

    def wait(self, executor: Executor) -> None:
        """Spin until every participant acked the open instant; /clock is re-sent now and
        then so that a sample lost to a late match cannot stall the graph."""
        start = time.monotonic()
        resend = start + CLOCK_RESEND_S
        while not self.barrier.complete:
            now = time.monotonic()
            if now - start > self.timeout_s:
                raise LockstepTimeout(
                    f"lockstep: no ack for t={self.barrier.stamp_ns / 1e9:.3f} s from "
                    f"{sorted(self.barrier.missing())} within {self.timeout_s} s")
            if now > resend:
                self._clock_pub.publish(Clock(clock=time_of(self.barrier.stamp_ns)))
                resend = now + CLOCK_RESEND_S
            executor.spin_once(timeout_sec=0.02)
