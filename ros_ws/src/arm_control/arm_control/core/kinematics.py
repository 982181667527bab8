"""The robot's kinematic tree from URDF text (what /robot_description carries), in numpy.

Pure Python + numpy (the package must not need the simulator). :func:`parse_urdf` reads
every joint (origin xyz/rpy, axis, type, limits) and every link's collision primitives
(box, cylinder, sphere). :class:`KinematicChain` is the tree rooted at ``base_link`` with
the actuated chain from ``base_link`` to the tool centre point (``gripper_grasp_link``,
midway between the finger pads): forward kinematics of every link frame, single or
batched over configurations, the TCP pose, the geometric Jacobian, and the finger joints
and opening of the gripper.

Conventions: homogeneous transforms are 4 x 4 arrays (``T_parent_child``); a joint's
frame is its child link's frame (URDF); revolute joints rotate about their unit axis in
that frame, prismatic ones translate along it; rpy is fixed-axis roll, pitch, yaw
(R = Rz(yaw) Ry(pitch) Rx(roll)). Units: m, rad, N, N m.

A malformed URDF (not XML, a joint without a parent, a missing link or joint, a chain
that does not reach the TCP) raises :class:`UrdfError`, one line naming what is missing.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import rpy_matrix
from navgrasp_common.core.robot_names import TCP_LINK
from navgrasp_common.core.text_input import guarded_parse

BASE_LINK = "base_link"
MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
JOINT_TYPES = MOVABLE_TYPES + ("fixed",)
AXIS_MIN_NORM = 1e-9  # an axis shorter than this has no direction
MAX_URDF_CHARS = 1 << 22  # a robot description is tens of kB; refuse anything absurdly large


class UrdfError(ValueError):
    """The URDF text lacks something the chain needs, or is malformed (one line)."""


@dataclass(frozen=True)
class JointSpec:
    """One URDF joint. Limits of a continuous joint are (-inf, inf); a fixed joint has none."""
    name: str
    kind: str  # revolute | continuous | prismatic | fixed
    parent: str
    child: str
    origin: np.ndarray = field(compare=False, repr=False)  # 4 x 4, T_parent_child at q = 0
    axis: np.ndarray = field(compare=False, repr=False)  # (3,) unit, in the child frame
    lower: float = -math.inf  # rad or m
    upper: float = math.inf  # rad or m
    effort: float = math.inf  # N m or N
    velocity: float = math.inf  # rad/s or m/s

    @property
    def movable(self) -> bool:
        return self.kind in MOVABLE_TYPES


@dataclass(frozen=True)
class Primitive:
    """A collision (or visual) solid in its link's frame."""
    link: str
    kind: str  # box | cylinder | sphere
    size: Tuple[float, ...]  # box: full extents (x, y, z); cylinder: (radius, length); sphere: (radius,)
    origin: np.ndarray = field(compare=False, repr=False)  # 4 x 4, T_link_shape


@dataclass(frozen=True)
class UrdfModel:
    """Everything :func:`parse_urdf` read: links, joints, collision and visual solids."""
    name: str
    links: Tuple[str, ...]
    joints: Tuple[JointSpec, ...]
    collisions: Tuple[Primitive, ...]
    visuals: Tuple[Primitive, ...]

    def joint(self, name: str) -> JointSpec:
        for j in self.joints:
            if j.name == name:
                return j
        raise UrdfError(f"URDF has no joint '{name}'")


# ---------------------------------------------------------------- rotations
def transform(rotation: Optional[np.ndarray] = None, translation=None) -> np.ndarray:
    """4 x 4 homogeneous transform from a 3 x 3 rotation and a (3,) translation."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    if translation is not None:
        T[:3, 3] = translation
    return T


def axis_angle_matrices(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(B, 3, 3) rotations by ``angles`` (B,) rad about the unit ``axis`` (3,) (Rodrigues)."""
    x, y, z = axis
    c, s = np.cos(angles), np.sin(angles)
    C = 1.0 - c
    R = np.empty(angles.shape + (3, 3))
    R[..., 0, 0] = c + x * x * C
    R[..., 0, 1] = x * y * C - z * s
    R[..., 0, 2] = x * z * C + y * s
    R[..., 1, 0] = y * x * C + z * s
    R[..., 1, 1] = c + y * y * C
    R[..., 1, 2] = y * z * C - x * s
    R[..., 2, 0] = z * x * C - y * s
    R[..., 2, 1] = z * y * C + x * s
    R[..., 2, 2] = c + z * z * C
    return R


