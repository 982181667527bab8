"""Where the base should stand to grasp the target, checked against base pose error.

Pure numpy. The base faces a table edge (the long edge nearest the target first, as the
world generator's approach pose; the other edges only when that fails; an edge whose
base pose has less than ``approach_room`` to the wall behind it only after the others,
since the base cannot drive in straight there, and there it must keep ``turn_room`` to every
wall: it arrives along the edge and turns in place where it stops), standing square
to it and level with the target along it. How far from the edge comes from the arm: every
front gap from ``min_front_gap`` (the base's front at least 8 cm from the edge) to
``max_front_gap`` is planned (:class:`~arm_control.core.grasp.GraspPlanner`) and the gaps
are ranked by their grasp's margin (leximin). The best is then **checked** over the
tolerance box: the base off by up to ``position_tolerance`` forward and sideways and
``yaw_tolerance`` in heading, sampled on a 3 x 3 x 3 grid (its corners, edge midpoints,
face centres and centre). At each sampled pose the grasp is re-planned, as the node will
do from where the base really stopped (the nominal grasp kind first, then the others). A
gap whose box has a sample without a valid grasp, or with the base touching the table, is
refused and the next best is checked; when none passes, the result says why
(``reason``). A current base goal passed as ``keep`` stays when it passes the same checks
for the new estimate (the base is not moved on by centimetres for a better margin).

:func:`needs_new_base_goal` is the node's rule for a changed target estimate: a new base
goal when the estimate moved more than ``replan_distance`` from the one the goal was
computed for (half the tolerance box: the rest is left for the base's own error).

Frames: map. Units: m, rad.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import SemanticMap, Table

from .collision import box_distance_lower_bound
from .grasp import GraspPlan, GraspPlanner

LONG_PLUS, LONG_MINUS, SHORT_PLUS, SHORT_MINUS = "long+y", "long-y", "short+x", "short-x"
FOOTPRINT_HALF_HEIGHT = 0.05  # m, the footprints are compared as thin boxes


@dataclass(frozen=True)
class PlacementConfig:
    """Base placement settings. Units: m, rad."""
    min_front_gap: float = 0.08  # m, least gap between the base's front and the table edge
    max_front_gap: float = 0.40  # m, farthest gap tried
    gap_step: float = 0.02  # m
    footprint_front: float = 0.25  # m, base_link to the front of the base (wheels included)
    footprint_back: float = 0.25  # m
    footprint_half_width: float = 0.25  # m, wheels included
    position_tolerance: float = 0.05  # m, base error forward and sideways the grasp must survive
    yaw_tolerance: float = math.radians(3.0)  # rad, heading error the grasp must survive
    tolerance_samples: int = 3  # per axis of the tolerance box (3: corners, edges, faces, centre)
    long_edges_only: bool = True  # only the long edges (the world generator's approach side)
    obstacle_clearance: float = 0.05  # m, nominal footprint from mapped cubes and walls
    approach_room: float = 0.90  # m, wall distance behind a base pose that the final drive in needs
    turn_room: float = 0.42  # m, wall distance a base pose without approach_room keeps: the base turns there
    replan_distance: float = 0.025  # m, target estimate change that calls for a new base goal


@dataclass(frozen=True)
class BasePlacement:
    """A base goal and the analysis behind it (``ok`` False: ``reason`` says why)."""
    ok: bool
    reason: str
    pose: Optional[Pose2D]  # map
    target_map: np.ndarray  # (3,) the estimate this goal is for
    edge: str = ""  # which table edge the base faces
    front_gap: float = math.nan  # m, nominal base front to table edge
    target_distance: float = math.nan  # m, base_link to the target, horizontally
    plan: Optional[GraspPlan] = None  # the nominal grasp
    worst_score: Tuple[float, ...] = ()  # leximin margins (m) of the worst sample
    worst_offset: Tuple[float, float, float] = (0.0, 0.0, 0.0)  # m, m, rad: where that was
    samples: int = 0  # grasp plans evaluated
    gaps: Tuple[Tuple[float, float], ...] = field(default=())  # (front gap, nominal margin) of every valid gap, m

    @property
    def worst_margin(self) -> float:
        return self.worst_score[0] if self.worst_score else -math.inf


def _edges(table: Table, local: Tuple[float, float], long_only: bool) -> List[str]:
    """Edges to try, nearest the target first (the nearest long edge always first)."""
    tx, ty = local
    half_l, half_d = table.size[0] / 2.0, table.size[1] / 2.0
    longs = sorted([(half_d - ty, LONG_PLUS), (half_d + ty, LONG_MINUS)])
    shorts = sorted([(half_l - tx, SHORT_PLUS), (half_l + tx, SHORT_MINUS)])
    out = [e for _, e in longs]
    if not long_only:
        out += [e for _, e in shorts]
    return out


def _roomy_first(edges: List[str], table: Table, local: Tuple[float, float], smap: Optional[SemanticMap],
                 config: PlacementConfig) -> List[str]:
    """``edges`` with those whose nearest base pose has less than ``approach_room`` to the
    wall behind it moved to the end (kept in order): the base drives in straight, and
    turns before that; by a wall it has no room for either."""
    if smap is None:
        return edges

    def cramped(edge: str) -> bool:
        pose = pose_facing_edge(table, local, edge, config.min_front_gap + config.footprint_front)
        return smap.room.walls.room_behind(pose.x, pose.y, pose.yaw) < config.approach_room
    return sorted(edges, key=cramped)


def pose_facing_edge(table: Table, local: Tuple[float, float], edge: str, distance: float) -> Pose2D:
    """Base pose (map) ``distance`` m from ``edge`` (base_link to the edge line), facing
    the table, level with the target's table-frame coordinates ``local`` along the edge."""
    tx, ty = local
    half_l, half_d = table.size[0] / 2.0, table.size[1] / 2.0
    if edge == LONG_PLUS:
        rel = Pose2D(tx, half_d + distance, -math.pi / 2.0)
    elif edge == LONG_MINUS:
        rel = Pose2D(tx, -half_d - distance, math.pi / 2.0)
    elif edge == SHORT_PLUS:
        rel = Pose2D(half_l + distance, ty, math.pi)
    else:
        rel = Pose2D(-half_l - distance, ty, 0.0)
    return table.pose.compose(rel)


