"""Validated inverse kinematics of the lift + 5-joint arm: analytic, then checked.

Pure numpy. The arm is a vertical lift carrying a yaw joint, three parallel pitch joints
and a wrist roll; the TCP lies on the roll axis. So the TCP and the approach direction
(gripper x) always lie in the vertical plane through the yaw axis, and a solve is
closed-form (:class:`PlanarArm`, read from the URDF chain, not from constants):

- yaw from the target's bearing from the yaw axis (and the flipped arm, bearing + pi);
- the wrist-pitch joint is ``tool_length`` back from the TCP along the approach;
- lift is the redundant degree of freedom: sampled over its range, and for each lift the
  shoulder and elbow solve a planar 2-link problem (elbow up and elbow down);
- wrist pitch makes the pitches sum to the approach's pitch; wrist roll turns the
  fingers' closing axis onto the requested one (either sign: the fingers are symmetric).

A damped least-squares polish corrects any residual (the URDF deviating from the planar
model); with this robot's URDF the analytic TCP error is ~1e-15 m and it never runs.

Every candidate is **validated** (:class:`Validation`): TCP position error (by forward
kinematics of the result), orientation error, joint limits with a margin, self-collision
and clearance from the table, the floor and the target. Of the valid candidates the one
with the most margin wins (leximin over the margins, all in metres: a joint's limit margin
times ``revolute_lever`` for revolute joints). A solve that fails every candidate is
returned with ``ok == False`` and the failed check of its best candidate
(:class:`IkStatus`).

Frames: targets and results in base_link. Units: m, rad.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .collision import (FLOOR, OBJECT, SELF, TABLE, ClearanceConfig, Clearances,
                        CollisionChecker, Obstacles)
from .kinematics import KinematicChain, UrdfError

AXIS_TOLERANCE = 1e-3  # |cos| of a joint axis off the planar model's direction, at most
OFFSET_TOLERANCE = 0.01  # m, link offsets off the arm's line the polish may absorb
POLISH_DONE = 1e-6  # m, TCP error at which the polish stops
UNIT_Z = np.array([0.0, 0.0, 1.0])
NORM_MIN = 1e-9


class IkStatus(str, enum.Enum):
    """Outcome of a solve or of a validation: ``ok`` or the first check that failed."""
    OK = "ok"
    OUT_OF_REACH = "out_of_reach"  # no configuration puts the TCP there (any lift, elbow)
    POSITION_ERROR = "position_error"  # FK of the result is farther than the tolerance
    ORIENTATION_ERROR = "orientation_error"  # the gripper cannot take that orientation there
    JOINT_LIMITS = "joint_limits"  # outside a limit, or inside the margin
    SELF_COLLISION = "self_collision"
    TABLE_COLLISION = "table_collision"
    FLOOR_COLLISION = "floor_collision"
    OBJECT_COLLISION = "object_collision"  # the target cylinder, where it is an obstacle


CLEARANCE_STATUS = ((SELF, IkStatus.SELF_COLLISION), (TABLE, IkStatus.TABLE_COLLISION),
                    (FLOOR, IkStatus.FLOOR_COLLISION), (OBJECT, IkStatus.OBJECT_COLLISION))


@dataclass(frozen=True)
class IkConfig:
    """Solver and validation settings."""
    lift_samples: int = 16  # lift values tried over the allowed range
    position_tolerance: float = 0.005  # m, TCP error accepted (FK of the solution)
    orientation_tolerance: float = math.radians(2.0)  # rad, gripper orientation error accepted
    joint_margin: float = 0.02  # rad or m, least distance to each joint limit
    revolute_lever: float = 0.2  # m/rad, a revolute joint's limit margin in metres for the score
    self_clearance: float = 0.01  # m, least gap between non-adjacent robot links
    table_clearance: float = 0.02  # m, least gap between the arm and the table (top and legs)
    floor_clearance: float = 0.05  # m
    object_clearance: float = 0.005  # m, least gap to the target where it is an obstacle
    finger_opening: float = 0.11  # m, pad opening assumed by the collision checks (open)
    polish_iterations: int = 8  # damped least-squares steps when the analytic TCP is off
    polish_damping: float = 1e-3  # DLS damping (m)
    polish_orientation_weight: float = 0.05  # m/rad: the polish puts position first, orientation within tolerance
    clearance: ClearanceConfig = field(default_factory=ClearanceConfig)

    def required(self, category: str) -> float:
        return {SELF: self.self_clearance, TABLE: self.table_clearance, FLOOR: self.floor_clearance,
                OBJECT: self.object_clearance}[category]


@dataclass(frozen=True)
class GripperTarget:
    """A TCP pose in base_link: position, approach direction (gripper x) and the fingers'
    closing axis (gripper y; its sign does not matter, the fingers are symmetric)."""
    position: np.ndarray  # (3,) m
    approach: np.ndarray  # (3,) unit
    closing: np.ndarray  # (3,) unit, perpendicular to approach

    @staticmethod
    def from_angles(position: Sequence[float], yaw: float, pitch: float, roll: float = 0.0) -> "GripperTarget":
        """Approach along heading ``yaw`` (rad), tilted ``pitch`` (rad, + = down); the
        closing axis is horizontal at ``roll`` 0 and turns by ``roll`` about the approach."""
        cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
        a = np.array([cy * cp, sy * cp, -sp])
        y0 = np.array([-sy, cy, 0.0])
        z0 = np.cross(a, y0)
        c = math.cos(roll) * y0 + math.sin(roll) * z0
        return GripperTarget(np.asarray(position, dtype=float), a, c)

    def rotation(self) -> np.ndarray:
        """3 x 3: columns approach, closing, approach x closing."""
        return np.column_stack([self.approach, self.closing, np.cross(self.approach, self.closing)])

    def shifted(self, offset: Sequence[float]) -> "GripperTarget":
        return GripperTarget(self.position + np.asarray(offset, dtype=float), self.approach, self.closing)


@dataclass(frozen=True)
class Validation:
    """Every check of one configuration."""
    status: IkStatus
    position_error: float  # m
    orientation_error: float  # rad
    joint_margin: float  # rad or m, least distance to a limit (negative: outside)
    joint_margin_m: float  # the same in metres (revolute joints x revolute_lever)
    reach_margin: float  # m, the wrist's distance from the workspace boundary (arm straight or folded)
    clearance: Dict[str, float]  # m per category (self, table, floor, object), capped
    closest: Dict[str, Tuple[str, str]]  # the two solids at that clearance
    margins: Tuple[float, ...]  # ascending, m: the leximin score

    @property
    def ok(self) -> bool:
        return self.status is IkStatus.OK

    @property
    def margin(self) -> float:
        """Smallest margin (m): joint limits, reach and every clearance."""
        return self.margins[0]

    def describe(self) -> str:
        if self.ok:
            return f"ok, margin {self.margin * 1000:.0f} mm"
        if self.status in (IkStatus.SELF_COLLISION, IkStatus.TABLE_COLLISION, IkStatus.FLOOR_COLLISION,
                           IkStatus.OBJECT_COLLISION):
            cat = {s: c for c, s in CLEARANCE_STATUS}[self.status]
            a, b = self.closest[cat]
            return f"{self.status.value}: {a} - {b} {self.clearance[cat] * 1000:.1f} mm"
        if self.status is IkStatus.POSITION_ERROR:
            return f"position_error: {self.position_error * 1000:.1f} mm"
        if self.status is IkStatus.ORIENTATION_ERROR:
            return f"orientation_error: {math.degrees(self.orientation_error):.1f} deg"
        return f"{self.status.value}: margin {self.joint_margin:.3f}"


@dataclass(frozen=True)
class IkResult:
    """A solve: the best configuration found and its validation. ``ok`` only when valid."""
    status: IkStatus
    joints: Optional[np.ndarray]  # (n,) chain order; None when nothing reached the target
    validation: Optional[Validation]
    candidates: int  # analytic candidates inside the joint limits
    valid_candidates: int

    @property
    def ok(self) -> bool:
        return self.status is IkStatus.OK

    @property
    def reason(self) -> str:
        return "" if self.ok else (self.validation.describe() if self.validation else self.status.value)


# ---------------------------------------------------------------- the planar model
@dataclass(frozen=True)
class PlanarArm:
    """The arm's geometry as the analytic solver needs it, read from the chain at q = 0."""
    axis_xy: np.ndarray  # (2,) m, the yaw axis (vertical line) in base_link
    shoulder_radial: float  # m, shoulder joint from the yaw axis, horizontally
    shoulder_height0: float  # m, shoulder height at lift 0
    upper_arm: float  # m, shoulder -> elbow
    forearm: float  # m, elbow -> wrist pitch
    tool: float  # m, wrist pitch -> TCP along the roll axis
    pitch_signs: Tuple[float, float, float]  # +1 when a pitch joint's + rotation tips the arm down
    roll_sign: float  # +1 when + roll turns the closing axis from y0 towards z0

    @staticmethod
    def from_chain(chain: KinematicChain) -> "PlanarArm":
        joints = chain.chain_joints
        kinds = tuple(j.kind for j in joints)
        if len(joints) != 6 or kinds[0] != "prismatic" or any(k == "prismatic" for k in kinds[1:]):
            raise UrdfError(f"analytic IK needs lift + 5 revolute joints, chain has {list(chain.joint_names)}")
        F = chain.link_frames(np.zeros(6))
        world_axis = [F[j.child][:3, :3] @ j.axis for j in joints]
        tol = AXIS_TOLERANCE
        if abs(abs(world_axis[0] @ UNIT_Z) - 1) > tol or abs(abs(world_axis[1] @ UNIT_Z) - 1) > tol:
            raise UrdfError("analytic IK needs a vertical lift and a vertical yaw axis")
        p = [F[j.child][:3, 3] for j in joints]
        tcp = F[chain.tcp_link][:3, 3]
        axis_xy = p[1][:2]
        radial = p[2][:2] - axis_xy
        r_s = float(np.linalg.norm(radial))
        heading = radial / r_s if r_s > NORM_MIN else (tcp[:2] - axis_xy) / np.linalg.norm(tcp[:2] - axis_xy)
        lateral = np.array([-heading[1], heading[0], 0.0])
        signs = []
        for k in (2, 3, 4):
            s = float(world_axis[k] @ lateral)
            if abs(abs(s) - 1) > tol:
                raise UrdfError(f"analytic IK needs pitch joints across the arm ({joints[k].name})")
            signs.append(1.0 if s > 0 else -1.0)
        forward = np.array([heading[0], heading[1], 0.0])
        roll_axis = float(world_axis[5] @ forward)
        if abs(abs(roll_axis) - 1) > tol:
            raise UrdfError(f"analytic IK needs the roll axis along the arm ({joints[5].name})")
        for a, b in ((p[2], p[3]), (p[3], p[4]), (p[4], tcp)):
            d = b - a
            if np.linalg.norm(d - (d @ forward) * forward) > OFFSET_TOLERANCE:
                raise UrdfError("analytic IK needs the arm links straight along the arm at q = 0")
        return PlanarArm(axis_xy=axis_xy, shoulder_radial=r_s, shoulder_height0=float(p[2][2]),
                         upper_arm=float(np.linalg.norm(p[3] - p[2])),
                         forearm=float(np.linalg.norm(p[4] - p[3])),
                         tool=float(np.linalg.norm(tcp - p[4])),
                         pitch_signs=tuple(signs), roll_sign=1.0 if roll_axis > 0 else -1.0)

    @property
    def reach(self) -> float:
        """Longest wrist distance from the shoulder (m)."""
        return self.upper_arm + self.forearm


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.arctan2(np.sin(a), np.cos(a))