def rotation_angle(R: np.ndarray) -> float:
    """Angle (rad, [0, pi]) of a 3 x 3 rotation."""
    return math.acos(max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) / 2.0)))


# ---------------------------------------------------------------- parsing
def _floats(text: Optional[str], n: int, where: str, default: Sequence[float]) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise UrdfError(f"{where}: expected {n} numbers, got {text!r}") from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise UrdfError(f"{where}: expected {n} finite numbers, got {text!r}")
    return np.array(values)


def _origin(elem: Optional[ET.Element], where: str) -> np.ndarray:
    if elem is None:
        return np.eye(4)
    xyz = _floats(elem.get("xyz"), 3, f"{where} origin xyz", (0.0, 0.0, 0.0))
    rpy = _floats(elem.get("rpy"), 3, f"{where} origin rpy", (0.0, 0.0, 0.0))
    return transform(rpy_matrix(*rpy), xyz)


def _attr_float(elem: ET.Element, key: str, where: str, default: Optional[float]) -> float:
    text = elem.get(key)
    if text is None:
        if default is None:
            raise UrdfError(f"{where}: missing attribute '{key}'")
        return default
    try:
        value = float(text)
    except ValueError:
        raise UrdfError(f"{where}: '{key}' is not a number ({text!r})") from None
    if math.isnan(value):
        raise UrdfError(f"{where}: '{key}' is NaN")
    return value


def _primitives(link: ET.Element, name: str, tag: str) -> List[Primitive]:
    out = []
    for i, elem in enumerate(link.findall(tag)):
        where = f"link '{name}' {tag}[{i}]"
        geometry = elem.find("geometry")
        if geometry is None or len(geometry) == 0:
            raise UrdfError(f"{where}: missing geometry")
        shape = geometry[0]
        if shape.tag == "box":
            size = tuple(_floats(shape.get("size"), 3, f"{where} box size", ()))
        elif shape.tag == "cylinder":
            size = (_attr_float(shape, "radius", f"{where} cylinder", None),
                    _attr_float(shape, "length", f"{where} cylinder", None))
        elif shape.tag == "sphere":
            size = (_attr_float(shape, "radius", f"{where} sphere", None),)
        else:
            continue  # meshes and the like: not used by this robot, not checked
        if not all(s > 0 for s in size):
            raise UrdfError(f"{where}: {shape.tag} dimensions must be > 0, got {size}")
        out.append(Primitive(name, shape.tag, tuple(float(s) for s in size),
                             _origin(elem.find("origin"), where)))
    return out


def parse_urdf(text: str | bytes) -> UrdfModel:
    """URDF text -> :class:`UrdfModel`, through navgrasp_common's guarded entry point.
    Raises :class:`UrdfError`, one line, for any malformed input."""
    return guarded_parse(text, "robot description", _parse_urdf_text, error=UrdfError,
                         max_chars=MAX_URDF_CHARS)


