"""Pairing colour, depth and camera_info by stamp and finding the robot's pose at each frame.

:class:`FrameSync` takes colour images, depth images, camera infos (as image_transport's
camera subscriber, an image goes with the camera_info of its own stamp) and poses
(map -> base_link, from the localization) in whatever order they arrive and hands out
complete frames in stamp order, each with the pose at its stamp: the pose of that stamp, or interpolated
between the two poses around it. A frame waits for a pose at or after its stamp, so
live runs and bag replays pair the same frames with the same poses whatever the
arrival order, given that each topic's own messages arrive in stamp order (as DDS
delivers one publisher's messages). Frames that cannot be paired, or that arrive after a
newer frame was handed out, are dropped with a reason.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple


LATE = "late: a newer frame was already handled"
PARTS = ("color", "depth", "info")
PART_NAMES = {"color": "colour image", "depth": "depth image", "info": "camera_info"}


@dataclass(frozen=True)
class SyncParams:
    max_pose_gap_s: float = 0.25  # poses around a frame further apart than this: no pose (s)
    max_pending_frames: int = 5  # frames waiting for a pose; older ones are dropped (count)
    pose_history_s: float = 2.0  # poses kept this long behind the newest (s)
    late_tolerance_s: float = 0.5  # an input this much older than the newest means time went back (s)


@dataclass
class Frame:
    stamp_ns: int
    color: Any = None
    depth: Any = None
    info: Any = None
    pose: Optional[Tuple[float, float, float]] = None  # (x m, y m, yaw rad) at the stamp

    @property
    def missing(self) -> List[str]:
        return [name for name in PARTS if getattr(self, name) is None]

    @property
    def complete(self) -> bool:
        return not self.missing


@dataclass
class FrameSync:
    params: SyncParams = field(default_factory=SyncParams)

    def __post_init__(self) -> None:
        self._pose_stamps: List[int] = []
        self._poses: List[Tuple[float, float, float]] = []
        self._frames: Dict[int, Frame] = {}
        self._newest: Dict[str, int] = {}  # per input: its newest stamp
        self.handed_ns = -1  # stamp of the newest frame handed out
        self.dropped: List[Tuple[int, str]] = []  # (stamp ns, reason), for the caller to report
        self.resets = 0
        # an input far older than its newest means time went back while nothing better
        # tells; a node that hears /clock sets this False (only /clock going back resets)
        self.resets_on_stamps = True

    # ------------------------------------------------------------------ inputs
    def add_color(self, stamp_ns: int, image: Any) -> None:
        self._add_image(stamp_ns, "color", image)

    def add_depth(self, stamp_ns: int, image: Any) -> None:
        self._add_image(stamp_ns, "depth", image)

    def add_info(self, stamp_ns: int, info: Any) -> None:
        self._add_image(stamp_ns, "info", info)

    def add_pose(self, stamp_ns: int, x: float, y: float, yaw: float) -> None:
        self._note_time(stamp_ns, "pose")
        i = bisect.bisect_left(self._pose_stamps, stamp_ns)
        if i < len(self._pose_stamps) and self._pose_stamps[i] == stamp_ns:
            self._poses[i] = (x, y, yaw)
        else:
            self._pose_stamps.insert(i, stamp_ns)
            self._poses.insert(i, (x, y, yaw))
        keep_from = bisect.bisect_left(self._pose_stamps,
                                       self._pose_stamps[-1] - int(self.params.pose_history_s * 1e9))
        del self._pose_stamps[:keep_from], self._poses[:keep_from]

    def _add_image(self, stamp_ns: int, kind: str, image: Any) -> None:
        self._note_time(stamp_ns, kind)
        if stamp_ns <= self.handed_ns:
            if (stamp_ns, LATE) not in self.dropped[-1:]:
                self.dropped.append((stamp_ns, LATE))
            return
        frame = self._frames.setdefault(stamp_ns, Frame(stamp_ns))
        setattr(frame, kind, image)
        while len(self._frames) > self.params.max_pending_frames:
            oldest = min(self._frames)
            old = self._frames.pop(oldest)
            self.dropped.append((oldest, "no pose in time" if old.complete else
                                 " and ".join(PART_NAMES[m] for m in old.missing) + " never came"))

    def _note_time(self, stamp_ns: int, kind: str) -> None:
        """Track each input's newest stamp. One publisher's messages arrive in order, so
        an input far older than the same input's newest means time went back (a bag
        loop): everything is forgotten and this input starts afresh. (Across inputs a
        large image may simply arrive after the next frame's camera_info.)"""
        if self.resets_on_stamps and stamp_ns < self._newest.get(kind, -1) - int(self.params.late_tolerance_s * 1e9):
            self.reset()
            self.resets += 1
        self._newest[kind] = max(self._newest.get(kind, -1), stamp_ns)

    def reset(self) -> None:
        self._pose_stamps.clear()
        self._poses.clear()
        self._frames.clear()
        self._newest.clear()
        self.handed_ns = -1

    # ------------------------------------------------------------------ outputs
    def oldest_pending(self) -> Optional[int]:
        """Stamp (ns) of the oldest complete frame not handed out yet: one waiting for its
        pose (None: none is)."""
        complete = [s for s, f in self._frames.items() if f.complete]
        return min(complete) if complete else None

    def pose_at(self, stamp_ns: int) -> Tuple[Optional[Tuple[float, float, float]], str]:
        """(pose, '') at the stamp; (None, 'wait') when no pose at or after it yet;
        (None, reason) when there never will be one."""
        stamps = self._pose_stamps
        i = bisect.bisect_left(stamps, stamp_ns)
        if i < len(stamps) and stamps[i] == stamp_ns:
            return self._poses[i], ""
        if i == len(stamps):
            return None, "wait"
        if i == 0:
            return None, "older than every pose kept"
        t0, t1 = stamps[i - 1], stamps[i]
        if t1 - t0 > self.params.max_pose_gap_s * 1e9:
            return None, f"poses around it {1e-9 * (t1 - t0):.2f} s apart"
        a = (stamp_ns - t0) / (t1 - t0)
        (x0, y0, w0), (x1, y1, w1) = self._poses[i - 1], self._poses[i]
        dw = math.atan2(math.sin(w1 - w0), math.cos(w1 - w0))
        return (x0 + a * (x1 - x0), y0 + a * (y1 - y0), w0 + a * dw), ""

    def ready(self) -> List[Frame]:
        """Complete frames whose pose is known, oldest first (each handed out once).
        A complete frame waiting for a pose holds back the newer ones, so frames always
        leave in stamp order; incomplete frames older than one handed out can never
        leave and are dropped with what they lack."""
        out: List[Frame] = []
        for stamp in sorted(self._frames):
            frame = self._frames[stamp]
            if not frame.complete:
                continue
            pose, why = self.pose_at(stamp)
            if why == "wait":
                break
            del self._frames[stamp]
            if pose is None:
                self.dropped.append((stamp, why))
                continue
            frame.pose = pose
            self.handed_ns = stamp
            out.append(frame)
        for stamp in sorted(k for k in self._frames if k < self.handed_ns):
            old = self._frames.pop(stamp)
            self.dropped.append((stamp, " and ".join(PART_NAMES[m] for m in old.missing) + " never came"))
        return out


__all__ = ["Frame", "FrameSync", "SyncParams"]
