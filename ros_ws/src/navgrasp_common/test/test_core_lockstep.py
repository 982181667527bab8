"""The barrier's bookkeeping, the participants' gate and the ack-ahead policy, without ROS."""
import pytest

from navgrasp_common.core.lockstep import AckAhead, AckBarrier, InstantGate, PendingInstants, Presence, PresenceEvent


def test_barrier_counts_known_acks_up_to_their_stamp():
    b = AckBarrier.of(["a", "b"])
    b.open(100)
    assert not b.ack("z", 100)
    assert b.ack("a", 99) and b.missing() == {"a", "b"}
    assert b.ack("a", 100) and not b.complete and b.missing() == {"b"}
    assert b.ack("b", 150) and b.complete  # b acked ahead, up to 150
    b.open(130)
    assert b.missing() == {"a"}  # a must ack again, b is covered
    b.ack("a", 130)
    b.open(160)
    assert b.missing() == {"a", "b"}
    b.open(10)  # time went back (world reset): old acks do not count
    b.ack("a", 10)
    assert b.missing() == {"b"}
    assert AckBarrier.of([]).complete


def test_leads_let_the_leader_run_ahead_of_each_participant_by_its_own_margin():
    b = AckBarrier.of(["actor", "follower"], {"actor": 20, "follower": 300})
    b.ack("actor", 0)
    b.ack("follower", 0)
    for t, missing in ((10, set()), (20, set()), (30, {"actor"})):
        b.open(t)
        assert b.missing() == missing, t
    b.ack("actor", 290)
    b.open(300)
    assert b.complete
    b.open(310)
    assert b.missing() == {"follower"}  # acked 0, may lag 300
    with pytest.raises(ValueError):
        AckBarrier.of(["a"], {"a": -1})


def test_an_unstamped_message_belongs_to_the_senders_next_ack():
    b = AckBarrier.of(["arm"])
    b.ack("arm", 100, sent_ns=1_000)
    b.ack("arm", 110, sent_ns=1_500)
    assert b.instant_of("arm", 900) == 100  # published before the ack of 100: computed for 100
    assert b.instant_of("arm", 1_000) == 100  # same clock reading: still before the ack
    assert b.instant_of("arm", 1_200) == 110
    assert b.instant_of("arm", 1_600) is None  # its instant's ack has not arrived yet
    assert b.instant_of("other", 0) is None


def test_gate_without_upstream_hands_out_each_instant_on_arrival():
    g = InstantGate()
    assert g.on_clock(10) == "new" and g.ready() == [10]
    assert g.on_clock(10) == "resent" and g.ready() == []
    assert g.on_clock(20) == "new" and g.on_clock(30) == "new" and g.ready() == [20, 30]
    assert g.on_clock(5) == "reset" and g.ready() == [5]


def test_gate_waits_for_upstream_acks_minus_the_input_delay():
    g = InstantGate({"filter": 20, "fsm": 50})
    for t in (100, 110, 120):
        g.on_clock(t)
    assert g.ready() == [] and g.waiting_for() == {"filter", "fsm"}
    g.on_upstream_ack("filter", 85)
    g.on_upstream_ack("fsm", 70)
    assert g.ready() == [100]  # 110 needs the filter at 90
    assert g.waiting_for() == {"filter"}
    assert not g.on_upstream_ack("someone_else", 1000)
    g.on_upstream_ack("filter", 95)
    assert g.ready() == [110]  # 120 needs the filter at 100
    g.on_upstream_ack("filter", 200)
    assert g.ready() == [120] and g.waiting_for() == set()
    g.on_clock(130)
    assert g.ready() == []  # needs the fsm at 80
    assert g.on_clock(130) == "pending"
    g.on_upstream_ack("fsm", 80)
    assert g.ready() == [130]
    assert g.on_clock(130) == "resent"
    with pytest.raises(ValueError, match="delay"):
        InstantGate({"a": 0})