def _parse_urdf_text(text: str) -> UrdfModel:
    if not text.strip():
        raise UrdfError("robot description: empty")
    root = ET.fromstring(text)
    if root.tag != "robot":
        raise UrdfError(f"robot description: root element is <{root.tag}>, expected <robot>")
    links: List[str] = []
    collisions: List[Primitive] = []
    visuals: List[Primitive] = []
    for i, link in enumerate(root.findall("link")):
        name = link.get("name")
        if not name:
            raise UrdfError(f"link[{i}] has no name")
        if name in links:
            raise UrdfError(f"link '{name}' defined twice")
        links.append(name)
        collisions += _primitives(link, name, "collision")
        visuals += _primitives(link, name, "visual")
    joints: List[JointSpec] = []
    children = set()
    for i, joint in enumerate(root.findall("joint")):
        name = joint.get("name")
        if not name:
            raise UrdfError(f"joint[{i}] has no name")
        where = f"joint '{name}'"
        kind = joint.get("type")
        if kind not in JOINT_TYPES:
            raise UrdfError(f"{where}: type {kind!r} not one of {JOINT_TYPES}")
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or not parent.get("link"):
            raise UrdfError(f"{where}: missing parent link")
        if child is None or not child.get("link"):
            raise UrdfError(f"{where}: missing child link")
        parent_name, child_name = parent.get("link"), child.get("link")
        for role, link_name in (("parent", parent_name), ("child", child_name)):
            if link_name not in links:
                raise UrdfError(f"{where}: {role} link '{link_name}' is not defined")
        if child_name in children:
            raise UrdfError(f"{where}: link '{child_name}' has two parent joints")
        children.add(child_name)
        axis = _floats(joint.find("axis").get("xyz") if joint.find("axis") is not None else None,
                       3, f"{where} axis", (1.0, 0.0, 0.0))
        norm = float(np.linalg.norm(axis))
        if kind != "fixed" and norm < AXIS_MIN_NORM:
            raise UrdfError(f"{where}: axis has no direction")
        axis = axis / norm if norm >= AXIS_MIN_NORM else axis
        lower, upper, effort, velocity = -math.inf, math.inf, math.inf, math.inf
        limit = joint.find("limit")
        if kind in ("revolute", "prismatic"):
            if limit is None:
                raise UrdfError(f"{where}: missing <limit>")
            lower = _attr_float(limit, "lower", f"{where} limit", 0.0)
            upper = _attr_float(limit, "upper", f"{where} limit", 0.0)
            if not lower <= upper:
                raise UrdfError(f"{where}: limit lower {lower} > upper {upper}")
        if limit is not None and kind != "fixed":
            effort = _attr_float(limit, "effort", f"{where} limit", math.inf)
            velocity = _attr_float(limit, "velocity", f"{where} limit", math.inf)
        joints.append(JointSpec(name, kind, parent_name, child_name,
                                _origin(joint.find("origin"), where), axis, lower, upper,
                                effort, velocity))
    return UrdfModel(root.get("name", ""), tuple(links), tuple(joints), tuple(collisions),
                     tuple(visuals))


# ---------------------------------------------------------------- the chain
@dataclass(frozen=True)
class ChainLimits:
    """Per chain joint (chain order), as arrays: rad or m, N m or N, rad/s or m/s."""
    lower: np.ndarray
    upper: np.ndarray
    effort: np.ndarray
    velocity: np.ndarray


