"""Graph search on the costmap: A* with true motion cost, then shortcuts and smoothing.

Pure Python + numpy. :func:`astar` searches the 8-connected grid of base-centre cells;
a step costs its length (m) times ``1 + weight * cost`` averaged over its two cells
(trapezoid rule), so the cheapest path is the shortest one that keeps clear of obstacles
when there is room; the octile distance is an admissible, consistent heuristic (every
multiplier is >= 1). Diagonal steps may not cut a blocked cell's corner.

Measured on this 2-core machine (``test/time_planning.py``, now ``bench/bench_planner_core.py``;
174 plans from the spawn to approach poses beside the table in 30 generated worlds, CPU
time under a load of ~4):
heapq A* on the full 5 cm grid (202 x 202) expands a median 226 cells; the whole replan
(distance transform, cost, search, shortcuts, smoothing, footprint checks) takes a median
7 ms (p95 14 ms), 3 ms (p95 9 ms) when the costmap has not changed, so neither a coarser
grid nor a vectorised wavefront is needed. The search runs from the goal end: a goal in
a pocket exhausts quickly; a start in one (or a room cut in two) is caught by a coarse
(4 x 4 cells) connectivity test after ``connectivity_check_after`` expansions (12 ms).

:func:`shortcut` then replaces runs of grid steps by straight segments wherever the
segment costs no more than the steps it replaces (string pulling that keeps the cost's
clearance), and :func:`smooth` rounds the corners (Chaikin corner cutting, each cut
checked), before :func:`resample` spaces poses evenly with the heading of travel.
"""
from __future__ import annotations

import heapq
import math
from collections import deque
from dataclasses import dataclass
from typing import Callable, List, Optional, Tuple

import numpy as np

SQRT2 = math.sqrt(2.0)
OCTILE_K = SQRT2 - 2.0  # octile distance = dx + dy + (sqrt 2 - 2) min(dx, dy)
LINE_SAMPLES_PER_CELL = 2  # samples per cell along a segment for line checks
COARSE_BLOCK = 4  # cells per side of a connectivity-check block


@dataclass(frozen=True)
class SearchResult:
    cells: Optional[np.ndarray]  # (K, 2) int cell indices from start to goal; None: unreachable
    cost: float  # m-equivalent motion cost of the path (inf when unreachable)
    expansions: int  # cells expanded


def motion_multiplier(cost: np.ndarray, lethal: np.ndarray, weight: float) -> np.ndarray:
    """Per-cell cost multiplier ``1 + weight * cost``; +inf where lethal."""
    mult = 1.0 + weight * np.asarray(cost, dtype=float)
    return np.where(lethal, np.inf, mult)


@dataclass(frozen=True)
class SearchGrid:
    """A multiplier grid ready for :func:`astar`: row-major Python floats with a border of
    blocked cells (so steps need no bounds checks). Build once per costmap change."""
    values: List[float]
    nx: int
    ny: int

    @classmethod
    def of(cls, mult: np.ndarray) -> "SearchGrid":
        m = np.asarray(mult, dtype=float)
        nx, ny = m.shape
        padded = np.full((nx + 2, ny + 2), np.inf)
        padded[1:-1, 1:-1] = m
        return cls(padded.ravel().tolist(), nx, ny)


