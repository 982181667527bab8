"""The node's LaserScan layout check on messages built in memory (no ROS graph)."""
import math

import pytest
from sensor_msgs.msg import LaserScan

from localization.convert import scan_layout_problem


def _scan(n=36, angle_min=0.0, inc=2 * math.pi / 36, angle_max=None):
    amax = angle_min + inc * (n - 1) if angle_max is None else angle_max
    return LaserScan(angle_min=angle_min, angle_max=amax, angle_increment=inc, ranges=[1.0] * n)


def test_the_bridge_layout_is_fine():
    assert scan_layout_problem(_scan()) == ""
    assert scan_layout_problem(_scan(n=1, inc=0.0)) == ""  # one beam needs no increment


@pytest.mark.parametrize("scan, words", [
    (_scan(n=0), "no ranges"),
    (_scan(angle_min=float("nan")), "non-finite"),
    (_scan(inc=float("inf"), angle_max=1.0), "non-finite"),
    (_scan(inc=0.0, angle_max=1.0), "angle_increment is 0"),
    (_scan(angle_max=math.pi), "36 ranges, but angle_min/max/increment give 19 beams"),
])
def test_bad_layouts_are_named(scan, words):
    assert words in scan_layout_problem(scan)
