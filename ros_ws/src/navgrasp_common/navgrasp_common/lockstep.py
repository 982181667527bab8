"""Lockstep over ROS 2 (DESIGN.md section 5): the leader's barrier and the participants.

The leader (sim bridge, bag player) publishes an instant's data, then /clock for it, and
waits for a ``std_msgs/Header`` on ``/lockstep/ack`` (stamp = done up to that instant,
frame_id = node name) from every participant before stepping on.

A participant takes part in three steps, the same way in every node:

1. it creates its input subscriptions, then a :class:`LockstepJoin` naming them;
2. the main loop (:func:`navgrasp_common.node_support.spin_node`) polls the join until
   every input is matched and has stayed so (a remote node's endpoints are discovered
   one by one, and the leader starts stepping as soon as it sees our ack publisher);
3. the join then creates the :class:`LockstepParticipant`, which for each instant lets
   the executor deliver every message of that instant, calls ``on_instant(stamp_ns)``
   (where the node publishes its outputs) and acks.

The deferral goes through a guard condition: rclpy's single-threaded executor serves
ready subscriptions before guard conditions, and the leader publishes an instant's data
before its /clock, so by the time the guard runs the instant's inputs have been handled.
A consuming-only node (a recorder) instead acks ahead (:class:`~.core.lockstep.AckAhead`).
"""
from __future__ import annotations

import time
from typing import Callable, Hashable, Iterable, Optional, Sequence

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import Executor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from . import qos
from .core.lockstep import AckAhead, AckBarrier
from .stamps import ns_of, time_of

ACK_TOPIC = "/lockstep/ack"
CLOCK_RESEND_S = 0.5  # wall s without all acks before the leader sends /clock again
DISCOVERY_POLL_S = 0.05  # wall s between the leader's looks at the graph before the start
WAIT_POLL_S = 0.02  # wall s the leader's executor waits per spin while acks are missing


class LockstepTimeout(RuntimeError):
    """A lockstep participant was not discovered, or did not ack, in time."""


class SettledMatch:
    """True once a value (for example the publisher counts of a node's inputs) has stayed
    the same for ``settle_s`` wall seconds."""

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
    """Acks each /clock instant. With ``on_instant`` (a node with outputs) the ack follows
    the instant's callback; with ``ack_ahead_ns`` > 0 (a node that only consumes) each
    instant is acked on arrival as "done up to stamp + ack_ahead_ns" (see
    :class:`~.core.lockstep.AckAhead`). ``subscribe_clock=False``: the node already takes
    every /clock and passes each stamp to :meth:`on_clock` (one reader less for the
    leader to serve each instant)."""

    def __init__(self, node: Node, on_instant: Optional[Callable[[int], None]] = None,
                 name: Optional[str] = None, ack_ahead_ns: int = 0,
                 subscribe_clock: bool = True) -> None:
        self._node = node
        self._name = name or node.get_name()
        self._on_instant = on_instant
        if ack_ahead_ns and on_instant is not None:
            raise ValueError("a participant with outputs (on_instant) cannot ack ahead")
        self._ahead = AckAhead(ack_ahead_ns) if ack_ahead_ns else None
        self._pending: list[int] = []  # stamps (ns) waiting for the guard condition
        # no QoS-event handlers: each is a waitable every executor wait walks
        self._ack_pub = node.create_publisher(Header, ACK_TOPIC, qos.ACK,
                                              event_callbacks=PublisherEventCallbacks(
                                                  use_default_callbacks=False))
        # acking ahead defers nothing: no guard condition (rclpy's EventsExecutor, which
        # the recorder spins, does not serve guard conditions)
        self._guard = None if self._ahead else node.create_guard_condition(self._finish)
        if subscribe_clock:
            node.create_subscription(Clock, "/clock", lambda msg: self.on_clock(ns_of(msg.clock)),
                                     qos.CLOCK, event_callbacks=SubscriptionEventCallbacks(
                                         use_default_callbacks=False))
        self.last_stamp_ns = -1

    def _ack(self, ns: int) -> None:
        self._ack_pub.publish(Header(stamp=time_of(ns), frame_id=self._name))

    def on_clock(self, ns: int) -> None:
        """One /clock instant: from the participant's own subscription, or, with
        ``subscribe_clock=False``, from the node's (reliable, every sample) /clock callback."""
        if self._ahead is not None:
            until = self._ahead.on_instant(ns)
            if until is not None:
                self._ack(until)
            self.last_stamp_ns = ns
            return
        if ns in self._pending:
            return  # a re-sent instant still waiting to be handled: it will be acked then
        if ns == self.last_stamp_ns:
            self._ack(ns)  # the leader re-sent an instant it has no ack for: ack, do not redo
            return
        self._pending.append(ns)
        self._guard.trigger()

    def _finish(self) -> None:
        while self._pending:
            ns = self._pending.pop(0)
            self.last_stamp_ns = ns
            if self._on_instant is not None:
                self._on_instant(ns)
            self._ack(ns)


class LockstepJoin:
    """A node's way into the lockstep: :meth:`poll` (called by the main loop until it
    returns True) creates the participant once ``ready()`` has returned the same
    non-None state for ``settle_s`` wall seconds.

    ``inputs``: the subscriptions that must be matched (the state is their publisher
    counts); or ``ready``: a function returning the state, or None while not ready.
    """

    def __init__(self, node: Node, make_participant: Callable[[], LockstepParticipant],
                 inputs: Sequence = (), ready: Optional[Callable[[], Optional[Hashable]]] = None,
                 settle_s: float = 0.5) -> None:
        if (ready is None) == (not inputs):
            raise ValueError("LockstepJoin needs either inputs or ready")
        self._node = node
        self._make = make_participant
        self._ready = ready or (lambda: _matched_counts(inputs))
        self._settle = SettledMatch(settle_s)
        self.participant: Optional[LockstepParticipant] = None

    @property
    def joined(self) -> bool:
        return self.participant is not None

    def poll(self) -> bool:
        """Join when ready and settled; True once joined."""
        if self.participant is None:
            state = self._ready()
            if state is not None and self._settle.settled(state):
                self.participant = self._make()
                self._node.get_logger().info("joined lockstep")
        return self.participant is not None


def _matched_counts(inputs: Sequence) -> Optional[tuple]:
    counts = tuple(s.get_publisher_count() for s in inputs)
    return counts if counts and min(counts) > 0 else None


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
        node.create_subscription(Header, ACK_TOPIC, self._on_ack, qos.ACK)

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
        lost (on a loaded machine the mission's observer and recorder missed perception's
        first outputs)."""
        names = set(self.barrier.participants)
        if not names:
            return
        deadline = time.monotonic() + self.timeout_s
        while True:
            ackers = {i.node_name for i in self._node.get_publishers_info_by_topic(ACK_TOPIC)}
            if names <= ackers and self._clock_pub.get_subscription_count() >= len(names):
                break
            if time.monotonic() > deadline:
                raise LockstepTimeout(f"lockstep: participants {sorted(names - ackers)} not "
                                      f"discovered within {self.timeout_s} s")
            executor.spin_once(timeout_sec=DISCOVERY_POLL_S)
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
            executor.spin_once(timeout_sec=DISCOVERY_POLL_S)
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
            executor.spin_once(timeout_sec=WAIT_POLL_S)