def analytic_candidates(arm: PlanarArm, target: GripperTarget, lifts: np.ndarray) -> np.ndarray:
    """(K, 6) configurations [lift, yaw, shoulder, elbow, wrist_pitch, roll] reaching the
    target exactly (in the planar model), for each lift, elbow branch and arm flip; rows
    out of reach are left out (no limits applied)."""
    p = np.asarray(target.position, dtype=float)
    a = np.asarray(target.approach, dtype=float)
    c = np.asarray(target.closing, dtype=float)
    rel = p[:2] - arm.axis_xy
    bearing = math.atan2(rel[1], rel[0]) if np.linalg.norm(rel) > NORM_MIN else math.atan2(a[1], a[0])
    rows = []
    for yaw in (bearing, bearing + math.pi):
        e = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        pitch = math.atan2(-a[2], a @ e)  # approach pitch in this arm plane, + = down
        w = p - arm.tool * np.array([math.cos(pitch) * e[0], math.cos(pitch) * e[1], -math.sin(pitch)])
        x = float((w[:2] - arm.axis_xy) @ e[:2]) - arm.shoulder_radial
        y = w[2] - (arm.shoulder_height0 + lifts)  # (L,)
        L1, L2 = arm.upper_arm, arm.forearm
        c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
        ok = np.abs(c2) <= 1.0
        if not np.any(ok):
            continue
        lift, y, c2 = lifts[ok], y[ok], c2[ok]
        y0 = np.array([-e[1], e[0], 0.0])
        x_g = np.array([math.cos(pitch) * e[0], math.cos(pitch) * e[1], -math.sin(pitch)])
        z0 = np.cross(x_g, y0)
        roll = arm.roll_sign * math.atan2(c @ z0, c @ y0)
        for branch in (1.0, -1.0):  # elbow up (+ pitch of the elbow: bends down), elbow down
            a2 = -branch * np.arccos(c2)  # planar angle, counter-clockwise in (radial, up)
            a1 = np.arctan2(y, x) - np.arctan2(L2 * np.sin(a2), L1 + L2 * np.cos(a2))
            t1, t2 = -a1, -a2
            t3 = _wrap(pitch - t1 - t2)
            for r in (roll, roll + math.pi, roll - math.pi):
                q = np.column_stack([lift, np.full_like(lift, _wrap(np.array(yaw))),
                                     arm.pitch_signs[0] * _wrap(t1), arm.pitch_signs[1] * _wrap(t2),
                                     arm.pitch_signs[2] * t3, np.full_like(lift, r)])
                rows.append(q)
    return np.concatenate(rows) if rows else np.zeros((0, 6))


