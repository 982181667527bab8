"""Grasp planning for the upright cylinder: which grasp, and its three validated poses.

Pure numpy. From the cylinder's centre (map, perceived), the base pose (map) and the
table (semantic map), each candidate grasp in ``GraspConfig.candidates`` is planned:

- ``side/above``: gripper horizontal, approaching along the bearing from the arm's yaw
  axis, fingers closing horizontally across the diameter at the centre's height; the
  pre-grasp is straight above (the open pads clear the top), the descent and the lift
  move only the lift joint, so the pads travel on an exact vertical line.
- ``side/behind``: the same grasp, pre-grasp backed off along the approach until the
  finger tips clear the cylinder; the approach is a straight line solved by IK every
  ``path_step`` (lift and elbow branch kept).
- ``angled/above``: approach tilted ``angled_pitch`` down, otherwise as side/above.
- ``top_down/above``: gripper pointing down, pads straddling the upper part of the
  cylinder (``top_down_depth`` below the top).

A candidate is valid when its grasp, pre-grasp and lift poses and the sampled approach
and lift paths all pass :meth:`IkSolver.validate` (the cylinder is an obstacle up to
the grasp; the pads must clear it, open); of the valid ones the plan keeps the one with
the most margin (leximin over joint-limit, self, table, floor and object margins, m).

Frames: inputs in map (target) with the base pose in map; waypoints in base_link.
Units: m, rad.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Table

from .collision import CATEGORIES, Obstacles, make_obstacles
from .frames import map_to_base_point
from .ik import GripperTarget, IkSolver, Validation, analytic_candidates

SIDE, ANGLED, TOP_DOWN = "side", "angled", "top_down"
ABOVE, BEHIND = "above", "behind"
KINDS = (SIDE, ANGLED, TOP_DOWN)
MODES = (ABOVE, BEHIND)
DEFAULT_CANDIDATES = ("side/above", "side/behind", "angled/above", "top_down/above")
MAX_PATH_JUMP = 0.5  # rad or m, largest joint change between neighbouring poses of a straight path


@dataclass(frozen=True)
class GraspConfig:
    """What to try and the grasp geometry. Units: m, rad."""
    candidates: Tuple[str, ...] = DEFAULT_CANDIDATES  # "kind/pre-grasp mode", tried in order
    target_radius: float = 0.04  # m, the cylinder
    target_height: float = 0.12  # m
    pregrasp_height: float = 0.10  # m, TCP above the grasp point (mode above)
    pregrasp_clearance: float = 0.02  # m, finger tips beyond the cylinder when backed off (mode behind)
    lift_height: float = 0.10  # m, TCP rise after closing (at least min_lift_height)
    min_lift_height: float = 0.05  # m
    side_grasp_height: float = 0.0  # m, TCP above the cylinder's centre for side and angled grasps
    side_grasp_depth: float = 0.01  # m, the cylinder's axis this far beyond the TCP (side, angled): palm clearance
    min_grip_height: float = 0.02  # m, a side grasp's TCP at least this far below the top / above the bottom
    top_down_depth: float = 0.03  # m, TCP below the cylinder's top for a top-down grasp
    angled_pitch: float = math.radians(30.0)  # rad, approach tilt of the angled grasp
    path_step: float = 0.02  # m, spacing of the checked poses along approach and lift paths
    transit_step: float = 0.05  # rad or m, largest joint step between checked transit poses
    open_opening: float = 0.11  # m, pads open (pre-grasp, descent)
    close_opening: float = 0.03  # m, the close command (fully closed)

    @property
    def hold_opening(self) -> float:
        """Where the closing pads stop on the cylinder (m)."""
        return 2.0 * self.target_radius


@dataclass(frozen=True)
class Waypoint:
    """One gripper pose of the plan and its validated IK solution."""
    name: str  # pregrasp | grasp | lift
    target: GripperTarget  # base_link
    joints: np.ndarray  # (n,) chain order
    validation: Validation


@dataclass(frozen=True)
class CandidateOutcome:
    name: str
    ok: bool
    reason: str  # "" when ok
    margin: float  # m, smallest margin (-inf when nothing was solved)


@dataclass(frozen=True)
class GraspPlan:
    """The chosen grasp (``ok``) or why none is valid (``reason``)."""
    ok: bool
    reason: str
    candidate: str  # "kind/mode" of the chosen grasp ("" when none)
    base: Pose2D  # base pose (map) the plan was made for
    target_map: np.ndarray  # (3,) cylinder centre, map
    target_base: np.ndarray  # (3,) cylinder centre, base_link
    pregrasp: Optional[Waypoint] = None
    grasp: Optional[Waypoint] = None
    lift: Optional[Waypoint] = None
    approach_path: Tuple[np.ndarray, ...] = ()  # joint configurations pre-grasp -> grasp (both included)
    lift_path: Tuple[np.ndarray, ...] = ()  # grasp -> lift (both included)
    transit_path: Tuple[np.ndarray, ...] = ()  # start -> pre-grasp, collision-checked (when a start was given)
    margins: Optional[Dict[str, float]] = None  # m, smallest over every checked pose: joint, self, table, ...
    score: Tuple[float, ...] = ()  # ascending margins (m): the leximin key
    open_opening: float = 0.11  # m
    close_opening: float = 0.03  # m, the close command
    hold_opening: float = 0.08  # m, expected stop of the pads on the cylinder (the diameter)
    alternatives: Tuple[CandidateOutcome, ...] = ()

    @property
    def kind(self) -> str:
        return self.candidate.split("/")[0] if self.candidate else ""

    @property
    def margin(self) -> float:
        return self.score[0] if self.score else -math.inf


def parse_candidate(name: str) -> Tuple[str, str]:
    """"kind/mode" -> (kind, mode); raises ValueError naming the bad part."""
    kind, _, mode = name.partition("/")
    if kind not in KINDS:
        raise ValueError(f"grasp candidate {name!r}: kind must be one of {KINDS}")
    if mode not in MODES:
        raise ValueError(f"grasp candidate {name!r}: pre-grasp mode must be one of {MODES}")
    return kind, mode


def gripper_reach(solver: IkSolver) -> float:
    """How far (m) the open finger pads reach beyond the TCP along the approach."""
    chain = solver.chain
    F = chain.link_frames(np.zeros(len(chain.joint_names)), chain.finger_positions_for(solver.config.finger_opening))
    T_tcp = F[chain.tcp_link]
    reach = 0.0
    for piece in solver.checker.pieces:
        if piece.name not in _finger_links(chain):
            continue
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * piece.half
        frame = np.linalg.inv(T_tcp) @ F[piece.name] @ piece.frame
        pts = corners @ frame[:3, :3].T + frame[:3, 3]
        reach = max(reach, float(pts[:, 0].max()) + piece.radius)
    return reach


def _finger_links(chain) -> Tuple[str, ...]:
    return tuple(chain.model.joint(n).child for n in chain.finger_joints)


def grasp_target(kind: str, centre: np.ndarray, yaw: float, config: GraspConfig) -> GripperTarget:
    """The gripper pose (base_link) that grasps a cylinder centred at ``centre``."""
    if kind == TOP_DOWN:
        z = centre[2] + config.target_height / 2.0 - config.top_down_depth
        return GripperTarget.from_angles((centre[0], centre[1], z), yaw, math.pi / 2.0)
    pitch = config.angled_pitch if kind == ANGLED else 0.0
    back = config.side_grasp_depth * np.array([math.cos(yaw), math.sin(yaw), 0.0])
    return GripperTarget.from_angles(centre - back + np.array([0.0, 0.0, config.side_grasp_height]), yaw, pitch)


def _grip_height_ok(kind: str, config: GraspConfig) -> str:
    """"" when the grasp height holds the cylinder, else why not."""
    half = config.target_height / 2.0
    if kind == TOP_DOWN:
        if not 0.0 < config.top_down_depth <= config.target_height - config.min_grip_height:
            return f"top_down_depth {config.top_down_depth} m does not hold a {config.target_height} m cylinder"
        return ""
    if abs(config.side_grasp_height) > half - config.min_grip_height:
        return f"side_grasp_height {config.side_grasp_height} m is within {config.min_grip_height} m of an end"
    return ""


class GraspPlanner:
    """Plans grasps with one IK solver (one robot)."""

    def __init__(self, solver: IkSolver, config: GraspConfig = GraspConfig()):
        for name in config.candidates:
            parse_candidate(name)
        if config.lift_height < config.min_lift_height:
            raise ValueError(f"lift_height {config.lift_height} m below min_lift_height {config.min_lift_height} m")
        self.solver = solver
        self.config = config
        self.reach = gripper_reach(solver)
        lim = solver.chain.limits
        self._lift_lo = float(lim.lower[0]) + solver.config.joint_margin
        self._lift_hi = float(lim.upper[0]) - solver.config.joint_margin
        self._lift_axis = solver.chain.chain_joints[0]

    def approach_yaw(self, centre_base: np.ndarray) -> float:
        """Heading (rad, base_link) from the arm's yaw axis to a point: every grasp's approach."""
        rel = np.asarray(centre_base, dtype=float)[:2] - self.solver.arm.axis_xy
        return math.atan2(rel[1], rel[0])

    def obstacles(self, base: Pose2D, table: Optional[Table], target_base: Optional[np.ndarray]) -> Obstacles:
        """Table, floor and (unless None) the cylinder at ``target_base``, in base_link."""
        target = None if target_base is None else (
            target_base, self.config.target_radius, self.config.target_height, self.approach_yaw(target_base))
        return make_obstacles(table, base, floor=True, target=target)

    def plan(self, target_map: Sequence[float], base: Pose2D, table: Optional[Table],
             candidates: Optional[Sequence[str]] = None, start: Optional[Sequence[float]] = None) -> GraspPlan:
        """The best valid grasp of the cylinder centred at ``target_map`` (m, map) from a
        base at ``base`` (map) next to ``table`` (None: no table). With ``start`` (the
        arm's joints now) the plan also carries a clear transit path to its pre-grasp; a
        grasp without one is not valid."""
        cfg = self.config
        target_map = np.asarray(target_map, dtype=float)
        centre = map_to_base_point(base, target_map)
        with_object = self.obstacles(base, table, centre)
        without = self.obstacles(base, table, None)
        outcomes: List[CandidateOutcome] = []
        valid: List[GraspPlan] = []
        for name in (candidates or cfg.candidates):
            plan = self._plan_one(name, centre, with_object, without)
            outcomes.append(CandidateOutcome(name, plan.ok, plan.reason, plan.margin))
            if plan.ok:
                valid.append(plan)
        valid.sort(key=lambda p: p.score, reverse=True)
        best: Optional[GraspPlan] = None
        for plan in valid:  # the most margin first; the first with a clear transit wins
            if start is None:
                best = plan
                break
            transit, why = self.transit_path(start, plan.pregrasp.joints, with_object)
            if transit:
                best = replace(plan, transit_path=transit)
                break
            outcomes = [replace(o, ok=False, reason=why) if o.name == plan.candidate else o for o in outcomes]
        common = dict(base=base, target_map=target_map, target_base=centre, open_opening=cfg.open_opening,
                      close_opening=cfg.close_opening, hold_opening=cfg.hold_opening,
                      alternatives=tuple(outcomes))
        if best is None:
            reason = "; ".join(f"{o.name}: {o.reason}" for o in outcomes)
            return GraspPlan(False, f"no valid grasp ({reason})", "", **common)
        return GraspPlan(True, "", best.candidate, pregrasp=best.pregrasp, grasp=best.grasp, lift=best.lift,
                         approach_path=best.approach_path, lift_path=best.lift_path,
                         transit_path=best.transit_path, margins=best.margins,
                         score=best.score, **common)

    # ------------------------------------------------------------ one candidate
    def _plan_one(self, name: str, centre: np.ndarray, with_object: Obstacles, without: Obstacles) -> GraspPlan:
        cfg = self.config
        kind, mode = parse_candidate(name)
        fail = _blank(centre)
        problem = _grip_height_ok(kind, cfg)
        if problem:
            return GraspPlan(False, problem, name, **fail)
        yaw = self.approach_yaw(centre)
        g_target = grasp_target(kind, centre, yaw, cfg)
        headroom = max(cfg.lift_height, cfg.pregrasp_height) if mode == ABOVE else cfg.lift_height
        g = self.solver.solve(g_target, with_object, lift_range=(self._lift_lo, self._lift_hi - headroom))
        if not g.ok:
            return GraspPlan(False, f"grasp: {g.reason}", name, **fail)
        q_g = g.joints
        checks: List[Validation] = [g.validation]
        grasp = Waypoint("grasp", g_target, q_g, g.validation)
        # pre-grasp and the approach path
        if mode == ABOVE:
            p_target = g_target.shifted((0.0, 0.0, cfg.pregrasp_height))
            q_p = self._lifted(q_g, cfg.pregrasp_height)
            path = self._lift_line(q_g, q_p)[::-1]
        else:
            back = self.reach + cfg.target_radius + cfg.pregrasp_clearance
            p_target = g_target.shifted(-back * g_target.approach)
            path_or_reason = self._line(g_target, p_target, q_g, with_object)
            if isinstance(path_or_reason, str):
                return GraspPlan(False, f"pregrasp: {path_or_reason}", name, **fail)
            path = path_or_reason[::-1]
            q_p = path[0]
        approach = self.solver.validate_batch(np.array([q_p] + list(path[1:-1])),
                                              [p_target] + [None] * (len(path) - 2), with_object)
        v_p = approach[0]
        if not v_p.ok:
            return GraspPlan(False, f"pregrasp: {v_p.describe()}", name, **fail)
        pre = Waypoint("pregrasp", p_target, q_p, v_p)
        for v in approach[1:]:
            if not v.ok:
                return GraspPlan(False, f"approach path: {v.describe()}", name, **fail)
        checks += approach
        # lift (the cylinder is in the hand: no longer an obstacle)
        l_target = g_target.shifted((0.0, 0.0, cfg.lift_height))
        q_l = self._lifted(q_g, cfg.lift_height)
        lift_path = self._lift_line(q_g, q_l)
        lifting = self.solver.validate_batch(np.array([q_l] + lift_path[1:-1]),
                                             [l_target] + [None] * (len(lift_path) - 2), without,
                                             finger_opening=cfg.hold_opening)
        v_l = lifting[0]
        if not v_l.ok:
            return GraspPlan(False, f"lift: {v_l.describe()}", name, **fail)
        for v in lifting[1:]:
            if not v.ok:
                return GraspPlan(False, f"lift path: {v.describe()}", name, **fail)
        checks += lifting
        lift = Waypoint("lift", l_target, q_l, v_l)
        margins = _combined_margins(checks, self.solver)
        score = tuple(sorted(margins.values()))
        return GraspPlan(True, "", name, pregrasp=pre, grasp=grasp, lift=lift, approach_path=tuple(path),
                         lift_path=tuple(lift_path), margins=margins, score=score, **fail)

    def _lifted(self, q: np.ndarray, dz: float) -> np.ndarray:
        """``q`` with the (vertical) lift raised by ``dz`` m: the TCP rises by dz exactly."""
        out = np.array(q, dtype=float)
        out[0] += dz * float(self._lift_axis.axis[2])
        return out

    def _lift_line(self, q0: np.ndarray, q1: np.ndarray) -> List[np.ndarray]:
        """Configurations from q0 to q1 (lift-only), at most ``path_step`` apart."""
        n = max(1, int(math.ceil(abs(q1[0] - q0[0]) / self.config.path_step)))
        return [q0 + (q1 - q0) * (k / n) for k in range(n + 1)]

    def _line(self, start: GripperTarget, end: GripperTarget, q_start: np.ndarray,
              obstacles: Obstacles) -> List[np.ndarray] | str:
        """IK along the straight TCP line start -> end (same orientation), lift and elbow
        branch of ``q_start`` kept, each pose the analytic solution nearest the previous
        one; all validated in one batch. A reason string when a pose fails."""
        d = end.position - start.position
        n = max(1, int(math.ceil(float(np.linalg.norm(d)) / self.config.path_step)))
        solver = self.solver
        elbow = np.sign(solver.arm.pitch_signs[1] * q_start[3])
        lim = solver.chain.limits
        out = [q_start]
        targets = [start]
        for k in range(1, n + 1):
            t = start.shifted(d * (k / n))
            Q = analytic_candidates(solver.arm, t, np.array([q_start[0]]))
            if len(Q):
                Q = Q[(np.sign(solver.arm.pitch_signs[1] * Q[:, 3]) == elbow)
                      & np.all((Q >= lim.lower) & (Q <= lim.upper), axis=1)]
            if len(Q) == 0:
                return f"out_of_reach at {k * float(np.linalg.norm(d)) / n:.3f} m along the line"
            step = np.max(np.abs(Q - out[-1]), axis=1)
            best = int(np.argmin(step))
            if step[best] > MAX_PATH_JUMP:
                return "the arm would jump between IK branches"
            out.append(Q[best])
            targets.append(t)
        checks = solver.validate_batch(np.array(out[1:]), targets[1:], obstacles)
        for v in checks:
            if not v.ok:
                return v.describe()
        return out

    # ------------------------------------------------------------ transit
    def transit_path(self, start: Sequence[float], goal: Sequence[float], obstacles: Obstacles
                     ) -> Tuple[Optional[Tuple[np.ndarray, ...]], str]:
        """Joint waypoints from ``start`` to ``goal`` whose linear interpolation stays clear
        (checked every ``transit_step``): straight, else via the lift raised first.
        Returns (waypoints including both ends, "") or (None, reason)."""
        s, g = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        options = [[s, g]]
        for lift in (max(s[0], g[0]), self._lift_hi):
            s_up, g_up = s.copy(), g.copy()
            s_up[0] = g_up[0] = lift
            options.append([s, s_up, g_up, g])
        reason = ""
        for waypoints in options:
            reason = self._clear(waypoints, obstacles)
            if not reason:
                return tuple(waypoints), ""
        return None, reason

    def _clear(self, waypoints: Sequence[np.ndarray], obstacles: Obstacles) -> str:
        samples = []
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            n = max(1, int(math.ceil(float(np.max(np.abs(b - a))) / self.config.transit_step)))
            samples += [a + (b - a) * (k / n) for k in range(1 if samples else 0, n + 1)]
        checks = self.solver.validate_batch(np.array(samples), None, obstacles, check_limits=False)
        for v in checks:
            if not v.ok:
                return f"transit: {v.describe()}"
        return ""


def _blank(centre: np.ndarray) -> dict:
    """Placeholder frame fields of a candidate's plan (plan() fills in the real ones)."""
    return dict(base=Pose2D(0.0, 0.0, 0.0), target_map=centre, target_base=centre)


def _combined_margins(checks: Sequence[Validation], solver: IkSolver) -> Dict[str, float]:
    """Smallest margin (m) per kind over every checked pose: joint limits, reach, and the
    clearances beyond what validation requires."""
    cfg = solver.config
    out = {"joint": min(v.joint_margin_m for v in checks), "reach": min(v.reach_margin for v in checks)}
    for cat in CATEGORIES:
        out[cat] = min(v.clearance[cat] for v in checks) - cfg.required(cat)
    return out