def edge_faced(table: Table, pose: Pose2D) -> str:
    """The table edge a base at ``pose`` faces (by its heading in the table frame)."""
    rel = math.atan2(math.sin(pose.yaw - table.pose.yaw), math.cos(pose.yaw - table.pose.yaw))
    headings = {LONG_PLUS: -math.pi / 2.0, LONG_MINUS: math.pi / 2.0, SHORT_PLUS: math.pi, SHORT_MINUS: 0.0}
    return min(headings, key=lambda e: abs(math.atan2(math.sin(rel - headings[e]), math.cos(rel - headings[e]))))


def _rect(pose: Pose2D, front: float, back: float, half_width: float):
    """Centre, rotation and half extents of a footprint rectangle as a thin 3D box."""
    cx, cy = pose.apply((front - back) / 2.0, 0.0)
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.array([cx, cy, 0.0]), R, np.array([(front + back) / 2.0, half_width, FOOTPRINT_HALF_HEIGHT])


def footprint_gap(pose: Pose2D, config: PlacementConfig, other: Pose2D, half: Tuple[float, float]) -> float:
    """Least distance (m, lower bound, 0 when touching) between the base footprint at
    ``pose`` and a rectangle centred at ``other`` with half extents ``half``."""
    cA, RA, hA = _rect(pose, config.footprint_front, config.footprint_back, config.footprint_half_width)
    cB, RB, hB = _rect(other, half[0], half[0], half[1])
    return float(box_distance_lower_bound(cA[None], RA[None], hA[None], cB[None], RB[None], hB[None], 32)[0])


def _blocked(pose: Pose2D, smap: Optional[SemanticMap], config: PlacementConfig) -> str:
    """Why the nominal footprint cannot stand at ``pose`` ("" when it can)."""
    if smap is None:
        return ""
    corners = [pose.apply(x, y) for x in (config.footprint_front, -config.footprint_back)
               for y in (config.footprint_half_width, -config.footprint_half_width)]
    walls = smap.room.walls
    if not all(walls.contains(x, y, config.obstacle_clearance) for x, y in corners):
        return "footprint too close to a wall"
    if walls.room_behind(pose.x, pose.y, pose.yaw) < config.approach_room \
            and not walls.contains(pose.x, pose.y, config.turn_room):
        return "no room to turn by the wall (and none behind to drive in straight)"
    for obs in smap.obstacles:
        if footprint_gap(pose, config, obs.pose, (obs.size[0] / 2.0, obs.size[1] / 2.0)) < config.obstacle_clearance:
            return f"footprint too close to {obs.name}"
    return ""


def tolerance_offsets(config: PlacementConfig) -> List[Tuple[float, float, float]]:
    """(dx m, dy m, dyaw rad) samples of the tolerance box in the base frame, corners first."""
    n = max(2, config.tolerance_samples)
    xs = np.linspace(-config.position_tolerance, config.position_tolerance, n)
    yaws = np.linspace(-config.yaw_tolerance, config.yaw_tolerance, n)
    grid = [(float(x), float(y), float(a)) for x, y, a in itertools.product(xs, xs, yaws)]

    def inner(o):  # corners (all extreme) first, the centre last
        return -sum(abs(v) > 1e-12 for v in o)
    return sorted(grid, key=inner)