# ---------------------------------------------------------------- the solver
class IkSolver:
    """Analytic IK + validation for one robot (chain and collision model built once)."""

    def __init__(self, chain: KinematicChain, config: IkConfig = IkConfig()):
        self.chain = chain
        self.config = config
        self.arm = PlanarArm.from_chain(chain)
        self.checker = CollisionChecker(chain, config.clearance)
        self._revolute = np.array([j.kind != "prismatic" for j in chain.chain_joints])
        self._lift_index = 0

    # ------------------------------------------------------------ validation
    def evaluate(self, Q: np.ndarray, target, obstacles: Obstacles, finger_opening: Optional[float] = None,
                 check_limits: bool = True) -> "Evaluation":
        """Every check of configurations ``Q`` (B, n), vectorised. ``target``: one
        :class:`GripperTarget` for all rows, a sequence with one (or None) per row, or
        None (no pose check); ``check_limits`` False skips the joint-limit margin (a
        commanded pose in transit)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        B = len(Q)
        cfg = self.config
        opening = cfg.finger_opening if finger_opening is None else finger_opening
        fingers = self.chain.finger_positions_for(opening)
        targets = list(target) if isinstance(target, (list, tuple)) else [target] * B
        pos_err = np.zeros(B)
        ori_err = np.zeros(B)
        posed = [b for b, t in enumerate(targets) if t is not None]
        if posed:
            T = self.chain.tcp_pose_batch(Q[posed])
            P = np.array([targets[b].position for b in posed])
            R_des = np.array([targets[b].rotation() for b in posed])
            pos_err[posed] = np.linalg.norm(T[:, :3, 3] - P, axis=1)
            cols = np.einsum("bij,bij->bj", T[:, :3, :3], R_des)  # column-wise dot products
            trace = cols.sum(axis=1)
            trace_flip = cols[:, 0] - cols[:, 1] - cols[:, 2]  # closing axis reversed: the same grasp
            best = np.maximum(trace, trace_flip)
            ori_err[posed] = np.arccos(np.clip((best - 1.0) / 2.0, -1.0, 1.0))
        lim = self.chain.limits
        per_joint = np.minimum(Q - lim.lower, lim.upper - Q)  # (B, n)
        joint_margin = per_joint.min(axis=1)
        scaled = np.where(self._revolute, per_joint * cfg.revolute_lever, per_joint).min(axis=1)
        clear = self.checker.clearances(Q, obstacles, fingers)
        status = np.full(B, len(_STATUS_ORDER) - 1)  # index into _STATUS_ORDER; last = OK
        failing = [pos_err > cfg.position_tolerance, ori_err > cfg.orientation_tolerance,
                   (joint_margin < cfg.joint_margin) if check_limits else np.zeros(B, bool)]
        failing += [clear.of(cat) < cfg.required(cat) for cat, _ in CLEARANCE_STATUS]
        for k in range(len(failing) - 1, -1, -1):  # the first failed check wins
            status = np.where(failing[k], k, status)
        cats = [cat for cat, _ in CLEARANCE_STATUS if not (cat == OBJECT and not _has(obstacles, OBJECT))]
        reach = self.reach_margin(Q)
        cap = self.checker.config.cap
        margins = np.column_stack([np.minimum(scaled, cap), np.minimum(reach, cap)]
                                  + [clear.of(cat) - cfg.required(cat) for cat in cats])
        return Evaluation(status, pos_err, ori_err, joint_margin, scaled, reach, clear, np.sort(margins, axis=1))

    def reach_margin(self, Q: np.ndarray) -> np.ndarray:
        """(B,) m: how much farther (or nearer) the wrist could go from the shoulder before
        the arm is straight (or folded): the distance to the workspace's boundary."""
        L1, L2 = self.arm.upper_arm, self.arm.forearm
        elbow = np.atleast_2d(Q)[:, 3]
        sw = np.sqrt(L1 * L1 + L2 * L2 + 2.0 * L1 * L2 * np.cos(elbow))
        return np.minimum(L1 + L2 - sw, sw - abs(L1 - L2))

    def validate_batch(self, Q: np.ndarray, target, obstacles: Obstacles,
                       finger_opening: Optional[float] = None, check_limits: bool = True) -> List[Validation]:
        """:meth:`evaluate` as one :class:`Validation` per row."""
        ev = self.evaluate(Q, target, obstacles, finger_opening, check_limits)
        return [ev.validation(b) for b in range(len(ev.status))]

    def validate(self, q: Sequence[float], target: Optional[GripperTarget], obstacles: Obstacles,
                 finger_opening: Optional[float] = None) -> Validation:
        return self.validate_batch(np.asarray(q, dtype=float)[None], target, obstacles, finger_opening)[0]

    # ------------------------------------------------------------ solving
    def solve(self, target: GripperTarget, obstacles: Obstacles,
              lift_range: Optional[Tuple[float, float]] = None, elbow: Optional[int] = None,
              finger_opening: Optional[float] = None, seed: Optional[Sequence[float]] = None) -> IkResult:
        """The valid configuration with the most margin that puts the TCP at ``target``.

        ``lift_range`` (m) restricts the lift (a single value pins it); ``elbow`` +1 keeps
        only elbow-up solutions, -1 elbow-down; the lift of ``seed`` (a configuration) is
        tried besides the sampled ones.
        """
        cfg = self.config
        lim = self.chain.limits
        lo, hi = lim.lower[0] + cfg.joint_margin, lim.upper[0] - cfg.joint_margin
        if lift_range is not None:
            lo, hi = max(lo, lift_range[0]), min(hi, lift_range[1])
        if lo > hi + 1e-12:
            return IkResult(IkStatus.JOINT_LIMITS, None, None, 0, 0)
        n = 1 if hi - lo < 1e-9 else max(2, cfg.lift_samples)
        lifts = np.linspace(lo, hi, n) if n > 1 else np.array([0.5 * (lo + hi)])
        if seed is not None and lo <= seed[self._lift_index] <= hi and n > 1:
            lifts = np.append(lifts, float(seed[self._lift_index]))
        Q = analytic_candidates(self.arm, target, lifts)
        if elbow is not None and len(Q):
            Q = Q[np.sign(self.arm.pitch_signs[1] * Q[:, 3]) == np.sign(elbow)]
        if len(Q) == 0:
            return IkResult(IkStatus.OUT_OF_REACH, None, None, 0, 0)
        margin = np.min(np.minimum(Q - lim.lower, lim.upper - Q), axis=1)
        inside = margin >= cfg.joint_margin
        if not np.any(inside):
            best = Q[int(np.argmax(margin))]
            return IkResult(IkStatus.JOINT_LIMITS, best, self.validate(best, target, obstacles, finger_opening), 0, 0)
        Q = self._polish(Q[inside], target)
        ev = self.evaluate(Q, target, obstacles, finger_opening)
        # valid first (highest status index), then leximin over the sorted margins
        keys = [ev.margins[:, k] for k in range(ev.margins.shape[1] - 1, -1, -1)] + [ev.status]
        best = int(np.lexsort(keys)[-1])
        v = ev.validation(best)
        return IkResult(v.status, Q[best], v, len(Q), int(np.sum(ev.ok)))

    def _polish(self, Q: np.ndarray, target: GripperTarget) -> np.ndarray:
        """Damped least squares on the rows whose FK misses the target (position and
        approach); with an exact planar model nothing is changed."""
        T = self.chain.tcp_pose_batch(Q)
        err = np.linalg.norm(T[:, :3, 3] - target.position, axis=1)
        off = np.flatnonzero(err > 0.1 * self.config.position_tolerance)
        if off.size == 0:
            return Q
        Q = Q.copy()
        lam2 = self.config.polish_damping ** 2
        w = np.array([1.0, 1.0, 1.0] + [self.config.polish_orientation_weight] * 3)
        for i in off:
            q = Q[i].copy()
            for _ in range(self.config.polish_iterations):
                Tq = self.chain.tcp_pose(q)
                e = np.concatenate([target.position - Tq[:3, 3], np.cross(Tq[:3, 0], target.approach)])
                if np.linalg.norm(e[:3]) < POLISH_DONE:
                    break
                J = self.chain.jacobian(q) * w[:, None]
                q = q + J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e * w)
            Q[i] = q
        return Q


