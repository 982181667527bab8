"""Taking part in the bridge's lockstep from any node (DESIGN.md section 5).

A participant subscribes to /clock (reliable, every instant). For each instant it first
lets the executor deliver every message stamped with that instant, then calls
``on_instant(stamp_ns)`` (where the node publishes its outputs), then acks on
/lockstep/ack with a std_msgs/Header carrying the stamp and the node name. The
deferral goes through a guard condition: rclpy's executor serves ready subscriptions
before guard conditions, and the bridge publishes an instant's sensors before its
/clock, so by the time the guard runs the instant's inputs have been handled.
"""
from __future__ import annotations

import time
from typing import Callable, Hashable, Optional

from builtin_interfaces.msg import Time
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

CLOCK_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
ACK_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def ns_of(t: Time) -> int:
    """builtin_interfaces/Time as integer nanoseconds."""
    return t.sec * 1_000_000_000 + t.nanosec


def time_of(ns: int) -> Time:
    """Integer nanoseconds as builtin_interfaces/Time."""
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class SettledMatch:
    """Join-time check for a participant: a remote node's endpoints are discovered one
    by one, and the bridge starts stepping as soon as it sees our ack publisher, so a
    node joins only once what it has matched (``state``, e.g. publisher counts per
    input) has stayed the same for ``settle_s`` wall seconds."""

    def __init__(self, settle_s: float) -> None:
        self.settle_s = settle_s
        self._state: Optional[Hashable] = None
        self._since = 0.0

    def settled(self, state: Hashable) -> bool:
        now = time.monotonic()
        if state != self._state:
            self._state, self._since = state, now
            return False
        return now - self._since >= self.settle_s


class LockstepParticipant:
    """``ack_ahead_ns`` > 0: for nodes that only consume (a recorder). Each /clock is acked
    on arrival with its stamp plus ``ack_ahead_ns`` ("done up to there"), so the leader
    steps on while the node works, yet never gets more than that much sim time ahead of
    it: the /clock that would pass the ack reaches the node after everything published
    before it. Nodes that publish outputs keep the default 0 (ack after the instant).

    ``subscribe_clock=False``: the node already takes every /clock (the recorder records
    it) and passes each stamp to :meth:`on_clock`; one reader less for the leader to
    serve each instant."""

    def __init__(self, node: Node, on_instant: Optional[Callable[[int], None]] = None,
                 name: Optional[str] = None, ack_ahead_ns: int = 0,
                 subscribe_clock: bool = True) -> None:
        self._node = node
        self._name = name or node.get_name()
        self._on_instant = on_instant
        self._ack_ahead_ns = ack_ahead_ns
        if ack_ahead_ns and on_instant is not None:
            raise ValueError("a participant with outputs (on_instant) cannot ack ahead")
        self._pending: list[int] = []  # stamps (ns) waiting for the guard condition
        # no QoS-event handlers: each is a waitable every executor wait walks
        self._ack_pub = node.create_publisher(Header, "/lockstep/ack", ACK_QOS,
                                              event_callbacks=PublisherEventCallbacks(
                                                  use_default_callbacks=False))
        # an acking-ahead node defers nothing: no guard condition (rclpy's EventsExecutor,
        # which the recorder spins, does not serve guard conditions)
        self._guard = None if ack_ahead_ns else node.create_guard_condition(self._finish)
        if subscribe_clock:
            node.create_subscription(Clock, "/clock", lambda msg: self.on_clock(ns_of(msg.clock)),
                                     CLOCK_QOS, event_callbacks=SubscriptionEventCallbacks(
                                         use_default_callbacks=False))
        self.last_stamp_ns = -1
        self._acked_until = -1

    def on_clock(self, ns: int) -> None:
        """One /clock instant: from the participant's own subscription, or, with
        ``subscribe_clock=False``, from the node's (reliable, every sample) /clock callback."""
        if ns in self._pending:
            return  # a re-sent instant still waiting to be handled: it will be acked then
        if ns == self.last_stamp_ns:
            # the bridge re-sent an instant it has no ack for yet: ack again, do not redo it
            self._ack_pub.publish(Header(stamp=time_of(ns), frame_id=self._name))
            return
        if self._ack_ahead_ns:
            self._ack_ahead(ns)
            return
        self._pending.append(ns)
        self._guard.trigger()

    def _ack_ahead(self, ns: int) -> None:
        """Ack up to ``ns + ack_ahead_ns``, but only when less than half of the previous
        ack's lead is left (and on a re-sent or earlier instant): fewer acks for the
        leader to take, each covering several instants."""
        resent_or_reset = ns <= self.last_stamp_ns
        if resent_or_reset or ns + self._ack_ahead_ns // 2 > self._acked_until:
            if not (resent_or_reset and ns == self.last_stamp_ns):
                self._acked_until = ns + self._ack_ahead_ns
            self._ack_pub.publish(Header(stamp=time_of(self._acked_until), frame_id=self._name))
        self.last_stamp_ns = ns

    def _finish(self) -> None:
        while self._pending:
            ns = self._pending.pop(0)
            self.last_stamp_ns = ns
            if self._on_instant is not None:
                self._on_instant(ns)
            self._ack_pub.publish(Header(stamp=time_of(ns), frame_id=self._name))
