"""Fields read straight from serialized CDR bytes (raw subscriptions), pure Python.

A node that takes a topic raw (``create_subscription(..., raw=True)``) gets the
serialized little- or big-endian CDR: a 4-byte encapsulation header, then the fields with
CDR alignment (relative to the body). Building the Python message costs more than a node
uses of it when it needs only a few fields of a frequent message (the particle filter's
/imu at 100 Hz and /joint_states at 50 Hz), or only the header (the observer counting
topics). :class:`CdrReader` walks the fields in order; the functions below read what
those nodes need. Bytes that are not the expected message raise :class:`CdrError`.
"""
from __future__ import annotations

import struct
from typing import List, Tuple

ENCAPSULATION = 4  # bytes of representation header before the CDR body


class CdrError(ValueError):
    """The bytes are not the expected message."""


class CdrReader:
    """Reads a CDR body field by field, from its start; every read is aligned and
    bounds-checked."""

    def __init__(self, data: bytes) -> None:
        if len(data) < ENCAPSULATION + 8:
            raise CdrError(f"{len(data)} bytes is too short for a stamped message")
        kind = data[1]
        if kind not in (0, 1):
            raise CdrError(f"unknown CDR representation {data[:2].hex()}")
        self.data = memoryview(data)
        self.e = "<" if kind == 1 else ">"
        self.pos = 0  # offset within the CDR body (alignment is relative to it)

    def align(self, n: int) -> None:
        """Skip to the next multiple of ``n`` bytes of the body."""
        self.pos += (-self.pos) % n

    def take(self, fmt: str, size: int, count: int = 1) -> tuple:
        """``count`` values of struct format ``fmt`` (``size`` bytes each), aligned to ``size``."""
        self.align(size)
        start = ENCAPSULATION + self.pos
        end = start + size * count
        if end > len(self.data):
            raise CdrError("message ends early")
        self.pos += size * count
        return struct.unpack_from(f"{self.e}{count}{fmt}", self.data, start)

    def string(self) -> bytes:
        """A CDR string (uint32 length including the NUL, then the characters)."""
        (n,) = self.take("I", 4)
        start = ENCAPSULATION + self.pos
        if start + n > len(self.data):
            raise CdrError("string runs past the message")
        self.pos += n
        return bytes(self.data[start:start + max(0, n - 1)])  # without the terminating NUL

    def header_stamp_ns(self) -> int:
        """A std_msgs/Header's stamp in integer ns; its frame_id is skipped."""
        sec, nanosec = self.take("i", 4)[0], self.take("I", 4)[0]
        self.string()  # frame_id
        return sec * 1_000_000_000 + nanosec

    def doubles(self) -> Tuple[float, ...]:
        """A float64 sequence (uint32 length, then the values)."""
        (n,) = self.take("I", 4)
        return self.take("d", 8, n) if n else ()


def imu_gyro_z(data: bytes) -> Tuple[int, float]:
    """(stamp ns, angular_velocity.z) of a serialized sensor_msgs/Imu."""
    r = CdrReader(data)
    stamp = r.header_stamp_ns()
    r.take("d", 8, 4 + 9)  # orientation, orientation_covariance
    return stamp, r.take("d", 8, 3)[2]


def imu_linear_acceleration(data: bytes) -> Tuple[float, float, float]:
    """linear_acceleration (m/s^2) of a serialized sensor_msgs/Imu whose header
    :func:`imu_gyro_z` has read: after the header's frame_id (aligned to
    8 bytes) come 25 doubles (orientation, its covariance, angular_velocity, its
    covariance), then the acceleration."""
    endian = "<" if data[1] == 1 else ">"
    (n,) = struct.unpack_from(f"{endian}I", data, ENCAPSULATION + 8)  # after sec, nanosec
    body = 8 + 4 + n
    start = ENCAPSULATION + body + (-body) % 8 + 25 * 8
    if start + 24 > len(data):
        raise CdrError("message ends early")
    return struct.unpack_from(f"{endian}3d", data, start)


def joint_state(data: bytes) -> Tuple[int, List[bytes], Tuple[float, ...]]:
    """(stamp ns, names, velocities) of a serialized sensor_msgs/JointState."""
    r = CdrReader(data)
    stamp = r.header_stamp_ns()
    (n,) = r.take("I", 4)
    names = [r.string() for _ in range(n)]
    r.doubles()  # position
    return stamp, names, r.doubles()


def header_frame_id(data: bytes) -> str:
    """frame_id of a serialized message that starts with a std_msgs/Header (UTF-8; an
    undecodable byte becomes U+FFFD)."""
    r = CdrReader(data)
    r.take("i", 4)  # stamp.sec
    r.take("I", 4)  # stamp.nanosec
    return r.string().decode("utf-8", "replace")


def stamped_position(data: bytes, child_frame: bool = False) -> Tuple[int, str, Tuple[float, float, float]]:
    """(stamp ns, frame_id, position x y z) of a serialized message that starts with a
    std_msgs/Header followed by a pose (geometry_msgs/PoseStamped,
    PoseWithCovarianceStamped); ``child_frame``: a string comes between them
    (nav_msgs/Odometry's child_frame_id)."""
    r = CdrReader(data)
    sec, nanosec = r.take("i", 4)[0], r.take("I", 4)[0]
    frame = r.string().decode("utf-8", "replace")
    if child_frame:
        r.string()
    return sec * 1_000_000_000 + nanosec, frame, r.take("d", 8, 3)


def clock_ns(data: bytes) -> int:
    """The stamp (integer ns) of a serialized rosgraph_msgs/Clock."""
    r = CdrReader(data)
    sec, nanosec = r.take("i", 4)[0], r.take("I", 4)[0]
    return sec * 1_000_000_000 + nanosec