def _has(obstacles: Obstacles, category: str) -> bool:
    return category in obstacles.categories


def _closest(clear: Clearances, category: str, b: int) -> Tuple[str, str]:
    return clear.closest[category][b]


_STATUS_ORDER = (IkStatus.POSITION_ERROR, IkStatus.ORIENTATION_ERROR, IkStatus.JOINT_LIMITS,
                 IkStatus.SELF_COLLISION, IkStatus.TABLE_COLLISION, IkStatus.FLOOR_COLLISION,
                 IkStatus.OBJECT_COLLISION, IkStatus.OK)  # checks in the order they are applied


@dataclass(frozen=True)
class Evaluation:
    """:meth:`IkSolver.evaluate` of B configurations, as arrays."""
    status: np.ndarray  # (B,) index into _STATUS_ORDER (the last is OK)
    position_error: np.ndarray  # (B,) m
    orientation_error: np.ndarray  # (B,) rad
    joint_margin: np.ndarray  # (B,) rad or m
    joint_margin_m: np.ndarray  # (B,) m
    reach_margin: np.ndarray  # (B,) m
    clearances: Clearances
    margins: np.ndarray  # (B, k) ascending, m

    @property
    def ok(self) -> np.ndarray:
        return self.status == len(_STATUS_ORDER) - 1

    def validation(self, b: int) -> Validation:
        c = self.clearances
        return Validation(_STATUS_ORDER[int(self.status[b])], float(self.position_error[b]),
                          float(self.orientation_error[b]), float(self.joint_margin[b]),
                          float(self.joint_margin_m[b]), float(self.reach_margin[b]),
                          {cat: float(c.of(cat)[b]) for cat, _ in CLEARANCE_STATUS},
                          {cat: _closest(c, cat, b) for cat, _ in CLEARANCE_STATUS},
                          tuple(float(m) for m in self.margins[b]))
