"""The costmap: an occupancy grid of the room, inflated for the robot's footprint.

Pure numpy. A :class:`Costmap` is built once from the :class:`SemanticMap` and then fed
LiDAR scans. Its layers, each a boolean grid indexed ``[ix, iy]`` (x first) in the
``map`` frame:

- **static**: the walls (a one-cell border outside their inner faces) and the table: its
  four legs and the top's footprint (the top is above the base, but the base must never
  drive under it, and the stowed arm reaches forward at the top's height). Never changes.
- **movable**: the mapped cubes. A LiDAR beam passing through a cell clears it (the cube
  was pushed away).
- **live**: what the LiDAR sees that the map lacks: beam end points far from every mapped
  obstacle (a pushed cube's new place) are marked; beams passing through a live cell
  unmark it.
- **blocked**: cells marked by a recovery (what stopped the robot); sticky, beams never
  clear them, :meth:`Costmap.clear_blocked` does.

Distances: to the walls, the table and every mapped cube still intact (no cell of it
cleared) they are exact, to the true rectangles; to the other occupied cells (a partly
cleared cube, live and blocked marks) they are the exact Euclidean distance from a cell's
centre to the nearest occupied cell's square (:func:`truncated_distance`), never more
than the distance to the obstacle the cells cover (cells are rasterised conservatively:
every cell an obstacle overlaps). All are clipped at the inflation radius, beyond which
the cost is 0.

Cost (nav2's inflation, in [0, 1]): lethal (1) where the base centre is closer to an
obstacle than the inscribed radius plus a margin; ``exp(-decay * (d - lethal_radius))``
out to the inflation radius, beyond the circumscribed radius so that paths keep clear
when there is room.

Units: metres, radians; the scan's ranges in metres along beams at angles in base_link.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import SemanticMap, Walls

WALL_BORDER_CELLS = 1  # cells of wall drawn outside the room's inner faces
OCCUPANCY_OCCUPIED = 100  # nav_msgs/OccupancyGrid value of an obstacle cell
OCCUPANCY_LETHAL = 99  # the base centre may not be here (within the lethal radius)
OCCUPANCY_MAX_COST = 98  # the highest inflated (non-lethal) value
TABLE_TOP = "table_top"  # the name of the table top's rectangle (map_rects)
RAY_STEP_CELLS = 0.5  # ray tracing samples per cell: one every half cell
OVERLAP_EPS = 1e-9  # m, a cell must overlap an obstacle by more than this to be occupied


@dataclass(frozen=True)
class FootprintConfig:
    """The base's outline in base_link: a rectangle, wheels included (m)."""
    front: float = 0.25  # m, base_link to the front face (base 0.25, front wheels reach x = +0.25)
    rear: float = 0.25  # m, base_link to the rear face
    half_width: float = 0.25  # m, the wheels' outer faces at y = +-(0.225 + 0.05 / 2)
    # m, forward extent checked against the table top (above the base): the base's front by
    # default; the stowed arm's wrist reaches ~0.38 m at the top's height (see the README)
    table_front: float = 0.25
    # the wheels' collision shapes are spheres of the wheel radius at the axles (the
    # simulator's URDF): in the floor plane discs reaching 0.325 m sideways, beyond the
    # rectangle; what an in-place turn sweeps is checked with them too
    wheel_x: float = 0.15  # m, |x| of the axles in base_link
    wheel_y: float = 0.225  # m, |y| of the wheel centres
    wheel_radius: float = 0.10  # m

    def wheel_centres(self) -> np.ndarray:
        """(4, 2) the wheel discs' centres in base_link (m)."""
        return np.array([[sx * self.wheel_x, sy * self.wheel_y] for sx in (1.0, -1.0) for sy in (1.0, -1.0)])

    def reach_from(self, x: float) -> float:
        """Farthest (m) any part of the base (rectangle corners, wheel discs) is from the
        point ``x`` m ahead of base_link: the radius it sweeps turning about that point."""
        corners = math.hypot(max(self.front - x, self.rear + x), self.half_width)
        wheels = max(math.hypot(sx * self.wheel_x - x, self.wheel_y) for sx in (1.0, -1.0)) + self.wheel_radius
        return max(corners, wheels if self.wheel_radius > 0.0 else 0.0)

    @property
    def half_width_with_wheels(self) -> float:
        """How far (m) the base reaches sideways from base_link, wheel discs included."""
        return max(self.half_width, self.wheel_y + self.wheel_radius if self.wheel_radius > 0.0 else 0.0)

    @property
    def inscribed_radius(self) -> float:
        """Largest circle about base_link inside the footprint (m)."""
        return min(self.front, self.rear, self.half_width)

    @property
    def circumscribed_radius(self) -> float:
        """Smallest circle about base_link containing the footprint (m)."""
        return math.hypot(max(self.front, self.rear), self.half_width)