class BasePlacer:
    """Base goals for grasping, with one grasp planner (one robot)."""

    def __init__(self, planner: GraspPlanner, config: PlacementConfig = PlacementConfig()):
        self.planner = planner
        self.config = config

    def place(self, target_map: Sequence[float], table: Table, smap: Optional[SemanticMap] = None,
              keep: Optional[Pose2D] = None) -> BasePlacement:
        """The base goal (map) from which the cylinder at ``target_map`` is graspable with
        the most worst-case margin over the tolerance box; ``keep`` (the current base goal)
        itself when it still passes for this estimate (the base is not sent a few
        centimetres on for a better margin)."""
        cfg = self.config
        target = np.asarray(target_map, dtype=float)
        if keep is not None:
            kept = self._kept(target, table, smap, keep)
            if kept is not None:
                return kept
        local = table.to_local(float(target[0]), float(target[1]))
        gaps = np.arange(cfg.min_front_gap, cfg.max_front_gap + 1e-9, cfg.gap_step)
        reasons = []
        samples = 0
        for edge in _roomy_first(_edges(table, local, cfg.long_edges_only), table, local, smap, cfg):
            nominal = []
            for gap in gaps:
                pose = pose_facing_edge(table, local, edge, float(gap) + cfg.footprint_front)
                blocked = _blocked(pose, smap, cfg)
                if blocked:
                    reasons.append(f"{edge} gap {gap:.2f}: {blocked}")
                    continue
                plan = self.planner.plan(target, pose, table)
                samples += 1
                if plan.ok:
                    nominal.append((plan.score, float(gap), pose, plan))
                else:
                    reasons.append(f"{edge} gap {gap:.2f}: {plan.reason}")
            if not nominal:
                continue
            nominal.sort(key=lambda item: item[0], reverse=True)
            table_rect = (table.size[0] / 2.0, table.size[1] / 2.0)
            summary = tuple(sorted((gap, score[0]) for score, gap, _, _ in nominal))
            for score, gap, pose, plan in nominal:  # the most nominal margin first
                worst, where, n, why = self._worst_case(target, pose, table, table_rect, plan)
                samples += n
                if why:
                    reasons.append(f"{edge} gap {gap:.2f}: {why}")
                    continue
                return BasePlacement(True, "", pose, target, edge, gap,
                                     pose.distance_to(Pose2D(float(target[0]), float(target[1]), 0.0)),
                                     plan, worst, where, samples, summary)
        reason = "no base pose keeps the grasp valid within the tolerance box"
        if reasons:
            reason += f" ({reasons[-1]})"
        return BasePlacement(False, reason, None, target, samples=samples)

    def _kept(self, target: np.ndarray, table: Table, smap: Optional[SemanticMap],
              pose: Pose2D) -> Optional[BasePlacement]:
        """``pose`` as the placement for ``target`` if it passes every check a new one must
        (footprint, nominal grasp, the tolerance box), else None."""
        if _blocked(pose, smap, self.config):
            return None
        plan = self.planner.plan(target, pose, table)
        if not plan.ok:
            return None
        table_rect = (table.size[0] / 2.0, table.size[1] / 2.0)
        worst, where, n, why = self._worst_case(target, pose, table, table_rect, plan)
        if why:
            return None
        return BasePlacement(True, "", pose, target, edge_faced(table, pose),
                             footprint_gap(pose, self.config, table.pose, table_rect),
                             pose.distance_to(Pose2D(float(target[0]), float(target[1]), 0.0)),
                             plan, worst, where, n + 1)

    def _worst_case(self, target: np.ndarray, pose: Pose2D, table: Table, table_rect, nominal: GraspPlan):
        """(worst score, its offset, plans evaluated, reason) over the tolerance box; the
        reason is "" when every sample has a valid grasp."""
        order = [nominal.candidate] + [c for c in self.planner.config.candidates if c != nominal.candidate]
        worst: Optional[Tuple[float, ...]] = None
        where = (0.0, 0.0, 0.0)
        n = 0
        for offset in tolerance_offsets(self.config):
            moved = pose.compose(Pose2D(*offset))
            if footprint_gap(moved, self.config, table.pose, table_rect) <= 0.0:
                return None, offset, n, f"base touches the table at offset {_fmt(offset)}"
            score = None
            for cand in order:  # as the node will: the best valid grasp (nominal kind first)
                plan = self.planner.plan(target, moved, table, candidates=[cand])
                n += 1
                if plan.ok and (score is None or plan.score > score):
                    score = plan.score
                if score is not None and score[0] >= nominal.margin:
                    break  # as good as at the nominal pose: no other kind can matter here
            if score is None:
                return None, offset, n, f"no valid grasp at offset {_fmt(offset)}"
            if worst is None or score < worst:
                worst, where = score, offset
        return worst, where, n, ""


def _fmt(offset: Tuple[float, float, float]) -> str:
    return f"({offset[0]:+.3f} m, {offset[1]:+.3f} m, {math.degrees(offset[2]):+.1f} deg)"


def needs_new_base_goal(placement: Optional[BasePlacement], target_map: Sequence[float],
                        config: PlacementConfig = PlacementConfig()) -> bool:
    """True when there is no valid goal yet, or the target estimate moved more than
    ``replan_distance`` (m, horizontally or vertically) from the one the goal is for."""
    if placement is None or not placement.ok:
        return True
    d = np.asarray(target_map, dtype=float) - placement.target_map
    return bool(math.hypot(d[0], d[1]) > config.replan_distance or abs(d[2]) > config.replan_distance)
