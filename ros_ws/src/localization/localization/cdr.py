"""The few fields the filter needs, read straight from CDR bytes (raw subscriptions).

/imu (100 Hz) and /joint_states (50 Hz) are most of the node's messages; building the
Python message (three 9-element covariance arrays, name lists) costs more than the
filter uses of them. These readers take the serialized little- or big-endian CDR of
sensor_msgs/Imu and sensor_msgs/JointState (encapsulation header, then the fields with
CDR alignment) and return only the stamp and the values read.
"""
from __future__ import annotations

import struct
from typing import List, Tuple

ENCAPSULATION = 4  # bytes of representation header before the CDR body


class CdrError(ValueError):
    """The bytes are not the expected message."""


class _Reader:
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
        self.pos += (-self.pos) % n

    def take(self, fmt: str, size: int, count: int = 1):
        self.align(size)
        start = ENCAPSULATION + self.pos
        end = start + size * count
        if end > len(self.data):
            raise CdrError("message ends early")
        self.pos += size * count
        return struct.unpack_from(f"{self.e}{count}{fmt}", self.data, start)

    def string(self) -> bytes:
        (n,) = self.take("I", 4)
        start = ENCAPSULATION + self.pos
        if start + n > len(self.data):
            raise CdrError("string runs past the message")
        self.pos += n
        return bytes(self.data[start:start + max(0, n - 1)])  # without the terminating NUL

    def header_stamp_ns(self) -> int:
        sec, nanosec = self.take("i", 4)[0], self.take("I", 4)[0]
        self.string()  # frame_id
        return sec * 1_000_000_000 + nanosec

    def doubles(self) -> Tuple[float, ...]:
        (n,) = self.take("I", 4)
        return self.take("d", 8, n) if n else ()


def imu_gyro_z(data: bytes) -> Tuple[int, float]:
    """(stamp ns, angular_velocity.z) of a serialized sensor_msgs/Imu."""
    r = _Reader(data)
    stamp = r.header_stamp_ns()
    r.take("d", 8, 4 + 9)  # orientation, orientation_covariance
    return stamp, r.take("d", 8, 3)[2]


def joint_state(data: bytes) -> Tuple[int, List[bytes], Tuple[float, ...]]:
    """(stamp ns, names, velocities) of a serialized sensor_msgs/JointState."""
    r = _Reader(data)
    stamp = r.header_stamp_ns()
    (n,) = r.take("I", 4)
    names = [r.string() for _ in range(n)]
    r.doubles()  # position
    return stamp, names, r.doubles()