@dataclass(frozen=True)
class LiveLayerConfig:
    """How scans mark and clear cells."""
    mark_hits: int = 2  # scans whose beam ends in a cell before the cell counts as occupied
    max_hits: int = 5  # evidence counter ceiling (so a moved obstacle unmarks in a few scans)
    clear_passes: int = 2  # beams passing through a mapped cube's cell before it is cleared
    explain_distance: float = 0.10  # m, a beam end this close to a mapped obstacle is that obstacle
    clear_stop: float = 0.10  # m, clearing stops this far short of a beam's end point (range noise)
    range_min: float = 0.12  # m, shorter readings are the robot itself (the scanner's torso column)
    sensor_offset: Tuple[float, float] = (0.0, 0.0)  # m, the LiDAR in base_link


@dataclass(frozen=True)
class CostmapConfig:
    resolution: float = 0.05  # m per cell
    lethal_margin: float = 0.06  # m added to the inscribed radius: the lethal radius
    inflation_radius: float = 0.80  # m, cost 0 beyond this distance from every obstacle
    cost_decay: float = 3.0  # 1/m, exponential fall-off of the cost beyond the lethal radius
    footprint: FootprintConfig = field(default_factory=FootprintConfig)
    live: LiveLayerConfig = field(default_factory=LiveLayerConfig)

    @property
    def lethal_radius(self) -> float:
        """Distance (m) to an obstacle below which the base centre may not be."""
        return self.footprint.inscribed_radius + self.lethal_margin


@dataclass(frozen=True)
class Rect:
    """A yawed rectangle on the floor: centre (m), yaw (rad), half extents (m)."""
    cx: float
    cy: float
    yaw: float
    hx: float
    hy: float
    name: str = ""