class KinematicChain:
    """The robot tree rooted at ``base_link`` and its actuated chain to ``tcp_link``.

    ``joint_names`` are the chain's movable joints from the base to the TCP (for this
    robot: lift, arm_base, shoulder, elbow, wrist_pitch, wrist_roll); configurations
    ``q`` are arrays in that order. Movable joints off the chain (wheels, fingers) take
    positions from ``others`` (default 0). Immutable after construction.
    """

    def __init__(self, model: UrdfModel, base_link: str = BASE_LINK, tcp_link: str = TCP_LINK):
        self.model = model
        self.base_link = base_link
        self.tcp_link = tcp_link
        for name in (base_link, tcp_link):
            if name not in model.links:
                raise UrdfError(f"URDF has no link '{name}'")
        by_child = {j.child: j for j in model.joints}
        if base_link in by_child:
            raise UrdfError(f"'{base_link}' has a parent joint '{by_child[base_link].name}': "
                            "it must be the tree's root")
        # chain from the TCP up to the base
        chain: List[JointSpec] = []
        link = tcp_link
        while link != base_link:
            if link not in by_child:
                raise UrdfError(f"link '{link}' has no parent joint: no chain from "
                                f"'{base_link}' to '{tcp_link}'")
            chain.append(by_child[link])
            link = by_child[link].parent
            if len(chain) > len(model.joints):
                raise UrdfError(f"joint loop above '{tcp_link}'")
        chain.reverse()
        self.chain_joints: Tuple[JointSpec, ...] = tuple(j for j in chain if j.movable)
        if not self.chain_joints:
            raise UrdfError(f"no movable joint between '{base_link}' and '{tcp_link}'")
        self.joint_names: Tuple[str, ...] = tuple(j.name for j in self.chain_joints)
        # every link reachable from the base, parents before children
        kids: Dict[str, List[JointSpec]] = {}
        for j in model.joints:
            kids.setdefault(j.parent, []).append(j)
        order: List[JointSpec] = []
        stack = [base_link]
        while stack:
            parent = stack.pop()
            for j in kids.get(parent, []):
                order.append(j)
                stack.append(j.child)
        self.tree_joints: Tuple[JointSpec, ...] = tuple(order)
        self.links: Tuple[str, ...] = (base_link,) + tuple(j.child for j in order)
        self.link_index: Dict[str, int] = {n: i for i, n in enumerate(self.links)}
        self.parent_joint: Dict[str, JointSpec] = {j.child: j for j in order}
        chain_index = {n: i for i, n in enumerate(self.joint_names)}
        # (child index, parent index, origin, joint, index into q or -1)
        self._steps = tuple((self.link_index[j.child], self.link_index[j.parent], j.origin, j,
                             chain_index.get(j.name, -1)) for j in order)
        self.other_joints: Tuple[str, ...] = tuple(j.name for j in order
                                                   if j.movable and j.name not in chain_index)
        lim = [(j.lower, j.upper, j.effort, j.velocity) for j in self.chain_joints]
        self.limits = ChainLimits(*(np.array(col, dtype=float) for col in zip(*lim)))
        # links moved by a chain joint (everything below the first chain joint's child)
        moving = set()
        for j in order:
            if j.name in chain_index or j.parent in moving:
                moving.add(j.child)
        self.moving_links: Tuple[str, ...] = tuple(n for n in self.links if n in moving)
        self.fixed_links: Tuple[str, ...] = tuple(n for n in self.links if n not in moving)
        self.finger_joints: Tuple[str, ...] = self._find_fingers()

    @classmethod
    def from_urdf(cls, text: str | bytes, base_link: str = BASE_LINK,
                  tcp_link: str = TCP_LINK) -> "KinematicChain":
        return cls(parse_urdf(text), base_link, tcp_link)

    # ------------------------------------------------------------ gripper
    def _find_fingers(self) -> Tuple[str, ...]:
        """Prismatic joints whose parent is the TCP link's parent (the palm)."""
        palm = self.parent_joint[self.tcp_link].parent if self.tcp_link in self.parent_joint else ""
        return tuple(j.name for j in self.tree_joints
                     if j.kind == "prismatic" and j.parent == palm and j.name not in self.joint_names)

    def finger_open_gap(self) -> float:
        """Pad-to-pad opening (m) with every finger joint at 0: the fingers' lateral spread."""
        fingers = [self.model.joint(n) for n in self.finger_joints]
        if len(fingers) != 2:
            raise UrdfError(f"expected two finger joints under the palm, found {list(self.finger_joints)}")
        return float(abs(fingers[0].origin[1, 3] - fingers[1].origin[1, 3]))

    def opening_of(self, finger_positions: Sequence[float]) -> float:
        """Pad-to-pad opening (m) for finger joint positions (m, each closing inward)."""
        return self.finger_open_gap() - float(sum(finger_positions))

    def finger_positions_for(self, opening: float) -> Dict[str, float]:
        """Finger joint positions (m, clipped to their limits) for a pad opening (m)."""
        out = {}
        for name in self.finger_joints:
            j = self.model.joint(name)
            out[name] = float(np.clip((self.finger_open_gap() - opening) / 2.0, j.lower, j.upper))
        return out

    def opening_range(self) -> Tuple[float, float]:
        """Smallest and largest pad opening (m) the finger limits allow."""
        gap = self.finger_open_gap()
        fingers = [self.model.joint(n) for n in self.finger_joints]
        return (gap - sum(j.upper for j in fingers), gap - sum(j.lower for j in fingers))

    # ------------------------------------------------------------ forward kinematics
    def link_frames_batch(self, Q: np.ndarray, others: Optional[Mapping[str, float]] = None) -> np.ndarray:
        """(B, L, 4, 4) frames of every link (``self.links`` order) in base_link, for
        configurations ``Q`` (B, n) in ``joint_names`` order."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if Q.shape[1] != len(self.joint_names):
            raise ValueError(f"configuration has {Q.shape[1]} values for {len(self.joint_names)} joints")
        others = others or {}
        B = Q.shape[0]
        T = np.empty((B, len(self.links), 4, 4))
        T[:, 0] = np.eye(4)
        for child, parent, origin, joint, qi in self._steps:
            base = T[:, parent] @ origin
            if not joint.movable:
                T[:, child] = base
                continue
            q = Q[:, qi] if qi >= 0 else np.full(B, float(others.get(joint.name, 0.0)))
            if joint.kind == "prismatic":
                M = np.tile(np.eye(4), (B, 1, 1))
                M[:, :3, 3] = q[:, None] * joint.axis
            else:
                M = np.zeros((B, 4, 4))
                M[:, :3, :3] = axis_angle_matrices(joint.axis, q)
                M[:, 3, 3] = 1.0
            T[:, child] = base @ M
        return T

    def link_frames(self, q: Sequence[float], others: Optional[Mapping[str, float]] = None
                    ) -> Dict[str, np.ndarray]:
        """Every link's 4 x 4 frame in base_link for one configuration."""
        T = self.link_frames_batch(np.asarray(q, dtype=float)[None], others)[0]
        return {name: T[i] for i, name in enumerate(self.links)}

    def tcp_pose_batch(self, Q: np.ndarray) -> np.ndarray:
        """(B, 4, 4) TCP frames in base_link (only the chain is evaluated)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        B = Q.shape[0]
        T = np.tile(np.eye(4), (B, 1, 1))
        link = self.tcp_link
        path = []
        while link != self.base_link:
            j = self.parent_joint[link]
            path.append(j)
            link = j.parent
        index = {n: i for i, n in enumerate(self.joint_names)}
        for j in reversed(path):
            T = T @ j.origin
            if j.movable:
                q = Q[:, index[j.name]]
                if j.kind == "prismatic":
                    M = np.tile(np.eye(4), (B, 1, 1))
                    M[:, :3, 3] = q[:, None] * j.axis
                else:
                    M = np.zeros((B, 4, 4))
                    M[:, :3, :3] = axis_angle_matrices(j.axis, q)
                    M[:, 3, 3] = 1.0
                T = T @ M
        return T

    def tcp_pose(self, q: Sequence[float]) -> np.ndarray:
        """4 x 4 TCP frame in base_link: x = approach, y = the fingers' closing axis."""
        return self.tcp_pose_batch(np.asarray(q, dtype=float)[None])[0]

    def jacobian(self, q: Sequence[float]) -> np.ndarray:
        """(6, n) geometric Jacobian of the TCP in base_link: rows vx, vy, vz, wx, wy, wz."""
        frames = self.link_frames(q)
        p_tcp = frames[self.tcp_link][:3, 3]
        J = np.zeros((6, len(self.joint_names)))
        for i, j in enumerate(self.chain_joints):
            F = frames[j.child]
            axis = F[:3, :3] @ j.axis
            if j.kind == "prismatic":
                J[:3, i] = axis
            else:
                J[:3, i] = np.cross(axis, p_tcp - F[:3, 3])
                J[3:, i] = axis
        return J

    def within_limits(self, q: Sequence[float], margin: float = 0.0) -> bool:
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.limits.lower + margin) and np.all(q <= self.limits.upper - margin))

    def limit_margin(self, Q: np.ndarray) -> np.ndarray:
        """Smallest distance (rad or m) of each configuration (B, n) to a joint limit;
        negative when outside."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        return np.min(np.minimum(Q - self.limits.lower, self.limits.upper - Q), axis=1)
