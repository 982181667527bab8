"""The shortest drive of the real footprint on the true map, by a search over a state lattice.

The base is a skid-steer: it drives straight along its heading (forward or back) and turns
on the spot about its turning point P, ``TURNING_POINT_AHEAD`` ahead of base_link. The
lattice has P on a square grid (``cell`` m) and the heading in one of the directions of
the grid vectors (i, j) with |i|, |j| <= 3 (32 headings, 8-18 degrees apart), so a
straight drive goes from grid point to grid point. A state is free when the footprint
(the 0.5 x 0.5 m rectangle against the walls, the table top and the cubes; the wheels'
collision discs against the walls, the cubes and the table's legs) has a gap > 0 there; a
turn between neighbouring headings is an edge when the footprint is free at every
``sweep_step`` of it. Edge costs are base_link's path length: a straight drive's length,
and ``TURNING_POINT_AHEAD`` x the angle of a turn (base_link's arc about P). The start and
the goal join the lattice at the grid point nearest their P (at most ``cell`` / sqrt(2)
off), turning on the spot from their own heading to the two lattice headings either side.

Dijkstra (scipy's csgraph) gives the shortest lattice drive. It is a drive the base can
make (checked at each lattice pose, ``cell`` to 3.2 ``cell`` apart, and at each
``sweep_step`` of a turn), so it is no shorter than the shortest drive by more than the
snapping at its two ends; it is longer by the lattice's detours (a direction between
two lattice headings is driven as two straight pieces and a turn), which the figure at two
resolutions bounds (``navgrasp_eval`` README). Evaluation only; no autonomy node imports this.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import SemanticMap
from navgrasp_common.core.world_gen import point_rect_distance

from .nav_geometry import (HALF_LENGTH, HALF_WIDTH, TURNING_POINT_AHEAD, WHEEL_CENTRES, WHEEL_RADIUS, Rect,
                           cube_rects, table_rect)

LATTICE_REACH = 3  # grid vectors (i, j) with |i|, |j| <= this: 32 headings


@dataclass(frozen=True)
class Drive:
    """The shortest lattice drive: base_link's path length (m; inf when there is none) and
    its poses (K, 3) (x, y, yaw of base_link: the start, each lattice state, the goal; none
    when there is no drive)."""
    length: float
    poses: np.ndarray


def lattice_headings(reach: int = LATTICE_REACH) -> Tuple[np.ndarray, np.ndarray]:
    """The grid vectors (H, 2) (primitive, |i|, |j| <= ``reach``) sorted by angle, and their angles (H,)."""
    vecs = [(i, j) for i in range(-reach, reach + 1) for j in range(-reach, reach + 1)
            if (i or j) and math.gcd(abs(i), abs(j)) == 1]
    vecs.sort(key=lambda v: math.atan2(v[1], v[0]) % (2.0 * math.pi))
    arr = np.array(vecs, dtype=int)
    return arr, np.arctan2(arr[:, 1], arr[:, 0]) % (2.0 * math.pi)


def _obstacles(world: SemanticMap) -> Tuple[List[Rect], List[Rect]]:
    """(rectangles the footprint rectangle must not meet, rectangles the wheel discs must not meet)."""
    cubes = cube_rects(world)
    t = world.table
    legs = [(lx, ly, t.pose.yaw, t.leg_size / 2.0, t.leg_size / 2.0) for lx, ly in t.legs]
    return [table_rect(world), *cubes], [*cubes, *legs]


def _rect_overlaps(px: np.ndarray, py: np.ndarray, yaw: float, rect: Rect) -> np.ndarray:
    """The footprint rectangle (base_link at px, py, heading yaw) overlaps ``rect`` (separating axes)."""
    cx, cy, ryaw, hx, hy = rect
    dx, dy = px - cx, py - cy
    b = ((math.cos(yaw), math.sin(yaw)), (-math.sin(yaw), math.cos(yaw)))
    r = ((math.cos(ryaw), math.sin(ryaw)), (-math.sin(ryaw), math.cos(ryaw)))
    overlap = np.ones(px.shape, dtype=bool)
    for ax, ay in (*b, *r):
        reach = (HALF_LENGTH * abs(ax * b[0][0] + ay * b[0][1]) + HALF_WIDTH * abs(ax * b[1][0] + ay * b[1][1])
                 + hx * abs(ax * r[0][0] + ay * r[0][1]) + hy * abs(ax * r[1][0] + ay * r[1][1]))
        overlap &= np.abs(ax * dx + ay * dy) < reach
    return overlap


def free_mask(world: SemanticMap, px: np.ndarray, py: np.ndarray, yaw: float,
              ahead: float = TURNING_POINT_AHEAD) -> np.ndarray:
    """For turning points (px, py) (arrays of one shape) at heading ``yaw``: is the footprint
    clear of the walls, the table and the cubes (a gap > 0)?"""
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = px - ahead * c, py - ahead * s  # base_link
    w = world.room.walls
    corners = [(sx * HALF_LENGTH, sy * HALF_WIDTH) for sx in (1, -1) for sy in (1, -1)]
    ext = [(c * lx - s * ly, s * lx + c * ly, 0.0) for lx, ly in corners]
    ext += [(c * lx - s * ly, s * lx + c * ly, WHEEL_RADIUS) for lx, ly in WHEEL_CENTRES]
    x_hi = max(ox + r for ox, _, r in ext)
    x_lo = min(ox - r for ox, _, r in ext)
    y_hi = max(oy + r for _, oy, r in ext)
    y_lo = min(oy - r for _, oy, r in ext)
    free = (bx + x_hi < w.x_max) & (bx + x_lo > w.x_min) & (by + y_hi < w.y_max) & (by + y_lo > w.y_min)
    body_rects, wheel_rects = _obstacles(world)
    reach = math.hypot(HALF_LENGTH, HALF_WIDTH) + 2.0 * WHEEL_RADIUS
    for rect in body_rects:
        near = np.hypot(bx - rect[0], by - rect[1]) < reach + math.hypot(rect[3], rect[4])
        if near.any():
            free[near] &= ~_rect_overlaps(bx[near], by[near], yaw, rect)
    wheels = [(bx + c * lx - s * ly, by + s * lx + c * ly) for lx, ly in WHEEL_CENTRES]
    for rect in wheel_rects:
        near = np.hypot(bx - rect[0], by - rect[1]) < reach + math.hypot(rect[3], rect[4])
        if near.any():
            for wx, wy in wheels:
                free[near] &= point_rect_distance(wx[near], wy[near], Pose2D(*rect[:3]), rect[3:]) > WHEEL_RADIUS
    return free


def _sweep_free(world: SemanticMap, px: np.ndarray, py: np.ndarray, yaw0: float, yaw1: float,
                sweep_step: float, ahead: float, ends: bool = True) -> np.ndarray:
    """The footprint is free at every ``sweep_step`` of the turn on the spot yaw0 -> yaw1
    (the two ends included unless ``ends`` is False: the caller has checked them)."""
    n = max(1, int(math.ceil(abs(yaw1 - yaw0) / sweep_step)))
    ok = np.ones(np.shape(px), dtype=bool)
    yaws = np.linspace(yaw0, yaw1, n + 1)
    for yaw in yaws if ends else yaws[1:-1]:
        ok &= free_mask(world, px, py, float(yaw), ahead)
    return ok


def _bracket(angles: np.ndarray, yaw: float) -> Tuple[int, int, float, float]:
    """Indices of the lattice headings either side of ``yaw`` and the signed turns (rad) to them."""
    h = len(angles)
    a = yaw % (2.0 * math.pi)
    hi = int(np.searchsorted(angles, a, side="left")) % h
    lo = (hi - 1) % h
    to_lo = -((a - angles[lo]) % (2.0 * math.pi))
    to_hi = (angles[hi] - a) % (2.0 * math.pi)
    return lo, hi, to_lo, to_hi


def shortest_drive(world: SemanticMap, start: Sequence[float], goal: Sequence[float], cell: float = 0.025,
                   reach: int = LATTICE_REACH, sweep_step: float = math.radians(2.0),
                   ahead: float = TURNING_POINT_AHEAD) -> Drive:
    """The shortest lattice drive from ``start`` to ``goal`` (base_link x, y, yaw each) in
    ``world`` (the true map): see the module's docstring."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    vecs, angles = lattice_headings(reach)
    h = len(angles)
    w = world.room.walls
    nx = int(math.floor((w.x_max - w.x_min) / cell))
    ny = int(math.floor((w.y_max - w.y_min) / cell))
    xs = w.x_min + cell * (np.arange(nx) + 0.5)
    ys = w.y_min + cell * (np.arange(ny) + 0.5)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    free = np.stack([free_mask(world, gx, gy, float(a), ahead) for a in angles])  # (H, nx, ny)
    n_grid = nx * ny
    index = np.arange(h * n_grid).reshape(h, nx, ny)
    rows: List[np.ndarray] = []
    cols: List[np.ndarray] = []
    costs: List[np.ndarray] = []

    def add(a: np.ndarray, b: np.ndarray, cost: np.ndarray) -> None:
        rows.extend((a, b))
        cols.extend((b, a))
        costs.extend((cost, cost))

    for k, (i, j) in enumerate(vecs):  # straight drives: both ways along the heading
        if i < 0 or (i == 0 and j < 0):
            continue  # the opposite heading's drives are the same segments; each heading adds its own
        for kk in (k, int(np.flatnonzero((vecs[:, 0] == -i) & (vecs[:, 1] == -j))[0])):
            src = (slice(max(0, -i), nx - max(0, i)), slice(max(0, -j), ny - max(0, j)))
            dst = (slice(max(0, i), nx - max(0, -i)), slice(max(0, j), ny - max(0, -j)))
            ok = free[kk][src] & free[kk][dst]
            a, b = index[kk][src][ok], index[kk][dst][ok]
            add(a, b, np.full(a.size, cell * math.hypot(i, j)))
    for k in range(h):  # turns on the spot between neighbouring headings
        k1 = (k + 1) % h
        span = (angles[k1] - angles[k]) % (2.0 * math.pi)
        both = free[k] & free[k1]
        ok = np.zeros_like(both)
        ok[both] = _sweep_free(world, gx[both], gy[both], float(angles[k]), float(angles[k]) + span, sweep_step,
                               ahead, ends=False)  # both ends are free[k], free[k1]
        add(index[k][ok], index[k1][ok], np.full(int(ok.sum()), ahead * span))

    def join(pose: Sequence[float], node: int) -> Optional[Tuple[int, int]]:
        x, y, yaw = (float(v) for v in pose)
        px, py = x + ahead * math.cos(yaw), y + ahead * math.sin(yaw)
        ix, iy = int(round((px - xs[0]) / cell)), int(round((py - ys[0]) / cell))
        if not (0 <= ix < nx and 0 <= iy < ny):
            return None
        lo, hi, to_lo, to_hi = _bracket(angles, yaw)
        p = (np.array([xs[ix]]), np.array([ys[iy]]))
        for k, turn in ((lo, to_lo), (hi, to_hi)):
            if _sweep_free(world, *p, yaw, yaw + turn, sweep_step, ahead)[0]:
                add(np.array([node]), np.array([index[k, ix, iy]]), np.array([ahead * abs(turn)]))
        return ix, iy

    source, sink = h * n_grid, h * n_grid + 1
    start_cell, goal_cell = join(start, source), join(goal, sink)
    if start_cell is None or goal_cell is None:
        return Drive(math.inf, np.zeros((0, 3)))
    graph = coo_matrix((np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(h * n_grid + 2, h * n_grid + 2)).tocsr()
    dist, previous = dijkstra(graph, indices=source, return_predecessors=True)
    if not math.isfinite(dist[sink]):
        return Drive(math.inf, np.zeros((0, 3)))
    chain = []
    node = int(previous[sink])
    while node != source and node >= 0:
        chain.append(node)
        node = int(previous[node])
    k, rest = np.divmod(np.array(chain[::-1]), n_grid)
    ix, iy = np.divmod(rest, ny)
    yaw = angles[k]
    poses = np.column_stack([xs[ix] - ahead * np.cos(yaw), ys[iy] - ahead * np.sin(yaw), yaw])
    return Drive(float(dist[sink]), np.vstack([np.asarray(start, float), poses, np.asarray(goal, float)]))
