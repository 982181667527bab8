"""Lockstep over ROS 2 (DESIGN.md section 5): the leader's barrier and the participants.

The rule (see :mod:`navgrasp_common.core.lockstep`): a ``std_msgs/Header`` on
``/lockstep/ack`` (stamp = done up to that instant, frame_id = node name) says the node
has published everything stamped up to then. The leader (sim bridge, bag player) at
instant t steps on once every participant has acked t - its lead: actors (nodes that
command the simulation) the actuation latency, followers (nodes other nodes read) a
longer lead. A node that reads another participant's outputs waits for that node's acks
itself, with a fixed input delay. Nothing depends on when a message arrives.

A participant takes part in three steps, the same way in every node:

1. it creates its input subscriptions, then a :class:`LockstepJoin` naming them;
2. the main loop (:func:`navgrasp_common.node_support.spin_node`) polls the join until
   every input is matched and has stayed so (a remote node's endpoints are discovered
   one by one, and the leader starts stepping as soon as it sees our ack publisher);
3. the join then creates the :class:`LockstepParticipant`, which on each /clock instant
   (and on each ack of an upstream node) first takes every message already received on
   the node's inputs, then calls ``on_instant(stamp_ns)`` for each instant that may be
   handled (where the node publishes its outputs) and acks.

Taking the inputs first is what makes the order of events irrelevant: the leader (or the
upstream node) publishes an instant's data before its /clock (its ack), one writer after
the other on one participant's transport, so by the time the /clock is taken its data is
in the node's queues, whichever callback the executor would have served first.
"""
from __future__ import annotations

import time
from typing import Callable, Dict, Hashable, Iterable, Mapping, Optional, Sequence

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from . import qos
from .core.lockstep import AckAhead, AckBarrier, InstantGate, Presence
from .sim_clock import take_over_sim_clock
from .stamps import ns_of, time_of

ACK_TOPIC = "/lockstep/ack"


def ack_topic_of(name: str) -> str:
    """The topic on which participant ``name`` also publishes its acks, for the nodes that
    read its outputs (each reads only its upstream nodes' acks, not every participant's:
    in the mission graph 10 instead of 28 ack samples an instant reach those nodes)."""
    return f"{ACK_TOPIC}/{name}"

CLOCK_RESEND_S = 0.5  # wall s without all acks before the leader sends /clock again
DISCOVERY_POLL_S = 0.05  # wall s between the leader's looks at the graph before the start
WAIT_POLL_S = 0.01  # wall s the leader's executor waits per spin while acks are missing
GRAPH_POLL_S = 0.2  # wall s between the leader's looks at the graph while acks are missing
PAUSE_LOG_S = 5.0  # wall s between the leader's reminders while paused for a participant


class LockstepTimeout(RuntimeError):
    """A lockstep participant was not discovered, or did not ack, in time."""


def take_messages(sub) -> list:
    """(message, info) of every message ``sub`` has already received, taken from its queue
    (the executor's own event for the subscription then finds the queue empty); info is
    rclpy's message info (``source_timestamp``: when the publisher sent it, its clock, ns)."""
    out = []
    while True:
        with sub.handle:
            got = sub.handle.take_message(sub.msg_type, sub.raw)
        if got is None:
            return out
        out.append(got)


def take_pending(subscriptions: Iterable) -> int:
    """Run each subscription's callback on every message it has already received (in
    subscription order), with the message info where the callback takes it (as the
    executor does); the number taken."""
    taken = 0
    for sub in subscriptions:
        with_info = sub._callback_type is Subscription.CallbackType.WithMessageInfo
        for msg, info in take_messages(sub):
            if with_info:
                sub.callback(msg, info)
            else:
                sub.callback(msg)
            taken += 1
    return taken