def astar(mult, start: Tuple[int, int], goal: Tuple[int, int], resolution: float = 1.0,
          check_after: int = 0, still_possible: Optional[Callable[[], bool]] = None) -> SearchResult:
    """Cheapest 8-connected path of cells from ``start`` to ``goal`` on ``mult`` (an array
    or a :class:`SearchGrid` of per-cell multipliers >= 1, +inf blocked); cost in units
    of ``resolution`` (m per cell).

    ``still_possible`` (optional) is asked once, after ``check_after`` expansions: False
    gives up (no path), sparing a search of everything reachable when a cheaper test
    proves the goal unreachable."""
    grid = mult if isinstance(mult, SearchGrid) else SearchGrid.of(mult)
    nx, ny = grid.nx, grid.ny
    w = ny + 2  # padded row length
    m = grid.values
    inf = math.inf
    if not (0 <= start[0] < nx and 0 <= start[1] < ny and 0 <= goal[0] < nx and 0 <= goal[1] < ny):
        return SearchResult(None, inf, 0)
    s = (start[0] + 1) * w + start[1] + 1
    t = (goal[0] + 1) * w + goal[1] + 1
    if m[s] == inf or m[t] == inf:
        return SearchResult(None, inf, 0)
    ti, tj = divmod(t, w)
    g = {s: 0.0}  # sparse: a search usually touches a small part of the room
    parent = {s: s}
    closed = set()
    # offset, length (cells), the two orthogonal cells a diagonal step passes by
    steps = ((1, 1.0, 0, 0), (-1, 1.0, 0, 0), (w, 1.0, 0, 0), (-w, 1.0, 0, 0),
             (w + 1, SQRT2, w, 1), (w - 1, SQRT2, w, -1), (-w + 1, SQRT2, -w, 1), (-w - 1, SQRT2, -w, -1))
    heap = [(0.0, 0.0, s)]
    pop, push = heapq.heappop, heapq.heappush
    expansions = 0
    found = False
    while heap:
        _, _, u = pop(heap)
        if u in closed:
            continue
        if u == t:
            found = True
            break
        closed.add(u)
        expansions += 1
        if expansions == check_after and still_possible is not None and not still_possible():
            break
        gu, mu = g[u], m[u]
        for off, length, a, b in steps:
            v = u + off
            mv = m[v]
            if mv == inf or v in closed:
                continue
            if a and (m[u + a] == inf or m[u + b] == inf):
                continue
            nv = gu + length * (mu + mv) * 0.5
            if nv < g.get(v, inf):
                g[v] = nv
                parent[v] = u
                vi, vj = divmod(v, w)
                dx = vi - ti if vi > ti else ti - vi
                dy = vj - tj if vj > tj else tj - vj
                hv = dx + dy + OCTILE_K * (dx if dx < dy else dy)
                push(heap, (nv + hv, hv, v))  # ties: the one nearer the goal first
    if not found:
        return SearchResult(None, inf, expansions)
    chain = [t]
    while chain[-1] != s:
        chain.append(parent[chain[-1]])
    flat = np.array(chain[::-1], dtype=np.int64)
    cells = np.stack(np.divmod(flat, w), axis=1) - 1
    return SearchResult(cells, g[t] * resolution, expansions)


