"""Pairing colour, depth and pose by stamp (FrameSync)."""
import math

import pytest

from perception.core.sync import FrameSync, SyncParams

MS = 1_000_000


def feed(sync, events, with_info=True):
    """Feed the events (each colour image also brings the camera_info of its stamp
    unless ``with_info`` is False); the frames handed out as (stamp, colour, depth, pose)."""
    out = []
    for kind, stamp, value in events:
        if kind == "pose":
            sync.add_pose(stamp, *value)
        else:
            getattr(sync, f"add_{kind}")(stamp, value)
            if kind == "color" and with_info:
                sync.add_info(stamp, "K")
        out += [(f.stamp_ns, f.color, f.depth, f.pose) for f in sync.ready()]
    return out


def test_exact_pose_and_interpolation():
    s = FrameSync()
    got = feed(s, [("color", 100 * MS, "c1"), ("depth", 100 * MS, "d1"), ("pose", 50 * MS, (0.0, 0.0, 3.1)),
                   ("pose", 150 * MS, (1.0, 2.0, -3.1)), ("color", 150 * MS, "c2"), ("depth", 150 * MS, "d2")])
    assert [g[0] for g in got] == [100 * MS, 150 * MS]
    x, y, yaw = got[0][3]
    assert (x, y) == pytest.approx((0.5, 1.0))
    assert abs(math.atan2(math.sin(yaw - math.pi), math.cos(yaw - math.pi))) < 1e-9  # wrapped, not 0
    assert got[1][1:] == ("c2", "d2", (1.0, 2.0, -3.1))


def interleavings(streams):
    """Every merge of the streams that keeps each stream's own order (DDS delivers one
    publisher's messages in order, different publishers' in any order)."""
    if all(not s for s in streams):
        yield []
        return
    for i, s in enumerate(streams):
        if s:
            rest = streams[:i] + [s[1:]] + streams[i + 1:]
            for tail in interleavings(rest):
                yield [s[0]] + tail


def test_any_arrival_order_gives_the_same_pairs():
    events = [("color", 100 * MS, "c1"), ("depth", 100 * MS, "d1"), ("pose", 100 * MS, (1.0, 0.0, 0.0)),
              ("color", 200 * MS, "c2"), ("depth", 200 * MS, "d2"), ("pose", 150 * MS, (1.5, 0.0, 0.0)),
              ("pose", 250 * MS, (2.5, 0.0, 0.0))]
    want = feed(FrameSync(), events)
    assert len(want) == 2
    streams = [[e for e in events if e[0] == kind] for kind in ("color", "depth", "pose")]
    orders = list(interleavings(streams))
    assert len(orders) == math.factorial(7) // (2 * 2 * 6)  # 7! / (2! 2! 3!)
    for order in orders:
        assert feed(FrameSync(), order) == want


def test_a_frame_older_than_one_handed_out_is_dropped_as_late():
    s = FrameSync()
    got = feed(s, [("pose", 100 * MS, (0, 0, 0)), ("pose", 200 * MS, (0, 0, 0)), ("color", 200 * MS, "c2"),
                   ("depth", 200 * MS, "d2"), ("color", 100 * MS, "c1"), ("depth", 100 * MS, "d1")])
    assert [g[0] for g in got] == [200 * MS]
    assert s.dropped == [(100 * MS, "late: a newer frame was already handled")]


def test_frames_leave_in_stamp_order_and_wait_for_their_pose():
    s = FrameSync()
    assert feed(s, [("color", 200 * MS, "c2"), ("depth", 200 * MS, "d2"), ("color", 100 * MS, "c1"),
                    ("depth", 100 * MS, "d1"), ("pose", 100 * MS, (0, 0, 0))]) \
        == [(100 * MS, "c1", "d1", (0, 0, 0))]
    assert [g[0] for g in feed(s, [("pose", 200 * MS, (0, 0, 0))])] == [200 * MS]


def test_unpairable_frames_are_dropped_with_a_reason():
    s = FrameSync(SyncParams(max_pose_gap_s=0.1, max_pending_frames=2))
    feed(s, [("pose", 0, (0, 0, 0)), ("pose", 500 * MS, (0, 0, 0)),
             ("color", 200 * MS, "c"), ("depth", 200 * MS, "d")])
    assert s.dropped == [(200 * MS, "poses around it 0.50 s apart")]
    s.dropped.clear()
    feed(s, [("color", 600 * MS, "c"), ("color", 700 * MS, "c"), ("color", 800 * MS, "c")])
    assert s.dropped == [(600 * MS, "depth image never came")]
    s.dropped.clear()
    feed(s, [("depth", 900 * MS, "d"), ("depth", 1000 * MS, "d")], with_info=False)
    assert s.dropped == [(700 * MS, "depth image never came"), (800 * MS, "depth image never came")]
    s.dropped.clear()
    feed(s, [("depth", 1100 * MS, "d")], with_info=False)
    assert s.dropped == [(900 * MS, "colour image and camera_info never came")]


def test_incomplete_frames_older_than_a_handed_out_one_are_dropped():
    s = FrameSync()
    got = feed(s, [("pose", 100 * MS, (0, 0, 0)), ("pose", 200 * MS, (0, 0, 0)),
                   ("color", 100 * MS, "c1"), ("color", 200 * MS, "c2"), ("depth", 200 * MS, "d2")])
    assert [g[0] for g in got] == [200 * MS]
    assert s.dropped == [(100 * MS, "depth image never came")]


def test_a_frame_waits_for_the_camera_info_of_its_stamp():
    s = FrameSync()
    assert feed(s, [("pose", 100 * MS, (0, 0, 0)), ("color", 100 * MS, "c"), ("depth", 100 * MS, "d")],
                with_info=False) == []
    s.add_info(100 * MS, "K")
    (frame,) = s.ready()
    assert (frame.stamp_ns, frame.info) == (100 * MS, "K")


def test_time_going_back_forgets_everything():
    s = FrameSync()
    feed(s, [("pose", 5000 * MS, (1, 1, 1)), ("color", 5000 * MS, "c")])
    feed(s, [("color", 100 * MS, "c"), ("depth", 100 * MS, "d")])
    assert s.resets == 1
    assert feed(s, [("pose", 100 * MS, (0, 0, 0))]) == [(100 * MS, "c", "d", (0, 0, 0))]


def test_old_poses_are_forgotten():
    s = FrameSync(SyncParams(pose_history_s=1.0))
    for i in range(40):
        s.add_pose(i * 100 * MS, i, 0, 0)
    assert s.pose_at(1000 * MS) == (None, "older than every pose kept")
    assert s.pose_at(3500 * MS)[0] == (35, 0, 0)


def test_an_image_arriving_after_the_next_frames_info_is_no_time_jump():
    """Measured in the node test: the 1 s colour image came after the 2 s camera_info."""
    s = FrameSync()
    s.add_depth(1000 * MS, "d1")
    s.add_info(1000 * MS, "K")
    s.add_pose(1000 * MS, 0, 0, 0)
    s.add_info(2000 * MS, "K")
    s.add_color(1000 * MS, "c1")
    assert s.resets == 0
    assert [f.stamp_ns for f in s.ready()] == [1000 * MS]
