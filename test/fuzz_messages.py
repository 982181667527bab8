"""Hypothesis strategies for any ROS message type, built from its rosidl slot types, and
biased to what breaks nodes: NaN, inf, huge and tiny numbers, lengths that do not match,
stamps far from the clock, unknown frames and joint names, hostile text (deep nesting,
valid documents truncated or corrupted), images whose size disagrees with their data,
and serialized bytes that are not the message at all.

Used by ``test_fuzz_nodes.py``; no ROS graph here, only message classes.
"""
from __future__ import annotations

import importlib
import math
import re
from typing import Dict, Sequence

import numpy as np
from hypothesis import strategies as st
from rosidl_parser.definition import (Array, BasicType, BoundedSequence, BoundedString, NamespacedType,
                                      UnboundedSequence, UnboundedString)

FUZZ_NOW_S = 1000  # the stamps drawn "near now" are near this sim second
FRAMES = ["map", "", "base_link", "odom", "lidar_link", "imu_link", "rgbd_camera_optical_frame", "world"]
NAMES = ["FL", "FR", "BL", "BR", "lift_joint", "arm_base_joint", "shoulder_joint", "elbow_joint",
         "wrist_pitch_joint", "wrist_roll_joint", "left_finger_joint", "right_finger_joint", "", "x" * 300]
SPECIAL_FLOATS = [0.0, -0.0, 1.0, -1.0, 0.04, 0.3, 5.0, 1e9, -1e9, 1e308, -1e308, 5e-324, math.nan,
                  math.inf, -math.inf]
SPECIAL_FLOAT32 = [0.0, -0.0, 1.0, -1.0, 0.3, 5.0, 1e9, 3.4e38, -3.4e38, 1e-45, math.nan, math.inf,
                   -math.inf]
HOSTILE_TEXT = ["", " ", "null", "[]", "{}", "{", "[" * 10_000, '{"a": ' * 5_000, "0" * 5_000, '"x"',
                '{"state": "active", "stamp": 1e999}', '{"state": ["x"], "stamp": [1]}',
                '{"command": {"a": 1}, "stamp": -5}', "<robot", "<robot/>", "<robot><joint/></robot>",
                "<a>" * 2_000, "<?xml version='1.0'?><!DOCTYPE r [<!ENTITY a 'aaaaaaaa'>]><robot>&a;</robot>",
                "\x00\x01\x02", "é" * 100]
INT_RANGES = {"int8": (-2 ** 7, 2 ** 7 - 1), "uint8": (0, 2 ** 8 - 1), "int16": (-2 ** 15, 2 ** 15 - 1),
              "uint16": (0, 2 ** 16 - 1), "int32": (-2 ** 31, 2 ** 31 - 1), "uint32": (0, 2 ** 32 - 1),
              "int64": (-2 ** 63, 2 ** 63 - 1), "uint64": (0, 2 ** 64 - 1), "octet": (0, 255), "char": (0, 255)}
MAX_SEQUENCE = 40  # elements of a drawn sequence of numbers or strings
MAX_NESTED = 4  # elements of a drawn sequence of messages (marker arrays, trajectory points)


def message_class(ns_type: NamespacedType):
    return getattr(importlib.import_module(".".join(ns_type.namespaces)), ns_type.name)


def _floats(width: int):
    special = SPECIAL_FLOAT32 if width == 32 else SPECIAL_FLOATS
    return st.one_of(st.sampled_from(special), st.floats(-10.0, 10.0, width=width),
                     st.floats(allow_nan=True, allow_infinity=True, width=width))


def _basic(typename: str):
    if typename in ("double", "long double"):
        return _floats(64)
    if typename == "float":
        return _floats(32)
    if typename == "boolean":
        return st.booleans()
    lo, hi = INT_RANGES[typename]
    return st.one_of(st.sampled_from(sorted({lo, hi, 0, 1, min(hi, 320), min(hi, 240)})), st.integers(lo, hi))


def text(valid: Sequence[str] = ()):
    """Hostile text; with ``valid`` documents also those documents truncated, with a number
    made absurd or an element removed."""
    options = [st.sampled_from(HOSTILE_TEXT), st.text(max_size=200), st.sampled_from(FRAMES + NAMES)]
    if valid:
        options += [st.sampled_from(list(valid)), st.builds(_mutate, st.sampled_from(list(valid)),
                                                               st.integers(0, 2 ** 32), st.integers(0, 3))]
    return st.one_of(*options)


def _mutate(doc: str, where: int, how: int) -> str:
    if how == 0:  # truncated
        return doc[: where % (len(doc) + 1)]
    numbers = list(re.finditer(r"-?\d+(\.\d+)?(e-?\d+)?", doc))
    if how == 1 and numbers:  # one number made absurd
        m = numbers[where % len(numbers)]
        bad = ("1e999", "NaN", "-1", "1" + "0" * 400, "true", "[]")[where % 6]
        return doc[: m.start()] + bad + doc[m.end():]
    tags = list(re.finditer(r"<(parent|child|origin|axis|limit)[^>]*/>|\"[a-z_]+\": ", doc))
    if how == 2 and tags:  # an element or a key removed
        m = tags[where % len(tags)]
        return doc[: m.start()] + doc[m.end():]
    return doc * 2  # two documents in one


def _time():
    near = st.builds(lambda s, n: (s, n), st.integers(FUZZ_NOW_S - 2, FUZZ_NOW_S + 2), st.integers(0, 999_999_999))
    wild = st.tuples(st.integers(-2 ** 31, 2 ** 31 - 1), st.integers(0, 2 ** 32 - 1))
    return st.one_of(near, near, wild, st.just((0, 0)))


