"""Edge converters of the perception node: sensor_msgs/Image -> numpy arrays.

Each raises :class:`~perception.core.errors.InvalidInputError` with the reason when a
message cannot be read (wrong encoding, size, step or data length).
"""
from __future__ import annotations

import numpy as np
from sensor_msgs.msg import Image

from .core.errors import InvalidInputError


def rgb_of(msg: Image) -> np.ndarray:
    """sensor_msgs/Image rgb8 or bgr8 -> (H, W, 3) uint8 rgb; raises InvalidInputError."""
    if msg.encoding not in ("rgb8", "bgr8"):
        raise InvalidInputError(f"colour image encoding '{msg.encoding}' (need rgb8 or bgr8)")
    rows = _rows(msg, 3)
    img = rows[:, :3 * msg.width].reshape(msg.height, msg.width, 3)
    return np.ascontiguousarray(img[:, :, ::-1] if msg.encoding == "bgr8" else img)


def depth_of(msg: Image) -> np.ndarray:
    """sensor_msgs/Image 32FC1 (m) or 16UC1 (mm, REP 118) -> (H, W) float32 m."""
    if msg.encoding == "32FC1":
        dtype, scale = np.dtype(">f4" if msg.is_bigendian else "<f4"), 1.0
    elif msg.encoding in ("16UC1", "mono16"):
        dtype, scale = np.dtype(">u2" if msg.is_bigendian else "<u2"), 1e-3
    else:
        raise InvalidInputError(f"depth image encoding '{msg.encoding}' (need 32FC1 or 16UC1)")
    rows = _rows(msg, dtype.itemsize)
    d = rows[:, :dtype.itemsize * msg.width].copy().view(dtype).reshape(msg.height, msg.width)
    out = d.astype(np.float32)
    if scale != 1.0:
        out[d == 0] = np.nan  # 0 mm: no reading
        out *= scale
    return out


def _rows(msg: Image, bytes_per_pixel: int) -> np.ndarray:
    if msg.width == 0 or msg.height == 0:
        raise InvalidInputError(f"image of size {msg.width}x{msg.height}")
    if msg.step < bytes_per_pixel * msg.width or len(msg.data) < msg.step * msg.height:
        raise InvalidInputError(f"{msg.encoding} image {msg.width}x{msg.height} with step "
                                f"{msg.step} and {len(msg.data)} bytes of data")
    return np.frombuffer(msg.data, dtype=np.uint8, count=msg.step * msg.height).reshape(msg.height, msg.step)