def coarse_components(blocked: np.ndarray, block: int = COARSE_BLOCK) -> np.ndarray:
    """Connected components (8-connected) of blocks of ``block`` x ``block`` cells, a block
    free when any of its cells is: labels (>= 0; -1 for a fully blocked block).

    Two cells connected on the fine grid are in blocks with the same label, so different
    labels prove that no fine path exists (the converse does not hold).
    """
    b = np.asarray(blocked, dtype=bool)
    nx, ny = b.shape
    bx, by = -(-nx // block), -(-ny // block)
    pad = np.ones((bx * block, by * block), dtype=bool)
    pad[:nx, :ny] = b
    free = ~pad.reshape(bx, block, by, block).all(axis=(1, 3))
    labels = np.full((bx, by), -1, dtype=np.int64)
    free_list = free.tolist()
    lab = labels.tolist()
    current = 0
    for i0 in range(bx):
        for j0 in range(by):
            if not free_list[i0][j0] or lab[i0][j0] >= 0:
                continue
            lab[i0][j0] = current
            queue = deque([(i0, j0)])
            while queue:
                i, j = queue.popleft()
                for di in (-1, 0, 1):
                    ii = i + di
                    if ii < 0 or ii >= bx:
                        continue
                    row_free, row_lab = free_list[ii], lab[ii]
                    for dj in (-1, 0, 1):
                        jj = j + dj
                        if 0 <= jj < by and row_free[jj] and row_lab[jj] < 0:
                            row_lab[jj] = current
                            queue.append((ii, jj))
            current += 1
    return np.array(lab, dtype=np.int64)


def segment_cost(mult: np.ndarray, resolution: float, origin: Tuple[float, float],
                 a: np.ndarray, b: np.ndarray) -> float:
    """Motion cost (m-equivalent) of the straight segment a -> b (map, m) on ``mult``
    (sampled twice per cell); +inf if it leaves the grid or crosses a blocked cell."""
    length = float(math.hypot(b[0] - a[0], b[1] - a[1]))
    n = max(int(math.ceil(length / resolution * LINE_SAMPLES_PER_CELL)), 1)
    t = (np.arange(n) + 0.5) / n
    xs = a[0] + t * (b[0] - a[0])
    ys = a[1] + t * (b[1] - a[1])
    ix = np.floor((xs - origin[0]) / resolution).astype(np.int64)
    iy = np.floor((ys - origin[1]) / resolution).astype(np.int64)
    nx, ny = mult.shape
    if ix.min() < 0 or iy.min() < 0 or ix.max() >= nx or iy.max() >= ny:
        return math.inf
    vals = mult[ix, iy]
    return float(vals.sum() * length / n)


def segment_cells(resolution: float, origin: Tuple[float, float], a: np.ndarray,
                  b: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Every cell (ix, iy) the segment a -> b (m) passes through, exactly: the segment is
    cut where it crosses grid lines, and each piece's midpoint names its cell."""
    ax, ay = (float(a[0]) - origin[0]) / resolution, (float(a[1]) - origin[1]) / resolution
    bx, by = (float(b[0]) - origin[0]) / resolution, (float(b[1]) - origin[1]) / resolution
    ts = [np.array([0.0, 1.0])]
    for p, q in ((ax, bx), (ay, by)):
        if abs(q - p) > 1e-12:
            lines = np.arange(math.ceil(min(p, q)), math.floor(max(p, q)) + 1)
            ts.append((lines - p) / (q - p))
    t = np.unique(np.clip(np.concatenate(ts), 0.0, 1.0))
    mid = (t[:-1] + t[1:]) / 2.0 if len(t) > 1 else t
    ix = np.floor(ax + mid * (bx - ax)).astype(np.int64)
    iy = np.floor(ay + mid * (by - ay)).astype(np.int64)
    return ix, iy


def segment_free(blocked: np.ndarray, resolution: float, origin: Tuple[float, float],
                 a: np.ndarray, b: np.ndarray) -> bool:
    """True when the segment a -> b (m) passes through no blocked cell (exact traversal)."""
    ix, iy = segment_cells(resolution, origin, a, b)
    nx, ny = blocked.shape
    if ix.min() < 0 or iy.min() < 0 or ix.max() >= nx or iy.max() >= ny:
        return False
    return not bool(blocked[ix, iy].any())


def _segments_cost(mult: np.ndarray, resolution: float, origin: Tuple[float, float],
                   starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """:func:`segment_cost` of each segment ``starts[k] -> ends[k]`` (K, 2 each), at once."""
    length = np.hypot(ends[:, 0] - starts[:, 0], ends[:, 1] - starts[:, 1])
    n = np.maximum(np.ceil(length / resolution * LINE_SAMPLES_PER_CELL).astype(np.int64), 1)
    seg = np.repeat(np.arange(len(ends)), n)
    first = np.cumsum(n) - n
    t = (np.arange(int(n.sum())) - first[seg] + 0.5) / n[seg]
    xs = starts[seg, 0] + t * (ends[seg, 0] - starts[seg, 0])
    ys = starts[seg, 1] + t * (ends[seg, 1] - starts[seg, 1])
    ix = np.floor((xs - origin[0]) / resolution).astype(np.int64)
    iy = np.floor((ys - origin[1]) / resolution).astype(np.int64)
    nx, ny = mult.shape
    inside = (ix >= 0) & (iy >= 0) & (ix < nx) & (iy < ny)
    vals = np.full(len(xs), np.inf)
    vals[inside] = mult[ix[inside], iy[inside]]
    return np.bincount(seg, weights=vals, minlength=len(ends)) * length / n


def polyline_costs(mult: np.ndarray, resolution: float, origin: Tuple[float, float],
                   points: np.ndarray) -> np.ndarray:
    """Cumulative motion cost (m-equivalent) along a polyline's vertices (N,) from 0, each
    segment sampled like :func:`segment_cost`."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return np.zeros(len(pts))
    per_segment = _segments_cost(mult, resolution, origin, pts[:-1], pts[1:])
    return np.concatenate([[0.0], np.cumsum(per_segment)])


def segment_costs_from(mult: np.ndarray, resolution: float, origin: Tuple[float, float],
                       a: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """:func:`segment_cost` of the segments from ``a`` to each of ``ends`` (K, 2), at once."""
    ends = np.asarray(ends, dtype=float).reshape(-1, 2)
    return _segments_cost(mult, resolution, origin, np.broadcast_to(a, ends.shape), ends)


def shortcut(points: np.ndarray, mult: np.ndarray, resolution: float, origin: Tuple[float, float],
             tolerance: float = 0.0, patience: int = 8) -> np.ndarray:
    """String pulling that keeps clearance: from each kept vertex, the farthest later
    vertex whose straight segment costs at most ``(1 + tolerance)`` times the path it
    replaces plus one cell's worth (the sampling's own noise), looking past at most
    ``patience`` refused vertices in a row. (N, 2) -> (M, 2)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) <= 2:
        return pts.copy()
    along = polyline_costs(mult, resolution, origin, pts)
    keep = [0]
    i = 0
    n = len(pts)
    while i < n - 1:
        direct = segment_costs_from(mult, resolution, origin, pts[i], pts[i + 1:])
        ok = direct <= (along[i + 1:] - along[i]) * (1.0 + tolerance) + resolution
        ok[0] = True  # the next vertex is always reachable along the path itself
        best = 0
        misses = 0
        for k in range(1, len(ok)):
            if ok[k]:
                best, misses = k, 0
            else:
                misses += 1
                if misses > patience:
                    break
        i += best + 1
        keep.append(i)
    return pts[keep]


def smooth(points: np.ndarray, blocked: np.ndarray, resolution: float, origin: Tuple[float, float],
           iterations: int = 4, max_cut: float = 0.3) -> np.ndarray:
    """Chaikin corner cutting: each interior corner is replaced by two points a quarter of
    the way along its segments (at most ``max_cut`` m from the corner), when the cut
    segment crosses no blocked cell, else by a smaller cut (halved down to a cell) that
    does; endpoints stay. (N, 2) -> (M, 2)."""
    pts = np.asarray(points, dtype=float)
    for _ in range(max(int(iterations), 0)):
        if len(pts) <= 2:
            break
        out = [pts[0]]
        for k in range(1, len(pts) - 1):
            prev, here, nxt = pts[k - 1], pts[k], pts[k + 1]
            d_in = here - prev
            d_out = nxt - here
            l_in, l_out = float(np.hypot(*d_in)), float(np.hypot(*d_out))
            if l_in < 1e-9 or l_out < 1e-9:
                out.append(here)
                continue
            cut_in, cut_out = min(0.25 * l_in, max_cut), min(0.25 * l_out, max_cut)
            while True:
                a = here - d_in / l_in * cut_in
                b = here + d_out / l_out * cut_out
                if segment_free(blocked, resolution, origin, a, b):
                    out.extend([a, b])
                    break
                cut_in, cut_out = cut_in / 2.0, cut_out / 2.0
                if max(cut_in, cut_out) < resolution:
                    out.append(here)  # no room to round this corner
                    break
        out.append(pts[-1])
        pts = np.array(out)
    return pts


def resample(points: np.ndarray, spacing: float) -> np.ndarray:
    """(N, 2) polyline -> (M, 3) poses [x, y, yaw] about ``spacing`` m apart (each segment
    split evenly, vertices kept), yaw the direction of travel (the last pose keeps the
    last segment's)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) == 0:
        return np.zeros((0, 3))
    if len(pts) == 1:
        return np.array([[pts[0, 0], pts[0, 1], 0.0]])
    out: List[np.ndarray] = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        length = float(np.hypot(*(b - a)))
        if length < 1e-9:
            continue
        n = max(int(math.ceil(length / spacing)), 1)
        t = (np.arange(1, n + 1) / n)[:, None]
        out.append(a + t * (b - a))
    xy = np.concatenate(out)
    if len(xy) == 1:
        return np.array([[xy[0, 0], xy[0, 1], 0.0]])
    d = np.diff(xy, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    yaw = np.append(yaw, yaw[-1])
    return np.column_stack([xy, yaw])