def _image(cls):
    """An Image: sizes that match their data or not, any encoding; the bytes from a seed."""
    @st.composite
    def draw(draw_):
        msg = cls()
        sec, nsec = draw_(_time())
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
        msg.header.frame_id = draw_(st.sampled_from(FRAMES))
        msg.height, msg.width = draw_(st.sampled_from([(240, 320), (0, 0), (1, 1), (480, 640), (240, 321)]))
        msg.encoding = draw_(st.sampled_from(["rgb8", "32FC1", "bgr8", "mono8", "16UC1", "", "rgba8"]))
        bpp = {"rgb8": 3, "bgr8": 3, "32FC1": 4, "mono8": 1, "16UC1": 2, "rgba8": 4}.get(msg.encoding, 1)
        msg.is_bigendian = draw_(st.sampled_from([0, 0, 1]))
        msg.step = draw_(st.sampled_from([msg.width * bpp, 0, msg.width * bpp + 1, 2 ** 32 - 1]))
        size = draw_(st.sampled_from([msg.height * msg.step, 0, 7, msg.height * msg.width * bpp // 2]))
        size = min(size, 640 * 480 * 4)
        seed = draw_(st.integers(0, 2 ** 32 - 1))
        rng = np.random.default_rng(seed)
        if msg.encoding == "32FC1" and size % 4 == 0 and draw_(st.booleans()):  # plausible depths, some NaN
            depth = rng.uniform(0.1, 6.0, size // 4).astype("<f4")
            depth[rng.random(depth.size) < 0.1] = np.nan
            data = depth.tobytes()
        else:
            data = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        msg.data = data
        return msg
    return draw()


def message(cls, texts: Dict[str, Sequence[str]] = None, depth: int = 0):
    """A strategy of ``cls`` messages; ``texts``: field name -> valid documents to mutate
    (for std_msgs/String's ``data``)."""
    texts = texts or {}
    full = f"{cls.__module__.split('.')[0]}/{cls.__name__}"
    if full == "sensor_msgs/Image":
        return _image(cls)
    if full == "builtin_interfaces/Time":
        return st.builds(lambda sn: cls(sec=sn[0], nanosec=sn[1]), _time())
    fields = list(cls.get_fields_and_field_types())
    strategies = {}
    for name, slot in zip(fields, cls.SLOT_TYPES):
        strategies[name] = _field(slot, name, texts, depth)

    @st.composite
    def draw(draw_):
        msg = cls()
        for name, strategy in strategies.items():
            setattr(msg, name, draw_(strategy))
        return msg
    return draw()


def _field(slot, name: str, texts, depth: int):
    if isinstance(slot, BasicType):
        return _basic(slot.typename)
    if isinstance(slot, (UnboundedString, BoundedString)):
        if name == "frame_id":
            return st.one_of(st.sampled_from(FRAMES), st.text(max_size=20))
        return text(texts.get(name, ()))
    if isinstance(slot, NamespacedType):
        return message(message_class(slot), texts, depth + 1)
    if isinstance(slot, (Array, BoundedSequence, UnboundedSequence)):
        inner = slot.value_type
        if isinstance(slot, Array):
            sizes = st.just(slot.size)
        else:
            top = slot.maximum_size if isinstance(slot, BoundedSequence) else MAX_SEQUENCE
            sizes = st.one_of(st.integers(0, min(top, MAX_SEQUENCE)), st.sampled_from([0, 1, 4, 5, 36]))
        if isinstance(inner, NamespacedType):
            if depth >= 2:
                return st.just([])
            element = message(message_class(inner), texts, depth + 1)
            return st.lists(element, max_size=0 if isinstance(slot, Array) else MAX_NESTED) if not \
                isinstance(slot, Array) else st.lists(element, min_size=slot.size, max_size=slot.size)
        if isinstance(inner, (UnboundedString, BoundedString)):
            element = st.one_of(st.sampled_from(NAMES), st.text(max_size=20))
            return sizes.flatmap(lambda n: st.lists(element, min_size=n, max_size=n))
        return st.builds(_numbers, st.just(inner.typename), sizes, st.integers(0, 2 ** 32 - 1),
                         st.integers(0, 3))
    raise TypeError(f"no strategy for {slot!r} ({name})")


def _numbers(typename: str, n: int, seed: int, mode: int) -> list:
    """``n`` numbers of a basic type from a seed (hypothesis draws the seed, numpy the
    values: drawing each element through hypothesis is 100 times slower). ``mode``: 0
    plausible, 1 specials, 2 mixed, 3 one special among plausible ones."""
    rng = np.random.default_rng(seed)
    if typename == "boolean":
        return [bool(v) for v in rng.integers(0, 2, n)]
    if typename in INT_RANGES:
        lo, hi = INT_RANGES[typename]
        if mode == 1:
            return [int(v) for v in rng.choice([lo, hi, 0], n)]
        return [int(v) for v in rng.integers(max(lo, -1000), min(hi, 1000) + 1, n)]
    special = np.array(SPECIAL_FLOAT32 if typename == "float" else SPECIAL_FLOATS)
    values = rng.uniform(-6.0, 6.0, n)
    if mode == 1:
        values = rng.choice(special, n)
    elif mode == 2:
        pick = rng.random(n) < 0.5
        values[pick] = rng.choice(special, int(pick.sum()))
    elif mode == 3 and n:
        values[rng.integers(0, n)] = rng.choice(special)
    if typename == "float":
        values = values.astype(np.float32)
    return [float(v) for v in values]


def garbage():
    """Serialized bytes that are not the message: a CDR header and random bytes."""
    return st.builds(lambda body: b"\x00\x01\x00\x00" + body, st.binary(max_size=200))
