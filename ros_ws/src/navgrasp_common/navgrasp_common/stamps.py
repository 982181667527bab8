"""Stamps: builtin_interfaces/Time <-> integer nanoseconds (the unit every core uses)."""
from __future__ import annotations

from builtin_interfaces.msg import Time

NS_PER_S = 1_000_000_000


def ns_of(t: Time) -> int:
    """builtin_interfaces/Time as integer nanoseconds."""
    return t.sec * NS_PER_S + t.nanosec


def time_of(ns: int) -> Time:
    """Integer nanoseconds as builtin_interfaces/Time."""
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)