@dataclass(frozen=True)
class GridGeometry:
    """Cells of ``resolution`` m; cell (0, 0)'s lower corner at (origin_x, origin_y)."""
    origin_x: float  # m
    origin_y: float  # m
    resolution: float  # m
    nx: int
    ny: int

    @property
    def shape(self) -> Tuple[int, int]:
        return (self.nx, self.ny)

    def centres_x(self) -> np.ndarray:
        """(nx,) x (m) of the cell centres."""
        return self.origin_x + self.resolution * (np.arange(self.nx) + 0.5)

    def centres_y(self) -> np.ndarray:
        return self.origin_y + self.resolution * (np.arange(self.ny) + 0.5)

    def world_to_cell(self, x, y):
        """Cell indices (ix, iy) containing map points (m); arrays or ints, unclipped."""
        ix = np.floor((np.asarray(x, dtype=float) - self.origin_x) / self.resolution)
        iy = np.floor((np.asarray(y, dtype=float) - self.origin_y) / self.resolution)
        if ix.ndim == 0:
            return int(ix), int(iy)
        return ix.astype(np.int64), iy.astype(np.int64)

    def cell_to_world(self, ix, iy):
        """Centre (m) of cells (ix, iy)."""
        x = self.origin_x + self.resolution * (np.asarray(ix, dtype=float) + 0.5)
        y = self.origin_y + self.resolution * (np.asarray(iy, dtype=float) + 0.5)
        if x.ndim == 0:
            return float(x), float(y)
        return x, y

    def contains(self, ix, iy):
        """True where (ix, iy) is a cell of the grid."""
        ix, iy = np.asarray(ix), np.asarray(iy)
        out = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        return bool(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class ScanUpdate:
    """What one scan changed."""
    marked: int  # live cells newly occupied
    unmarked: int  # live cells no longer occupied
    cleared: int  # mapped cube cells cleared


def _distinct(values: np.ndarray, counts: bool = False):
    """The distinct values, ascending, and with ``counts`` how often each occurs
    (np.unique's results; its hashing unique cost about 1 ms a call here)."""
    v = np.sort(values)
    keep = np.ones(v.size, dtype=bool)
    keep[1:] = v[1:] != v[:-1]
    if not counts:
        return v[keep]
    starts = np.flatnonzero(keep)
    return v[starts], np.diff(np.append(starts, v.size))


# ---------------------------------------------------------------- geometry helpers
def rect_distance(px, py, rect: Rect) -> np.ndarray:
    """Exact distance (m) from points to a yawed rectangle (0 on or inside it)."""
    c, s = math.cos(rect.yaw), math.sin(rect.yaw)
    dx, dy = np.asarray(px, dtype=float) - rect.cx, np.asarray(py, dtype=float) - rect.cy
    ex = np.abs(c * dx + s * dy) - rect.hx
    ey = np.abs(-s * dx + c * dy) - rect.hy
    return np.hypot(np.maximum(ex, 0.0), np.maximum(ey, 0.0))


def wall_distance(px, py, walls: Walls) -> np.ndarray:
    """Distance (m) from points to the nearest inner wall face (0 outside the room)."""
    px, py = np.asarray(px, dtype=float), np.asarray(py, dtype=float)
    d = np.minimum(np.minimum(px - walls.x_min, walls.x_max - px),
                   np.minimum(py - walls.y_min, walls.y_max - py))
    return np.maximum(d, 0.0)


def rasterize_rect(geometry: GridGeometry, rect: Rect) -> np.ndarray:
    """Boolean grid: the cells whose square overlaps ``rect`` (separating axis test)."""
    out = np.zeros(geometry.shape, dtype=bool)
    c, s = math.cos(rect.yaw), math.sin(rect.yaw)
    ac, as_ = abs(c), abs(s)
    half = geometry.resolution / 2.0 - OVERLAP_EPS  # touching is not overlapping
    ext_x = ac * rect.hx + as_ * rect.hy  # half extents of the rectangle's bounding box
    ext_y = as_ * rect.hx + ac * rect.hy
    ix0, iy0 = geometry.world_to_cell(rect.cx - ext_x, rect.cy - ext_y)
    ix1, iy1 = geometry.world_to_cell(rect.cx + ext_x, rect.cy + ext_y)
    ix0, iy0 = max(ix0, 0), max(iy0, 0)
    ix1, iy1 = min(ix1, geometry.nx - 1), min(iy1, geometry.ny - 1)
    if ix1 < ix0 or iy1 < iy0:
        return out
    gx, gy = geometry.cell_to_world(np.arange(ix0, ix1 + 1)[:, None], np.arange(iy0, iy1 + 1)[None, :])
    dx, dy = gx - rect.cx, gy - rect.cy
    overlap = ((np.abs(dx) < ext_x + half) & (np.abs(dy) < ext_y + half)
               & (np.abs(c * dx + s * dy) < rect.hx + half * (ac + as_))
               & (np.abs(-s * dx + c * dy) < rect.hy + half * (ac + as_)))
    out[ix0:ix1 + 1, iy0:iy1 + 1] = overlap
    return out


def truncated_distance(occupied: np.ndarray, resolution: float, max_distance: float) -> np.ndarray:
    """Exact Euclidean distance (m) from each cell's centre to the nearest occupied cell's
    square (0 in an occupied cell), clipped at ``max_distance``.

    Separable (Felzenszwalb-Huttenlocher style): the squared distance to a cell ``(a, b)``
    cells away is ``f(a)^2 + f(b)^2`` with ``f(k) = max(|k| - 1/2, 0)``. The first pass
    finds each cell's nearest occupied cell along x exactly (running max/min of indices);
    the second takes the minimum over y offsets, only those within the clip distance.
    """
    occ = np.asarray(occupied, dtype=bool)
    nx, ny = occ.shape
    far = np.float32(nx + ny + 2)  # cells, farther than any distance in the grid
    idx = np.arange(nx, dtype=np.float32)[:, None]
    before = np.maximum.accumulate(np.where(occ, idx, -far), axis=0)
    after = np.minimum.accumulate(np.where(occ, idx, 2 * far)[::-1], axis=0)[::-1]
    gap = np.minimum(idx - before, after - idx)  # cells along x to the nearest occupied
    edge = np.maximum(gap - np.float32(0.5), np.float32(0.0))
    g = np.where(gap < far, edge * edge, np.float32(np.inf)).astype(np.float32)
    window = int(math.ceil(max_distance / resolution)) + 1
    d2 = g.copy()
    tmp = np.empty_like(g)
    for k in range(1, min(window, ny - 1) + 1):
        fk = np.float32((k - 0.5) ** 2)
        part = tmp[:, k:]
        np.add(g[:, :-k], fk, out=part)  # occupied k cells to the -y side
        np.minimum(d2[:, k:], part, out=d2[:, k:])
        np.add(g[:, k:], fk, out=part)  # k cells to the +y side
        np.minimum(d2[:, :-k], part, out=d2[:, :-k])
    return np.minimum(np.sqrt(d2) * np.float32(resolution), np.float32(max_distance))


def cost_of_distance(distance: np.ndarray, cfg: CostmapConfig) -> np.ndarray:
    """Cost in [0, 1] of the base centre at ``distance`` (m) from the nearest obstacle."""
    d = np.asarray(distance, dtype=np.float32)
    lethal = cfg.lethal_radius
    decayed = np.exp(-cfg.cost_decay * (d - lethal)).astype(np.float32)
    return np.where(d < lethal, np.float32(1.0),
                    np.where(d < cfg.inflation_radius, decayed, np.float32(0.0))).astype(np.float32)


def map_rects(semantic_map: SemanticMap) -> Tuple[Tuple[Rect, ...], Tuple[Rect, ...]]:
    """(static, movable) rectangles of a semantic map: the table top and legs; the cubes."""
    t = semantic_map.table
    static = [Rect(t.pose.x, t.pose.y, t.pose.yaw, t.size[0] / 2.0, t.size[1] / 2.0, TABLE_TOP)]
    static += [Rect(x, y, t.pose.yaw, t.leg_size / 2.0, t.leg_size / 2.0, f"table_leg{i}")
               for i, (x, y) in enumerate(t.legs)]
    movable = [Rect(o.pose.x, o.pose.y, o.pose.yaw, o.size[0] / 2.0, o.size[1] / 2.0, o.name)
               for o in semantic_map.obstacles]
    return tuple(static), tuple(movable)


# ---------------------------------------------------------------- the costmap
class Costmap:
    """Layers of the room's grid and their combined distance and cost (see the module doc).

    ``revision`` counts changes to any layer; the combined grids are recomputed lazily
    when asked for after a change.
    """

    def __init__(self, semantic_map: SemanticMap, cfg: Optional[CostmapConfig] = None) -> None:
        self.cfg = cfg or CostmapConfig()
        res = self.cfg.resolution
        if not (math.isfinite(res) and res > 0.0):
            raise ValueError(f"costmap resolution must be > 0 m, got {res}")
        self.walls = semantic_map.room.walls
        w = self.walls
        pad = WALL_BORDER_CELLS * res
        nx = int(math.ceil((w.x_max - w.x_min) / res - 1e-9)) + 2 * WALL_BORDER_CELLS
        ny = int(math.ceil((w.y_max - w.y_min) / res - 1e-9)) + 2 * WALL_BORDER_CELLS
        self.geometry = GridGeometry(w.x_min - pad, w.y_min - pad, res, nx, ny)
        self.static_rects, self.cube_rects = map_rects(semantic_map)
        g = self.geometry
        gx, gy = g.cell_to_world(np.arange(nx)[:, None], np.arange(ny)[None, :])
        half = res / 2.0
        # a cell is wall when any part of its square is outside the inner faces
        static = ((gx - half < w.x_min) | (gx + half > w.x_max)
                  | (gy - half < w.y_min) | (gy + half > w.y_max))
        dist = wall_distance(gx, gy, w)
        for rect in self.static_rects:
            static |= rasterize_rect(g, rect)
            dist = np.minimum(dist, rect_distance(gx, gy, rect))
        static.setflags(write=False)
        self.static = static
        static_distance = np.minimum(dist, self.cfg.inflation_radius).astype(np.float32)
        static_distance.setflags(write=False)
        self.static_distance = static_distance
        movable = np.zeros(g.shape, dtype=bool)
        masks, cube_distances = [], []
        for rect in self.cube_rects:
            mask = rasterize_rect(g, rect) & ~static  # a cube's cells over the table stay static
            mask.setflags(write=False)
            masks.append(mask)
            movable |= mask
            cd = np.minimum(rect_distance(gx, gy, rect), self.cfg.inflation_radius).astype(np.float32)
            cd.setflags(write=False)
            cube_distances.append(cd)
        self._cube_masks: Tuple[np.ndarray, ...] = tuple(masks)
        self._cube_distances: Tuple[np.ndarray, ...] = tuple(cube_distances)
        self.movable = movable
        self.movable_passes = np.zeros(g.shape, dtype=np.uint8)
        self.live_hits = np.zeros(g.shape, dtype=np.int16)
        self.blocked = np.zeros(g.shape, dtype=bool)
        self.revision = 0
        self._cache_revision = -1
        self._distance = static_distance
        self._cost = cost_of_distance(static_distance, self.cfg)
        self._movable_version = 0  # counts clearings of the movable layer
        self._dynamic_revision = -1
        self._memo: dict = {}
        self._memo_revision = -1
        self._dynamic = self.movable
        self._intact_version = -1
        self._intact: Tuple[int, ...] = tuple(range(len(self.cube_rects)))
        self._cells_revision = -1
        self._cells = self.movable

    # ------------------------------------------------------------ conversions
    @property
    def resolution(self) -> float:
        return self.geometry.resolution

    def world_to_cell(self, x, y):
        return self.geometry.world_to_cell(x, y)

    def cell_to_world(self, ix, iy):
        return self.geometry.cell_to_world(ix, iy)

    def in_room(self, x: float, y: float, margin: float = 0.0) -> bool:
        """(x, y) (m) finite and at least ``margin`` inside the walls."""
        return math.isfinite(x) and math.isfinite(y) and self.walls.contains(x, y, margin)

    # ------------------------------------------------------------ layers
    @property
    def live(self) -> np.ndarray:
        """Live cells occupied (enough recent beam end points)."""
        return self.live_hits >= self.cfg.live.mark_hits

    def dynamic_occupied(self) -> np.ndarray:
        """Cells occupied by something that may move: cubes, live marks, blocked marks.
        Read-only."""
        if self._dynamic_revision != self.revision:
            dyn = self.movable | self.live | self.blocked
            dyn.setflags(write=False)
            self._dynamic, self._dynamic_revision = dyn, self.revision
        return self._dynamic

    def occupied(self) -> np.ndarray:
        """Every occupied cell (all layers)."""
        return self.static | self.dynamic_occupied()

    def intact_cubes(self) -> Tuple[int, ...]:
        """Indices (into ``cube_rects``) of the mapped cubes none of whose cells a beam has
        cleared: they are where the map says, and are treated as exact rectangles."""
        if self._intact_version != self._movable_version:
            self._intact = tuple(i for i, m in enumerate(self._cube_masks) if not (m & ~self.movable).any())
            self._intact_version = self._movable_version
        return self._intact

    def intact_cube_rects(self) -> Tuple[Rect, ...]:
        return tuple(self.cube_rects[i] for i in self.intact_cubes())

    def cell_obstacles(self) -> np.ndarray:
        """The occupied cells not covered by an exact rectangle: what is left of cubes a
        beam has partly cleared, live marks, blocked marks. Read-only."""
        if self._cells_revision != self.revision:
            cells = self.movable | self.live | self.blocked
            for i in self.intact_cubes():
                cells &= ~self._cube_masks[i]
            cells.setflags(write=False)
            self._cells, self._cells_revision = cells, self.revision
        return self._cells

    def _refresh(self) -> None:
        if self._cache_revision == self.revision:
            return
        d = self.static_distance
        for i in self.intact_cubes():
            d = np.minimum(d, self._cube_distances[i])
        cells = self.cell_obstacles()
        if cells.any():
            d = np.minimum(d, truncated_distance(cells, self.resolution, self.cfg.inflation_radius))
        d = np.asarray(d, dtype=np.float32)
        d.setflags(write=False)
        cost = cost_of_distance(d, self.cfg)
        cost.setflags(write=False)
        self._distance, self._cost = d, cost
        self._cache_revision = self.revision

    def memo(self, key, factory):
        """A value derived from the current layers (``factory()``), kept until they change."""
        if self._memo_revision != self.revision:
            self._memo, self._memo_revision = {}, self.revision
        if key not in self._memo:
            self._memo[key] = factory()
        return self._memo[key]

    def distance(self) -> np.ndarray:
        """(nx, ny) distance (m) from each cell centre to the nearest obstacle of any layer,
        clipped at the inflation radius. Read-only."""
        self._refresh()
        return self._distance

    def cost(self) -> np.ndarray:
        """(nx, ny) cost in [0, 1]: 1 where lethal. Read-only."""
        self._refresh()
        return self._cost

    def lethal(self) -> np.ndarray:
        """(nx, ny) True where the base centre may not be."""
        return self.distance() < self.cfg.lethal_radius

    def distance_at(self, x: float, y: float) -> float:
        """Distance (m) of the cell containing (x, y) to the nearest obstacle; 0 outside the grid."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return 0.0
        ix, iy = self.world_to_cell(x, y)
        if not self.geometry.contains(ix, iy):
            return 0.0
        return float(self.distance()[ix, iy])

    def cost_at(self, x: float, y: float) -> float:
        """Cost in [0, 1] of the cell containing (x, y); 1 outside the grid."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return 1.0
        ix, iy = self.world_to_cell(x, y)
        if not self.geometry.contains(ix, iy):
            return 1.0
        return float(self.cost()[ix, iy])

    def occupancy_values(self) -> np.ndarray:
        """(ny, nx) int8 nav_msgs/OccupancyGrid values, row-major from (origin_x, origin_y):
        100 occupied, 99 lethal, 1-98 inflated cost, 0 free."""
        d = self.distance()
        cost = self.cost()
        vals = np.ceil(cost * OCCUPANCY_MAX_COST).astype(np.int8)
        vals[d < self.cfg.lethal_radius] = OCCUPANCY_LETHAL
        vals[self.occupied()] = OCCUPANCY_OCCUPIED
        return np.ascontiguousarray(vals.T)

    # ------------------------------------------------------------ live layer
    def _explained(self, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        """Whether each cell (ix, iy) of the grid is within ``explain_distance`` of a mapped
        obstacle still believed there: the static distance, or the movable cells around
        it at the distance :func:`truncated_distance` would give (the same float32 sums
        of squared cell offsets), looked up in each cell's neighbourhood alone."""
        explain = self.cfg.live.explain_distance
        out = self.static_distance[ix, iy] <= explain
        todo = np.flatnonzero(~out)
        if todo.size == 0 or not self.movable.any():
            return out
        res = self.resolution
        limit = explain + res
        w = int(math.ceil(limit / res)) + 1  # cells: anything farther is beyond the limit
        k = np.arange(-w, w + 1)
        f = np.maximum(np.abs(k).astype(np.float32) - np.float32(0.5), np.float32(0.0))
        d2_offset = (f * f)[:, None] + (f * f)[None, :]
        cx, cy = np.broadcast_arrays(ix[todo, None, None] + k[None, :, None], iy[todo, None, None] + k[None, None, :])
        inside = self.geometry.contains(cx, cy)
        occupied = np.zeros(cx.shape, dtype=bool)
        occupied[inside] = self.movable[cx[inside], cy[inside]]
        d2 = np.where(occupied, d2_offset[None], np.float32(np.inf)).min(axis=(1, 2))
        movable = np.minimum(np.sqrt(d2) * np.float32(res), np.float32(limit))
        out[todo] = np.minimum(self.static_distance[ix[todo], iy[todo]], movable) <= explain
        return out

    def update(self, pose: Pose2D, ranges: Sequence[float], angles: Sequence[float],
               range_max: float, range_min: Optional[float] = None) -> ScanUpdate:
        """Feed one scan taken at base pose ``pose`` (map): ``ranges`` (m) along beams at
        ``angles`` (rad, base_link); +inf or >= ``range_max`` is no return (the beam clears
        out to ``range_max``), NaN or shorter than ``range_min`` is no reading (ignored).

        Beam end points farther than ``explain_distance`` from every mapped obstacle add
        evidence to their cell (occupied at ``mark_hits``); every cell a beam passes
        through (up to ``clear_stop`` short of its end, or ``range_max`` for no return)
        loses one unit of evidence, and a mapped cube's cell passed ``clear_passes`` times
        is cleared. Static cells (walls, table) are never cleared, blocked cells neither.
        """
        lc = self.cfg.live
        r_min = lc.range_min if range_min is None else max(float(range_min), lc.range_min)
        rng = np.asarray(ranges, dtype=float).reshape(-1)
        ang = np.asarray(angles, dtype=float).reshape(-1)
        if rng.shape != ang.shape:
            raise ValueError(f"{rng.size} ranges but {ang.size} angles")
        if not (pose.is_finite() and math.isfinite(range_max) and range_max > 0.0):
            return ScanUpdate(0, 0, 0)
        ok = np.isfinite(ang)
        rng, ang = rng[ok], ang[ok]
        hit = np.isfinite(rng) & (rng >= r_min) & (rng < range_max)
        no_return = np.isposinf(rng) | (np.isfinite(rng) & (rng >= range_max))
        sx, sy = pose.apply(*lc.sensor_offset)
        heading = pose.yaw + ang
        cos_h, sin_h = np.cos(heading), np.sin(heading)
        g = self.geometry
        live_before = self.live.copy()

        # clearing: cells passed through
        reach = np.where(hit, rng - lc.clear_stop, np.where(no_return, range_max, 0.0))
        step = self.resolution * RAY_STEP_CELLS
        n_samples = int(math.ceil(max(float(reach.max(initial=0.0)), 0.0) / step))
        cleared = 0
        if n_samples > 0:
            t = step * (np.arange(n_samples) + 0.5)
            use = (t[None, :] >= r_min) & (t[None, :] <= reach[:, None])
            beam = np.broadcast_to(np.arange(reach.size)[:, None], use.shape)[use]
            tt = np.broadcast_to(t[None, :], use.shape)[use]
            ix, iy = g.world_to_cell(sx + tt * cos_h[beam], sy + tt * sin_h[beam])
            inside = g.contains(ix, iy)
            flat = ix[inside] * g.ny + iy[inside]
            beam = beam[inside]
            # each beam counts once per cell: a beam's samples (in order along it) pass
            # through a cell in one run, so only a sample starting a run counts
            first = np.ones(flat.size, dtype=bool)
            first[1:] = (flat[1:] != flat[:-1]) | (beam[1:] != beam[:-1])
            passed, counts = _distinct(flat[first], counts=True)
            pi, pj = np.divmod(passed, g.ny)
            hits = self.live_hits[pi, pj]
            self.live_hits[pi, pj] = np.maximum(hits - counts, 0).astype(np.int16)
            was_cube = self.movable[pi, pj]
            passes = self.movable_passes[pi, pj].astype(np.int64) + counts
            self.movable_passes[pi, pj] = np.minimum(passes, 255).astype(np.uint8)
            clear = was_cube & (passes >= lc.clear_passes)
            self.movable[pi[clear], pj[clear]] = False
            cleared = int(clear.sum())
            if cleared:
                self._movable_version += 1

        # marking: end points the map does not explain
        if hit.any():
            ex, ey = sx + rng[hit] * cos_h[hit], sy + rng[hit] * sin_h[hit]
            ix, iy = g.world_to_cell(ex, ey)
            inside = g.contains(ix, iy)
            ix, iy = ix[inside], iy[inside]
            explained = self._explained(ix, iy)
            flat = _distinct(ix[~explained] * g.ny + iy[~explained])
            mi, mj = np.divmod(flat, g.ny)
            self.live_hits[mi, mj] = np.minimum(self.live_hits[mi, mj] + 1, lc.max_hits).astype(np.int16)

        live_after = self.live
        marked = int((live_after & ~live_before).sum())
        unmarked = int((live_before & ~live_after).sum())
        if marked or unmarked or cleared:
            self.revision += 1
        return ScanUpdate(marked, unmarked, cleared)

    def mark_blocked(self, points: np.ndarray) -> int:
        """Mark the cells containing map points (N, 2) (m) as blocked (sticky). Returns
        how many cells became blocked."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        ix, iy = self.world_to_cell(pts[:, 0], pts[:, 1])
        inside = self.geometry.contains(ix, iy)
        flat = np.unique(ix[inside] * self.geometry.ny + iy[inside])
        ix, iy = np.divmod(flat, self.geometry.ny)
        new = int((~self.blocked[ix, iy]).sum()) if ix.size else 0
        if new:
            self.blocked[ix, iy] = True
            self.revision += 1
        return new

    def clear_blocked(self) -> None:
        """Forget every blocked mark (a new goal, or the obstacle is gone)."""
        if self.blocked.any():
            self.blocked[:] = False
            self.revision += 1
