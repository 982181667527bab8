"""Lockstep bookkeeping (pure): who has finished with which instant, and who may go on.

The barrier rule (DESIGN.md section 5, as this project runs it). The leader (sim bridge,
bag player) publishes an instant's data, then /clock for it. A participant acks with a
stamp T meaning "done up to T": everything it will ever publish stamped at or before T
(outputs, commands) is published. The leader, at instant t and about to step on, waits
only until every participant P has acked t - lead(P):

- an *actor* (a node that commands the simulation) has lead = the actuation latency: a
  command stamped s is applied from instant s + latency on, so the leader may run that
  far ahead of an actor but never further (:class:`AckBarrier`);
- a *follower* (a node whose outputs only other nodes read) has a longer lead, bounded by
  the publishers' history; its consumers wait for its acks themselves (:class:`InstantGate`).

Same inputs in the same stamp order give the same outputs whatever the machine's load:
nothing depends on when a message arrives, only on its stamp.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Deque, Dict, FrozenSet, Iterable, List, Mapping, Optional, Set, Tuple

ACK_HISTORY = 256  # acks (with their source times) kept per participant to place unstamped commands


@dataclass
class AckBarrier:
    """The leader's side. ``leads_ns``: how far (ns) behind the leader's current instant
    each participant may be when the leader steps on (missing: 0)."""
    participants: FrozenSet[str]
    leads_ns: Dict[str, int] = field(default_factory=dict)
    stamp_ns: int = -1  # the leader's current instant
    acked_until: Dict[str, int] = field(default_factory=dict)  # name -> latest ack stamp
    history: Dict[str, Deque[Tuple[int, int]]] = field(default_factory=dict)  # name -> (sent at, stamp)

    @classmethod
    def of(cls, names: Iterable[str], leads_ns: Optional[Mapping[str, int]] = None) -> "AckBarrier":
        names = frozenset(n for n in names if n)
        leads = {n: int(v) for n, v in (leads_ns or {}).items() if n in names}
        if any(v < 0 for v in leads.values()):
            raise ValueError(f"lockstep leads must be >= 0 ns, got {leads}")
        return cls(names, leads)

    def open(self, stamp_ns: int) -> None:
        """The leader is at instant ``stamp_ns``; a stamp before the previous one (a world
        reset, a bag loop) forgets every ack."""
        if stamp_ns < self.stamp_ns:
            self.acked_until = {}
            self.history = {}
        self.stamp_ns = stamp_ns

    def ack(self, name: str, stamp_ns: int, sent_ns: int = 0) -> bool:
        """Record an ack (``sent_ns``: when its sender published it, by the sender's clock);
        True if it came from a participant."""
        if name not in self.participants:
            return False
        self.acked_until[name] = max(stamp_ns, self.acked_until.get(name, -1))
        self.history.setdefault(name, deque(maxlen=ACK_HISTORY)).append((sent_ns, stamp_ns))
        return True

    def instant_of(self, name: str, sent_ns: int) -> Optional[int]:
        """The instant a message that participant ``name`` published at ``sent_ns`` (its
        clock) belongs to: the stamp of its first ack published at or after it (a node acks
        an instant after publishing what it computed for it). None while that ack has not
        arrived."""
        for ack_sent, stamp in self.history.get(name, ()):
            if ack_sent >= sent_ns:
                return stamp
        return None

    def lead_of(self, name: str) -> int:
        return self.leads_ns.get(name, 0)

    def missing(self) -> Set[str]:
        """The participants the leader must wait for before stepping on from its instant."""
        return {n for n in self.participants
                if self.acked_until.get(n, -1) < self.stamp_ns - self.lead_of(n)}

    @property
    def complete(self) -> bool:
        """True when the leader may step on from its current instant."""
        return not self.missing()


class AckAhead:
    """When a consuming-only participant (a recorder: nobody reads what it publishes)
    acks, and up to which stamp.

    Each instant ``ns`` may be acked as "done up to ``ns + lead_ns``", so the leader steps
    on while the node works, yet never more than ``lead_ns`` ahead of it. To spare the
    leader most acks, :meth:`on_instant` only asks for one when less than half of the
    previous ack's lead is left, and on an instant re-sent (the leader lost an ack) or
    earlier than the last one (a reset).
    """

    def __init__(self, lead_ns: int) -> None:
        if lead_ns <= 0:
            raise ValueError(f"ack lead must be > 0 ns, got {lead_ns}")
        self.lead_ns = lead_ns
        self.last_ns = -1
        self.acked_until = -1

    def on_instant(self, ns: int) -> Optional[int]:
        """The stamp to ack for instant ``ns``, or None to send no ack."""
        resent_or_reset = ns <= self.last_ns
        out: Optional[int] = None
        if resent_or_reset or ns + self.lead_ns // 2 > self.acked_until:
            if not (resent_or_reset and ns == self.last_ns):
                self.acked_until = ns + self.lead_ns
            out = self.acked_until
        self.last_ns = ns
        return out


class InstantGate:
    """A participant's side: which instants it may handle now.

    An instant ``s`` (a /clock stamp) may be handled once every upstream node U it reads
    has acked ``s - delay(U)``: then every output U published stamped at or before that is
    in, and the node handles exactly those (it reads U's outputs ``delay(U)`` late, a fixed
    input latency). With no upstream nodes every instant is ready on arrival. Instants are
    handled in stamp order; a re-sent instant (the leader lost an ack) is answered with the
    last ack again; an instant before the last handled one (a reset) starts over.
    """

    def __init__(self, upstream_delays_ns: Optional[Mapping[str, int]] = None) -> None:
        self.delays_ns = {n: int(d) for n, d in (upstream_delays_ns or {}).items()}
        if any(d <= 0 for d in self.delays_ns.values()):
            raise ValueError(f"upstream input delays must be > 0 ns (a cycle of nodes waiting for "
                             f"each other needs some delay), got {self.delays_ns}")
        self.upstream_acked: Dict[str, int] = {n: -1 for n in self.delays_ns}
        self.pending: List[int] = []  # instants received, not yet handled, ascending
        self.last_handled = -1

    def on_clock(self, ns: int) -> str:
        """Record an instant: 'new', 'resent' (already handled: ack again), 'reset' (time
        went back: state cleared, the instant is pending) or 'pending' (already waiting)."""
        if ns == self.last_handled:
            return "resent"
        if ns < self.last_handled:
            self.pending = [ns]
            self.last_handled = -1
            self.upstream_acked = {n: -1 for n in self.delays_ns}
            return "reset"
        if ns in self.pending:
            return "pending"
        self.pending.append(ns)
        self.pending.sort()
        return "new"

    def on_upstream_ack(self, name: str, ns: int) -> bool:
        """Record an upstream node's ack; True if it was one of ours."""
        if name not in self.upstream_acked:
            return False
        self.upstream_acked[name] = max(self.upstream_acked[name], ns)
        return True

    def ready(self) -> List[int]:
        """Pop and return the pending instants that may be handled now, in order."""
        out: List[int] = []
        while self.pending and all(self.upstream_acked[n] >= self.pending[0] - d
                                   for n, d in self.delays_ns.items()):
            out.append(self.pending.pop(0))
        if out:
            self.last_handled = out[-1]
        return out

    def waiting_for(self) -> Set[str]:
        """Upstream nodes the oldest pending instant still waits for."""
        if not self.pending:
            return set()
        s = self.pending[0]
        return {n for n, d in self.delays_ns.items() if self.upstream_acked[n] < s - d}


class PendingInstants:
    """The instants a participant has been given, handled in order, each once the input
    samples it uses are in.

    The leader publishes an instant's data before its /clock, but DDS orders samples per
    writer, not across a node's topics: a sample lost and repaired may arrive after the
    /clock (or the upstream ack), and handling the instant on the older sample would make
    two runs differ. So an instant waits until ``ready(stamp)``; after ``wait_s`` seconds
    of ``clock`` (wall time: sim time stands still meanwhile) without it, ``late(stamp)`` is
    called (to warn) and it is handled all the same, by ``handle(stamp)``. :meth:`drain`
    runs whenever something may have changed (a new instant, an input, a wall-time poll).
    """

    def __init__(self, ready: Callable[[int], bool], handle: Callable[[int], None], wait_s: float,
                 late: Callable[[int], None], clock: Callable[[], float]) -> None:
        self._ready, self._handle, self._late, self._clock = ready, handle, late, clock
        self.wait_s = wait_s
        self._queue: Deque[int] = deque()
        self._since: Optional[float] = None  # when the oldest instant began to wait
        self.first: Optional[int] = None  # the first instant given (inputs before it are not waited for)
        self.done_until = -1  # the last instant handled

    def __bool__(self) -> bool:
        return bool(self._queue)

    def add(self, stamp_ns: int) -> None:
        if self.first is None:
            self.first = stamp_ns
        self._queue.append(stamp_ns)

    def drain(self) -> bool:
        """Handle every waiting instant that may be handled; True if any was."""
        progressed = False
        while self._queue:
            t = self._queue[0]
            if not self._ready(t):
                now = self._clock()
                if self._since is None:
                    self._since = now
                if now - self._since < self.wait_s:
                    break
                self._late(t)
            self._since = None
            self._queue.popleft()
            self._handle(t)
            self.done_until = t
            progressed = True
        return progressed


@dataclass(frozen=True)
class PresenceEvent:
    """What :meth:`Presence.update` saw change: ``kind`` is 'left' (no ack publisher of the
    participant in the graph any more), 'back' (it has one again) or 'replaced' (a new ack
    publisher while the old one is still listed: a restart quicker than the graph forgets
    the dead process); ``gone_s``: how long it was away (wall s; 0 for 'left')."""
    kind: str
    name: str
    gone_s: float = 0.0


class Presence:
    """The leader's view of which participants are in the graph (crash recovery).

    The rule (sim_bridge README): a participant that has no ``/lockstep/ack`` publisher in
    the graph any more has *left* (crashed, killed, stopped); while any participant has
    left, the leader pauses without counting its ack timeout and waits up to
    ``respawn_window_s`` wall seconds for it to come back (a restarted node publishes acks
    again, under a new endpoint id). A participant that is still in the graph but does not
    ack is merely slow: the ack timeout applies to it as before. ``update`` is fed the ack
    publisher ids per node name, as the graph lists them.
    """

    def __init__(self, participants: Iterable[str], respawn_window_s: float) -> None:
        if respawn_window_s < 0:
            raise ValueError(f"respawn window must be >= 0 s, got {respawn_window_s}")
        self.participants = frozenset(participants)
        self.respawn_window_s = respawn_window_s
        self.gone_since: Dict[str, float] = {}  # name -> wall s it was first seen gone
        self._ids: Dict[str, FrozenSet[str]] = {}  # name -> ack publisher ids last seen

    def update(self, now_s: float, ids_by_name: Mapping[str, Iterable[str]]) -> List[PresenceEvent]:
        """The graph at wall time ``now_s``; the changes since the last update."""
        events: List[PresenceEvent] = []
        for name in sorted(self.participants):
            ids = frozenset(ids_by_name.get(name, ()))
            before = self._ids.get(name)
            if not ids:
                if name not in self.gone_since:
                    self.gone_since[name] = now_s
                    events.append(PresenceEvent("left", name))
            elif name in self.gone_since:
                events.append(PresenceEvent("back", name, now_s - self.gone_since.pop(name)))
            elif before is not None and before and not ids <= before:
                events.append(PresenceEvent("replaced", name))
            if ids:
                self._ids[name] = ids
        return events

    @property
    def absent(self) -> Set[str]:
        return set(self.gone_since)

    def overdue(self, now_s: float) -> Dict[str, float]:
        """The participants gone for longer than the respawn window: name -> wall s gone."""
        return {n: now_s - t for n, t in self.gone_since.items() if now_s - t > self.respawn_window_s}
