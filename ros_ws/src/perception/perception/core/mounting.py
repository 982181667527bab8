"""Where the camera sits on the robot: ``T_base_optical`` from the URDF or from parameters.

The camera is bolted to the chassis, so base_link -> camera optical frame is a chain of
*fixed* joints. :func:`fixed_chain_transform` walks the URDF (``/robot_description``)
from a frame up to ``base_link`` and composes the joint origins; it refuses a chain
with a moving joint, where the mounting would depend on joint positions.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import Dict, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import rpy_matrix
from navgrasp_common.core.text_input import guarded_parse

from .errors import InvalidInputError
from .geometry import make_transform

MAX_CHAIN = 64  # joints walked before a URDF is taken as cyclic


def transform_from_xyz_rpy(xyz: Sequence[float], rpy: Sequence[float]) -> np.ndarray:
    """4x4 transform of a URDF origin (xyz m, rpy rad)."""
    if len(xyz) != 3 or len(rpy) != 3:
        raise InvalidInputError(f"xyz and rpy need 3 values each, got {list(xyz)} and {list(rpy)}")
    if not all(math.isfinite(v) for v in (*xyz, *rpy)):
        raise InvalidInputError(f"non-finite mounting xyz {list(xyz)} rpy {list(rpy)}")
    return make_transform(rpy_matrix(*rpy), xyz)


def _floats(text: str, what: str) -> Tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in text.split())
    except ValueError as exc:
        raise InvalidInputError(f"URDF: bad {what} '{text}'") from exc
    if len(vals) != 3:
        raise InvalidInputError(f"URDF: {what} '{text}' needs 3 numbers")
    return vals


def fixed_chain_transform(urdf: str, base: str, frame: str) -> np.ndarray:
    """``T_base_frame`` from the URDF text (read through navgrasp_common's guarded entry
    point); raises :class:`InvalidInputError`, one line, when the text is not a URDF,
    ``frame`` is not connected to ``base``, a joint on the way is not fixed or lacks its
    parent, or anything else in it is malformed."""
    return guarded_parse(urdf, "robot description", lambda text: _chain(ET.fromstring(text), base, frame),
                         error=InvalidInputError)


def _chain(root: ET.Element, base: str, frame: str) -> np.ndarray:
    if root.tag != "robot":
        raise InvalidInputError(f"robot description root is <{root.tag}>, not <robot>")
    parent_joint: Dict[str, ET.Element] = {}
    for joint in root.iter("joint"):
        child = joint.find("child")
        if child is not None and child.get("link"):
            parent_joint[child.get("link")] = joint
    T = np.eye(4)
    link = frame
    for _ in range(MAX_CHAIN):
        if link == base:
            return T
        joint = parent_joint.get(link)
        if joint is None:
            raise InvalidInputError(f"robot description: no joint leads to '{link}' "
                                    f"(from '{frame}' up to '{base}')")
        if joint.get("type") != "fixed":
            raise InvalidInputError(f"robot description: joint '{joint.get('name')}' between "
                                    f"'{base}' and '{frame}' is {joint.get('type')}, not fixed")
        origin = joint.find("origin")
        xyz = _floats(origin.get("xyz", "0 0 0"), "xyz") if origin is not None else (0, 0, 0)
        rpy = _floats(origin.get("rpy", "0 0 0"), "rpy") if origin is not None else (0, 0, 0)
        T = transform_from_xyz_rpy(xyz, rpy) @ T
        parent = joint.find("parent")
        if parent is None or not parent.get("link"):
            raise InvalidInputError(f"robot description: joint '{joint.get('name')}' has no <parent link=...>")
        link = parent.get("link")
    raise InvalidInputError(f"robot description: no way from '{frame}' to '{base}' "
                            f"within {MAX_CHAIN} joints")


__all__ = ["fixed_chain_transform", "rpy_matrix", "transform_from_xyz_rpy"]
