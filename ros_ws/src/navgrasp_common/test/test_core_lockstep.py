"""The barrier's bookkeeping and the ack-ahead policy, without ROS."""
import pytest

from navgrasp_common.core.lockstep import AckAhead, AckBarrier


def test_barrier_counts_known_acks_up_to_their_stamp():
    b = AckBarrier.of(["a", "b"])
    b.open(100)
    assert not b.ack("a", 99) and not b.ack("z", 100)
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


def test_ack_ahead_acks_once_per_half_lead_and_never_more_than_the_lead_ahead():
    ahead = AckAhead(lead_ns=100)
    sent = {ns: ahead.on_instant(ns) for ns in range(0, 400, 10)}
    acks = {ns: until for ns, until in sent.items() if until is not None}
    assert acks == {0: 100, 60: 160, 120: 220, 180: 280, 240: 340, 300: 400, 360: 460}
    # the leader never waits: each instant is covered by the latest ack sent before it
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
