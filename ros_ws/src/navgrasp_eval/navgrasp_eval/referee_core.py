"""The referee's judgement from ground truth, as plain Python (no ROS): feed it samples,
ask for the verdict.

A grasp is verified when the cylinder stays at least ``lift_min_m`` above its spawn
height with the TCP (midway between the finger pads) inside it (so the cylinder is
between the pads, whatever the grasp), for ``hold_s`` of sim time while it moves less than ``slip_max_m`` relative
to the TCP frame (the window starts over when it slips). The run succeeds when the grasp
is verified, no joint other than the wheels reached its effort limit, the robot never
touched the table or a wall, and the FSM does not claim a success the referee does not
see. The place is judged on its own: after the grasp, the cylinder back at its spawn
height (within ``place_height_tolerance_m``), upright, and clear of the pads.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence, Set, Tuple

import numpy as np

Vec = Tuple[float, float, float]
Quat = Tuple[float, float, float, float]


def quat_matrix(q: Quat) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _s(ns: Optional[int]) -> Optional[float]:
    return None if ns is None else round(ns / 1e9, 3)


@dataclass(frozen=True)
class RefereeConfig:
    lift_min_m: float = 0.05  # above the spawn height
    hold_s: float = 3.0
    slip_max_m: float = 0.01  # relative to the TCP over the hold
    target_radius_m: float = 0.04  # the cylinder: the TCP (midway between the pads) inside it
    target_half_height_m: float = 0.06  # counts as the cylinder between the pads
    effort_limit: float = 1.0  # peak |effort| / limit that counts as at the limit
    place_height_tolerance_m: float = 0.01
    upright_max_rad: float = math.radians(10.0)
    released_m: float = 0.06  # cylinder centre this far from the TCP: released


@dataclass
class Referee:
    cfg: RefereeConfig = field(default_factory=RefereeConfig)
    ignore_joints: Sequence[str] = ()  # joints whose effort is not judged (the wheels)
    spawn_z: Optional[float] = None
    lift_m: float = 0.0
    hold_start_ns: Optional[int] = None
    rel0: Optional[np.ndarray] = None
    slip_m: float = 0.0
    verified_ns: Optional[int] = None
    verified_slip_m: Optional[float] = None
    placed_ns: Optional[int] = None
    max_effort: float = 0.0
    effort_joint: str = ""
    effort_limit_ns: Optional[int] = None  # first /diagnostics with a joint at its limit
    table_contact: bool = False
    wall_contact: bool = False
    table_contact_ns: Optional[int] = None  # first contact
    wall_contact_ns: Optional[int] = None
    cube_contacts: Set[str] = field(default_factory=set)
    cubes_first: Dict[str, Tuple[float, float]] = field(default_factory=dict)
    cubes_last: Dict[str, Tuple[float, float]] = field(default_factory=dict)
    fsm_state: str = ""
    fsm_final: bool = False
    last_ns: int = 0

    def sample(self, t_ns: int, target: Vec, target_q: Quat, tcp: Vec, tcp_q: Quat) -> None:
        """Ground truth of the cylinder and the TCP at one instant."""
        self.last_ns = max(self.last_ns, t_ns)
        c = np.asarray(target, dtype=float)
        if self.spawn_z is None:
            self.spawn_z = float(c[2])
        tcp_p = np.asarray(tcp, dtype=float)
        rel = quat_matrix(tcp_q).T @ (c - tcp_p)  # the cylinder in the TCP frame (slip)
        inside = quat_matrix(target_q).T @ (tcp_p - c)  # the TCP in the cylinder's frame
        between = (math.hypot(inside[0], inside[1]) <= self.cfg.target_radius_m
                   and abs(inside[2]) <= self.cfg.target_half_height_m)
        lifted = c[2] - self.spawn_z
        held = lifted >= self.cfg.lift_min_m and between
        if self.verified_ns is None:
            if not held:
                self.hold_start_ns, self.rel0, self.slip_m = None, None, 0.0
            elif self.hold_start_ns is None:
                self.hold_start_ns, self.rel0, self.slip_m = t_ns, rel, 0.0
            else:
                self.slip_m = max(self.slip_m, float(np.linalg.norm(rel - self.rel0)))
                if self.slip_m > self.cfg.slip_max_m:  # slipped: the hold starts over
                    self.hold_start_ns, self.rel0, self.slip_m = t_ns, rel, 0.0
            if held:
                self.lift_m = max(self.lift_m, float(lifted))
            if self.hold_start_ns is not None and (t_ns - self.hold_start_ns) / 1e9 >= self.cfg.hold_s:
                self.verified_ns, self.verified_slip_m = t_ns, self.slip_m
        elif self.placed_ns is None:
            upright = math.acos(min(1.0, abs(float(quat_matrix(target_q)[2, 2])))) <= self.cfg.upright_max_rad
            down = abs(c[2] - self.spawn_z) <= self.cfg.place_height_tolerance_m
            if upright and down and float(np.linalg.norm(rel)) >= self.cfg.released_m:
                self.placed_ns = t_ns

    def efforts(self, t_ns: int, ratios: Dict[str, float]) -> None:
        for joint, ratio in ratios.items():
            if joint not in self.ignore_joints and ratio > self.max_effort:
                self.max_effort, self.effort_joint = float(ratio), joint
        if self.effort_limit_ns is None and self.max_effort >= self.cfg.effort_limit:
            self.effort_limit_ns = t_ns

    def contacts(self, t_ns: int, table: bool, walls: bool, cubes: Sequence[str]) -> None:
        if table and not self.table_contact:
            self.table_contact_ns = t_ns
        if walls and not self.wall_contact:
            self.wall_contact_ns = t_ns
        self.table_contact |= bool(table)
        self.wall_contact |= bool(walls)
        self.cube_contacts |= set(cubes)

    def cubes(self, positions: Dict[str, Tuple[float, float]]) -> None:
        for name, xy in positions.items():
            self.cubes_first.setdefault(name, xy)
            self.cubes_last[name] = xy

    def fsm(self, state: str, final: bool) -> None:
        self.fsm_state, self.fsm_final = state, bool(final)

    def verdict(self) -> dict:
        grasp = self.verified_ns is not None
        effort_ok = self.max_effort < self.cfg.effort_limit
        disputed = self.fsm_state == "success" and not grasp
        pushed = {n: round(math.dist(self.cubes_first[n], xy), 4) for n, xy in self.cubes_last.items()}
        success = grasp and effort_ok and not self.table_contact and not self.wall_contact and not disputed
        reasons = [why for bad, why in ((not grasp, "no verified grasp"), (not effort_ok, "effort limit"),
                                        (self.table_contact, "touched the table"),
                                        (self.wall_contact, "touched a wall"),
                                        (disputed, "the FSM claims a success the referee does not see"))
                   if bad]
        return {
            "stamp": self.last_ns,
            "success": success,
            "reasons": reasons,
            "grasp": grasp,
            "grasp_verified_s": None if not grasp else round(self.verified_ns / 1e9, 3),
            "hold_start_s": None if self.hold_start_ns is None else round(self.hold_start_ns / 1e9, 3),
            "lift_m": round(self.lift_m, 4),
            "slip_m": None if self.verified_slip_m is None else round(self.verified_slip_m, 4),
            "placed": self.placed_ns is not None,
            "placed_s": None if self.placed_ns is None else round(self.placed_ns / 1e9, 3),
            "max_effort_ratio": round(self.max_effort, 3),
            "max_effort_joint": self.effort_joint,
            "effort_limit_s": _s(self.effort_limit_ns),
            "table_contact": self.table_contact,
            "table_contact_s": _s(self.table_contact_ns),
            "wall_contact": self.wall_contact,
            "wall_contact_s": _s(self.wall_contact_ns),
            "cube_contacts": sorted(self.cube_contacts),
            "cubes_pushed_m": pushed,
            "fsm_state": self.fsm_state,
            "fsm_final": self.fsm_final,
            "fsm_claim_disputed": disputed,
        }