def _quiet_sub():
    return SubscriptionEventCallbacks(use_default_callbacks=False)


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
    """Acks the leader's instants, after handling them.

    ``on_instant(stamp_ns)`` handles an instant and returns the stamp the node is done up
    to (None: the instant itself; less when work is still pending, for example a camera
    frame waiting for its pose: the node reports later progress with :meth:`report_done`;
    more when nothing it publishes will be stamped before a later stamp, for example a node
    that steps at a lower rate than the instants': acked at once, and the instants up to
    it, still handled, are not acked again).
    ``inputs``: the node's subscriptions whose messages are
    taken before each instant. ``upstream``: node name -> input delay (ns) of the
    participants whose outputs this node reads (it handles instant s once each has acked
    s - delay). ``ack_ahead_ns`` > 0 (a node nobody reads, a recorder): each instant is
    acked on arrival as "done up to stamp + ack_ahead_ns" (:class:`AckAhead`).
    ``subscribe_clock=False``: the node takes every /clock itself and passes each stamp
    to :meth:`on_clock` (one reader less for the leader to serve each instant); with its
    own, the participant's reader also sets the node's clock
    (:func:`~navgrasp_common.sim_clock.take_over_sim_clock`)."""

    def __init__(self, node: Node, on_instant: Optional[Callable[[int], Optional[int]]] = None,
                 name: Optional[str] = None, inputs: Sequence = (),
                 upstream: Optional[Mapping[str, int]] = None, ack_ahead_ns: int = 0,
                 subscribe_clock: bool = True) -> None:
        self._node = node
        self.name = name or node.get_name()
        self._on_instant = on_instant
        if ack_ahead_ns and (on_instant is not None or upstream):
            raise ValueError("a participant with outputs or upstream nodes cannot ack ahead")
        self._ahead = AckAhead(ack_ahead_ns) if ack_ahead_ns else None
        self._inputs = list(inputs)
        self.gate = InstantGate(upstream)
        self.done_until = -1  # the last stamp acked as done (not for acking ahead)
        # no QoS-event handlers: each is a waitable every executor wait walks
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        # the leader's topic, and (unless acking ahead: nobody reads such a node) our own
        self._ack_pubs = [node.create_publisher(Header, topic, qos.ACK, event_callbacks=quiet)
                          for topic in ([ACK_TOPIC] if self._ahead else [ACK_TOPIC, ack_topic_of(self.name)])]
        self._ack_subs = [node.create_subscription(Header, ack_topic_of(n), self._on_ack, qos.ACK,
                                                   event_callbacks=_quiet_sub()) for n in sorted(upstream or {})]
        if subscribe_clock:  # the node's one /clock reader: it sets the node's clock too
            feed = take_over_sim_clock(node)

            def on_clock_msg(msg: Clock) -> None:
                ns = ns_of(msg.clock)
                feed(ns)
                self.on_clock(ns)

            node.create_subscription(Clock, "/clock", on_clock_msg, qos.CLOCK, event_callbacks=_quiet_sub())

    def _ack(self, ns: int) -> None:
        msg = Header(stamp=time_of(ns), frame_id=self.name)
        for pub in self._ack_pubs:
            pub.publish(msg)

    def on_clock(self, ns: int) -> None:
        """One /clock instant: from the participant's own subscription, or, with
        ``subscribe_clock=False``, from the node's (reliable, every sample) /clock callback."""
        if self._ahead is not None:
            until = self._ahead.on_instant(ns)
            if until is not None:
                self._ack(until)
            return
        kind = self.gate.on_clock(ns)
        if kind == "resent":
            self._ack(max(self.done_until, 0))  # the leader lost our ack: send it again
            return
        if kind == "reset":
            self.done_until = -1
        self._run()

    def _on_ack(self, msg: Header) -> None:
        if self.gate.on_upstream_ack(msg.frame_id, ns_of(msg.stamp)):
            self._run()

    def _run(self) -> None:
        # upstream acks first, then the inputs: whatever an upstream node published before
        # an ack taken here is then taken too
        for sub in self._ack_subs:
            for msg, _ in take_messages(sub):
                self.gate.on_upstream_ack(msg.frame_id, ns_of(msg.stamp))
        ready = self.gate.ready()
        if not ready:  # nothing to handle yet: the inputs are taken when something is
            return
        take_pending(self._inputs)
        for ns in ready:
            done = self._on_instant(ns) if self._on_instant is not None else None
            if done is not None and done > ns:  # no output stamped before `done`: done through it
                if done > self.done_until:
                    self.done_until = done
                    self._ack(done)
            else:
                self.report_done(ns if done is None else done)

    def report_done(self, ns: int) -> None:
        """The node is done up to ``ns`` (at most the last instant handled): ack it if that
        is further than the last ack (work pending at an instant, for example a frame
        waiting for its pose, got done since)."""
        ns = min(ns, self.gate.last_handled)
        if ns > self.done_until:
            self.done_until = ns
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


def parse_upstream(items: Sequence[str], default_delay_s: float) -> Dict[str, int]:
    """``["particle_filter", "fsm:0.05"]`` -> {name: input delay ns}; a bare name takes
    ``default_delay_s``. Raises ValueError on a malformed entry."""
    out: Dict[str, int] = {}
    for item in items:
        name, _, delay = item.partition(":")
        name = name.strip()
        if not name:
            raise ValueError(f"upstream entry {item!r} has no node name")
        seconds = float(delay) if delay else default_delay_s
        if not seconds > 0:
            raise ValueError(f"upstream entry {item!r}: the input delay must be > 0 s")
        out[name] = int(round(seconds * 1e9))
    return out