def test_ack_ahead_acks_once_per_half_lead_and_never_more_than_the_lead_ahead():
    ahead = AckAhead(lead_ns=100)
    sent = {ns: ahead.on_instant(ns) for ns in range(0, 400, 10)}
    acks = {ns: until for ns, until in sent.items() if until is not None}
    assert acks == {0: 100, 60: 160, 120: 220, 180: 280, 240: 340, 300: 400, 360: 460}
    latest = -1
    for ns in range(0, 400, 10):
        latest = acks.get(ns, latest)
        assert ns <= latest <= ns + 100


def test_ack_ahead_answers_a_resent_instant_and_a_reset():
    ahead = AckAhead(lead_ns=100)
    assert ahead.on_instant(0) == 100
    assert ahead.on_instant(10) is None
    assert ahead.on_instant(10) == 100  # re-sent: the leader lost the ack, send it again
    assert ahead.on_instant(5) == 105  # time went back (a reset): ack from there
    with pytest.raises(ValueError):
        AckAhead(0)


def test_presence_sees_a_participant_leave_come_back_and_run_out_of_its_window():
    p = Presence(["filter", "planner"], respawn_window_s=30.0)
    assert p.update(0.0, {"filter": ["f1"], "planner": ["p1"], "bystander": ["x"]}) == []
    assert p.update(1.0, {"planner": ["p1"]}) == [PresenceEvent("left", "filter")]
    assert p.update(2.0, {"planner": ["p1"]}) == []  # said once
    assert p.absent == {"filter"} and p.overdue(31.0) == {} and p.overdue(31.5) == {"filter": 30.5}
    assert p.update(5.0, {"filter": ["f2"], "planner": ["p1"]}) == [PresenceEvent("back", "filter", 4.0)]
    assert p.absent == set() and p.overdue(100.0) == {}


def test_presence_takes_a_new_ack_publisher_beside_the_dead_one_for_a_restart():
    p = Presence(["filter"], respawn_window_s=30.0)
    p.update(0.0, {"filter": ["f1"]})
    assert p.update(1.0, {"filter": ["f1", "f2"]}) == [PresenceEvent("replaced", "filter")]
    assert p.update(2.0, {"filter": ["f2"]}) == []  # the dead one forgotten by the graph: nothing new
    assert p.absent == set()
    with pytest.raises(ValueError):
        Presence(["a"], -1.0)


# ---------------------------------------------------------------------- PendingInstants
class _Wall:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _pending(have, wait_s=2.0):
    wall, handled, late = _Wall(), [], []
    queue = PendingInstants(lambda t: t in have, handled.append, wait_s, late.append, wall)
    return queue, wall, handled, late


def test_pending_instants_are_handled_in_order_once_their_inputs_are_in():
    have = {10}
    queue, wall, handled, late = _pending(have)
    for t in (10, 20, 30):
        queue.add(t)
    assert queue.drain() and handled == [10] and queue.done_until == 10 and queue
    have.add(30)  # 30's input came before 20's: 30 still waits behind 20
    assert not queue.drain() and handled == [10]
    have.add(20)
    assert queue.drain() and handled == [10, 20, 30] and queue.done_until == 30 and not queue
    assert late == [] and queue.first == 10


def test_a_pending_instant_goes_on_after_wait_s_with_a_late_call():
    queue, wall, handled, late = _pending(set(), wait_s=2.0)
    queue.add(10)
    queue.add(20)
    assert not queue.drain()
    wall.t = 1.9
    assert not queue.drain() and handled == []
    wall.t = 2.0  # waited 2 s since it began to wait: handled without its input, and said so
    assert queue.drain() and handled == [10] and late == [10]
    # the next one waits its own 2 s, from when it became the oldest
    assert handled == [10] and queue
    wall.t = 3.9
    assert not queue.drain()
    wall.t = 4.0
    assert queue.drain() and handled == [10, 20] and late == [10, 20]
