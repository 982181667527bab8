"""ClockWindow: stray stamps are dropped against /clock; only /clock going back is a reset."""
import pytest

from navgrasp_common.core.clock_window import ClockWindow

S = 1_000_000_000


def test_before_the_first_clock_every_stamp_is_taken():
    w = ClockWindow(5.0)
    assert w.problem(0) is None and w.problem(10_000 * S) is None


def test_stamps_far_from_the_clock_are_dropped_in_one_line():
    w = ClockWindow(5.0)
    assert w.on_clock(100 * S) is False
    assert w.problem(100 * S) is None and w.problem(95 * S) is None and w.problem(105 * S) is None
    past, future = w.problem(10 * S), w.problem(1100 * S)
    assert "-90.000 s from /clock" in past and "dropped" in past
    assert "+1000.000 s from /clock" in future and "\n" not in future


def test_only_the_clock_going_back_is_a_reset():
    w = ClockWindow(5.0)
    w.on_clock(20 * S)
    assert w.on_clock(20 * S) is False  # the leader re-sends an instant's /clock
    assert w.on_clock(21 * S) is False
    assert w.on_clock(1 * S) is True  # a bag loop
    assert w.problem(1 * S) is None


def test_zero_turns_the_check_off_and_negative_is_refused():
    w = ClockWindow(0.0)
    w.on_clock(S)
    assert w.problem(10_000 * S) is None
    with pytest.raises(ValueError):
        ClockWindow(-1.0)