class SubscriptionWait:
    """Blocks until one subscription has a message (or a wall timeout), on a wait set of
    that subscription alone. An executor's spin_once builds its wait set from every entity
    of the node in Python on each call (for the bridge: its commands, services, parameter
    services), and the leader waits once or more for every instant."""

    def __init__(self, sub: Subscription, context) -> None:
        self._sub = sub
        self._context = context
        self._wait_set = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, context.handle)

    def wait(self, timeout_s: float) -> None:
        with self._context.handle, self._sub.handle:
            self._wait_set.clear_entities()
            self._wait_set.add_subscription(self._sub.handle)
            self._wait_set.wait(int(timeout_s * 1e9))


class LockstepLeader:
    """Barrier side of lockstep. ``participants``: every node that must ack; ``leads_ns``:
    how far behind the leader's instant each may be (default 0: the instant itself).
    ``commands``: the leader's command subscriptions, taken before the barrier is looked
    at, so that everything a participant published before its ack is in.
    ``respawn_window_s``: how long (wall s) the leader pauses for a participant that left
    the graph (crashed) before it gives up (:class:`~navgrasp_common.core.lockstep.Presence`)."""

    def __init__(self, node: Node, participants: Iterable[str], clock_publisher,
                 timeout_s: float, settle_s: float = 0.0,
                 leads_ns: Optional[Mapping[str, int]] = None, commands: Sequence = (),
                 respawn_window_s: float = 0.0) -> None:
        self._node = node
        self.barrier = AckBarrier.of(participants, leads_ns)
        self.presence = Presence(self.barrier.participants, respawn_window_s)
        self._clock_pub = clock_publisher
        self.timeout_s = timeout_s
        self.settle_s = settle_s
        self._ack_sub = node.create_subscription(Header, ACK_TOPIC, self._on_ack, qos.ACK,
                                                 event_callbacks=_quiet_sub())
        self._ack_wait = SubscriptionWait(self._ack_sub, node.context)
        self._commands = list(commands)
        self.waited_s: Dict[str, float] = {n: 0.0 for n in self.barrier.participants}
        self.wait_total_s = 0.0
        self.resends = 0
        self.pauses = 0  # waits during which a participant had left the graph
        self._paused_log = 0.0

    @property
    def participants(self):
        return self.barrier.participants

    def _on_ack(self, msg: Header, info) -> None:
        self.barrier.ack(msg.frame_id, ns_of(msg.stamp), info["source_timestamp"])

    def take_pending(self) -> None:
        """Acks first, then commands: every command a participant published before an ack
        taken here is then taken too."""
        take_pending([self._ack_sub])
        take_pending(self._commands)

    def wait_for_discovery(self, executor) -> None:
        """Before the first instant: every participant publishes acks and hears /clock,
        and then the graph's topics and endpoint counts stay the same for ``settle_s``
        wall seconds (a participant joins once its own inputs are matched, but nothing
        else makes its outputs matched by their consumers)."""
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
        self.presence.update(time.monotonic(), self._ack_publishers())  # who is who, to see a restart
        self._node.get_logger().info(f"lockstep participants present: {sorted(names)}")

    def _ack_publishers(self) -> Dict[str, list]:
        """Node name -> the ids of its /lockstep/ack publishers, as the graph lists them."""
        out: Dict[str, list] = {}
        for info in self._node.get_publishers_info_by_topic(ACK_TOPIC):
            out.setdefault(info.node_name, []).append(bytes(info.endpoint_gid).hex())
        return out

    def _look_at_graph(self, now: float) -> bool:
        """Update who is in the graph, log each change; True if a participant came back
        (its ack timeout starts again). Raises :class:`LockstepTimeout` when one has been
        gone for longer than the respawn window."""
        log = self._node.get_logger()
        came_back = False
        t = self.barrier.stamp_ns / 1e9
        for ev in self.presence.update(now, self._ack_publishers()):
            last = self.barrier.acked_until.get(ev.name, -1) / 1e9
            if ev.kind == "left":
                log.warning(f"lockstep paused at t={t:.3f} s: participant '{ev.name}' left the graph "
                            f"(no {ACK_TOPIC} publisher; last ack t={last:.3f} s) at "
                            f"{time.strftime('%H:%M:%S')} wall; waiting up to "
                            f"{self.presence.respawn_window_s:g} s (lockstep_respawn_window_s) for it to come back")
                self._paused_log = now
            else:
                came_back = True
                how = (f"back after {ev.gone_s:.1f} s" if ev.kind == "back"
                       else "restarted (a new ack publisher; the old one is not yet gone from the graph)")
                log.warning(f"lockstep at t={t:.3f} s: participant '{ev.name}' {how}; stepping on once it acks")
        overdue = self.presence.overdue(now)
        if overdue:
            raise LockstepTimeout(
                f"lockstep: participant(s) {sorted(overdue)} left the graph and did not come back within "
                f"lockstep_respawn_window_s ({self.presence.respawn_window_s:g} s) at t={t:.3f} s")
        if self.presence.absent and now - self._paused_log >= PAUSE_LOG_S:
            self._paused_log = now
            gone = {n: now - s for n, s in self.presence.gone_since.items()}
            log.warning(f"lockstep still paused at t={t:.3f} s for "
                        + ", ".join(f"'{n}' (gone {g:.0f} s)" for n, g in sorted(gone.items()))
                        + f" of {self.presence.respawn_window_s:g} s")
        return came_back

    def _graph(self) -> tuple:
        node = self._node
        return tuple(sorted((name, tuple(types), node.count_publishers(name), node.count_subscribers(name))
                            for name, types in node.get_topic_names_and_types()))

    def _settle(self, executor, deadline: float) -> None:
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
        """Publish /clock for an instant (after its data); the leader is now at it."""
        self._clock_pub.publish(Clock(clock=time_of(stamp_ns)))
        self.barrier.open(stamp_ns)

    def finish(self, executor, timeout_s: float) -> None:
        """At the end of a run: wait (at most ``timeout_s`` wall s, then a warning) until
        every participant is done with the last instant, whatever its lead, so that what
        the followers compute up to the end is published before the leader exits."""
        leads, self.barrier.leads_ns = self.barrier.leads_ns, {}
        timeout, self.timeout_s = self.timeout_s, timeout_s
        window, self.presence.respawn_window_s = self.presence.respawn_window_s, min(
            self.presence.respawn_window_s, timeout_s)
        try:
            self.wait(executor)
        except LockstepTimeout as exc:
            self._node.get_logger().warning(f"at the end: {exc}")
        finally:
            self.barrier.leads_ns, self.timeout_s = leads, timeout
            self.presence.respawn_window_s = window

    def wait(self, executor) -> None:
        """Return once the leader may step on from its instant: every participant has
        acked the instant minus its lead. /clock is re-sent now and then so that a sample
        lost to a late match cannot stall the graph. The wall time spent waiting is added
        to ``waited_s`` of each participant waited for.

        While acks are missing the leader looks at the graph every ``GRAPH_POLL_S``: while
        a participant has left it (crashed), the ack timeout is not counted and the leader
        waits up to the respawn window for it to come back; after a return the timeout
        starts again. A participant present but silent fails after ``timeout_s``."""
        self.take_pending()
        if self.barrier.complete:
            return
        began = start = last = time.monotonic()
        resend = start + CLOCK_RESEND_S
        graph_look = start + GRAPH_POLL_S
        paused = False
        missing = self.barrier.missing()
        while missing:
            now = time.monotonic()
            for n in missing:
                self.waited_s[n] += now - last
            self.wait_total_s += now - last
            last = now
            if now >= graph_look:
                graph_look = now + GRAPH_POLL_S
                executor.spin_once(timeout_sec=0.0)  # services, parameters, during a long wait
                # one came back (its ack timeout starts again), or one is still away (the
                # ack timeout counts only while every participant is present)
                if self._look_at_graph(now) or self.presence.absent:
                    paused, start = True, now
            if now - start > self.timeout_s:
                raise LockstepTimeout(
                    f"lockstep: no ack for t={(self.barrier.stamp_ns - self.barrier.lead_of(min(missing))) / 1e9:.3f} s "
                    f"from {sorted(missing)} within {self.timeout_s} s")
            if now > resend:
                self._clock_pub.publish(Clock(clock=time_of(self.barrier.stamp_ns)))
                self.resends += 1
                resend = now + CLOCK_RESEND_S
            self._ack_wait.wait(WAIT_POLL_S)
            self.take_pending()
            missing = self.barrier.missing()
        now = time.monotonic()
        if self.presence.absent or now - began >= GRAPH_POLL_S:
            # a long wait ends with a look at the graph: a participant back, or restarted
            # (a new ack publisher), and acking between two looks is still seen and logged
            if self._look_at_graph(now):
                paused = True
        if paused:
            self.pauses += 1
            self._node.get_logger().info(f"lockstep resumed at t={self.barrier.stamp_ns / 1e9:.3f} s: "
                                         "every participant acked")
