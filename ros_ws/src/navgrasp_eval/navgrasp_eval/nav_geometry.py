"""Navigation geometry on the true world, for tests and benchmarks (pure numpy).

- The robot's footprint against the true obstacles: ``rect_corners``, ``polygon_gap``
  (distance between two convex quadrilaterals), ``footprint_gaps`` (least gap of the
  footprint at a pose to the walls, the table and each cube, at the cubes' *current* true
  poses). The footprint is the 0.5 x 0.5 m rectangle and the four wheels' collision
  spheres, which reach past it sideways (discs of the wheel radius at the wheel centres;
  they pass under the table top, so against the table they meet its legs).
- The shortest collision-free route of a disc among the table and the cubes:
  ``shortest_route`` / ``shortest_length``, a visibility graph over the obstacles grown by
  the disc's radius (each rounded corner replaced by a polygon circumscribing its arc, so
  the length is never shorter than the true one by more than the arc's polygon error,
  < 0.1 %). With the footprint's inscribed radius it is a lower bound of any route the
  base can drive.
- The shortest drive of the footprint itself is :mod:`navgrasp_eval.shortest_drive`'s.

The world is a :class:`~navgrasp_common.core.semantic_map.SemanticMap` of the true world
(a generated world's ``semantic_map()``, after any test edits). Units: metres, radians,
``map`` frame. Evaluation only; no autonomy node imports this.
"""
from __future__ import annotations

import math
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.robot_geometry import DEFAULT_GEOMETRY
from navgrasp_common.core.semantic_map import SemanticMap, Walls
from navgrasp_common.core.world_gen import point_rect_distance

HALF_LENGTH = 0.25  # m, base_link to the footprint's front and rear faces (wheels included)
HALF_WIDTH = 0.25  # m, to the wheels' outer faces
INSCRIBED_RADIUS = min(HALF_LENGTH, HALF_WIDTH)  # m
CIRCUMSCRIBED_RADIUS = math.hypot(HALF_LENGTH, HALF_WIDTH)  # m
#: the wheels' collision spheres seen from above: centres in base_link (m) and radius
WHEEL_CENTRES = tuple((sx * DEFAULT_GEOMETRY.wheel_x, sy * DEFAULT_GEOMETRY.wheel_track / 2.0)
                      for sx in (1.0, -1.0) for sy in (1.0, -1.0))
WHEEL_RADIUS = DEFAULT_GEOMETRY.wheel_radius
ARC_POINTS = 6  # polygon vertices per rounded corner of a grown rectangle
NEAR_CUBE = 1.5  # m, cubes farther than this from the base centre cannot be the nearest obstacle
# m ahead of base_link: the simulated base turns on the spot about this point (the planner's
# and the particle filter's icr_offset; base_link slides on a circle of this radius)
TURNING_POINT_AHEAD = 0.117

#: a rectangle: centre x, y, yaw, half length, half width
Rect = Tuple[float, float, float, float, float]


# ---------------------------------------------------------------------- polygons
def rect_corners(cx, cy, yaw, hx, hy) -> np.ndarray:
    """(4, 2) corners (counter-clockwise) of a rectangle of half sizes hx, hy at (cx, cy, yaw)."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return np.column_stack([cx + c * local[:, 0] - s * local[:, 1], cy + s * local[:, 0] + c * local[:, 1]])


def _segment_distance(p, a, b) -> float:
    ab = b - a
    t = min(max(float(np.dot(p - a, ab) / np.dot(ab, ab)), 0.0), 1.0)
    return float(np.hypot(*(p - (a + t * ab))))


def overlapping(pa: np.ndarray, pb: np.ndarray) -> bool:
    """Two convex polygons overlap: no edge normal of either separates them."""
    for poly in (pa, pb):
        for k in range(len(poly)):
            edge = poly[(k + 1) % len(poly)] - poly[k]
            axis = np.array([-edge[1], edge[0]])
            a, b = pa @ axis, pb @ axis
            if a.max() <= b.min() or b.max() <= a.min():
                return False
    return True


def polygon_gap(pa: np.ndarray, pb: np.ndarray) -> float:
    """Distance (m) between two convex quadrilaterals; 0 when they overlap."""
    if overlapping(pa, pb):
        return 0.0
    return min(_segment_distance(p, q[k], q[(k + 1) % 4]) for pp, q in ((pa, pb), (pb, pa))
               for p in pp for k in range(4))


def table_rect(world: SemanticMap) -> Rect:
    t = world.table
    return (t.pose.x, t.pose.y, t.pose.yaw, t.size[0] / 2, t.size[1] / 2)


def cube_rects(world: SemanticMap, cubes: Optional[Sequence[Tuple[float, float, float]]] = None) -> List[Rect]:
    """The cubes as rectangles, at ``cubes`` (x, y, yaw each, in the map's order) or at
    the map's poses."""
    poses = cubes if cubes is not None else [(o.pose.x, o.pose.y, o.pose.yaw) for o in world.obstacles]
    return [(float(x), float(y), float(yaw), o.size[0] / 2, o.size[1] / 2)
            for (x, y, yaw), o in zip(poses, world.obstacles)]


def world_rects(world: SemanticMap, cubes: Optional[Sequence[Tuple[float, float, float]]] = None) -> List[Rect]:
    """The table top and the cubes (at ``cubes`` or the map's poses) as rectangles."""
    return [table_rect(world), *cube_rects(world, cubes)]


def footprint_gaps(world: SemanticMap, x: float, y: float, yaw: float,
                   cubes: Optional[Sequence[Tuple[float, float, float]]] = None,
                   half_length: float = HALF_LENGTH, half_width: float = HALF_WIDTH) -> Dict[str, float]:
    """Least distance (m) from the footprint at (x, y, yaw) to the walls' inner faces
    (``wall``, negative when it reaches beyond them), the table (``table``: the rectangle
    to the top, the wheels to the legs) and the nearest cube (``cube``; inf when none is
    within ``NEAR_CUBE``), the cubes at ``cubes`` (their true poses now) or at the map's
    poses; 0 for a shape it overlaps."""
    fp = rect_corners(x, y, yaw, half_length, half_width)
    c, s = math.cos(yaw), math.sin(yaw)
    wheels = np.array([(x + c * wx - s * wy, y + s * wx + c * wy) for wx, wy in WHEEL_CENTRES])
    w = world.room.walls
    wall = min(w.x_max - fp[:, 0].max(), fp[:, 0].min() - w.x_min, w.y_max - fp[:, 1].max(), fp[:, 1].min() - w.y_min,
               w.x_max - wheels[:, 0].max() - WHEEL_RADIUS, wheels[:, 0].min() - WHEEL_RADIUS - w.x_min,
               w.y_max - wheels[:, 1].max() - WHEEL_RADIUS, wheels[:, 1].min() - WHEEL_RADIUS - w.y_min)
    t = world.table
    legs = [(lx, ly, t.pose.yaw, t.leg_size / 2.0, t.leg_size / 2.0) for lx, ly in t.legs]
    gaps = {"wall": float(wall),
            "table": min(polygon_gap(fp, rect_corners(*table_rect(world))), _wheels_gap(wheels, legs)),
            "cube": math.inf}
    for cx, cy, cyaw, hx, hy in cube_rects(world, cubes):
        if math.hypot(cx - x, cy - y) <= NEAR_CUBE:
            rect = (cx, cy, cyaw, hx, hy)
            gaps["cube"] = min(gaps["cube"], polygon_gap(fp, rect_corners(*rect)), _wheels_gap(wheels, [rect]))
    return gaps


def _wheels_gap(wheels: np.ndarray, rects: Sequence[Rect]) -> float:
    """Least distance (m, 0 when touching) from the wheel discs at ``wheels`` (4, 2) to the rectangles."""
    return max(min(float(_rect_distances(wheels[:, 0], wheels[:, 1], rect).min()) for rect in rects) - WHEEL_RADIUS,
               0.0)


def footprint_gap(world: SemanticMap, x: float, y: float, yaw: float,
                  cubes: Optional[Sequence[Tuple[float, float, float]]] = None) -> float:
    """Least distance (m) from the footprint at (x, y, yaw) to a wall, the table or a cube."""
    return min(footprint_gaps(world, x, y, yaw, cubes).values())


# ---------------------------------------------------------------------- shortest route
def grown_polygon(cx, cy, yaw, hx, hy, r) -> np.ndarray:
    """Vertices (K, 2) (counter-clockwise) of a rectangle grown by r, its round corners
    replaced by polygons circumscribing the arcs."""
    pts = []
    c, s = math.cos(yaw), math.sin(yaw)
    rr = r / math.cos(math.pi / 4 / ARC_POINTS)  # polygon outside the arc
    for k, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
        a0 = math.pi / 2 * k
        for j in range(ARC_POINTS + 1):
            a = a0 + math.pi / 2 * (j / ARC_POINTS)
            lx, ly = sx * hx + rr * math.cos(a), sy * hy + rr * math.sin(a)
            pts.append((cx + c * lx - s * ly, cy + s * lx + c * ly))
    return np.array(pts)


def segment_enters(a: np.ndarray, b: np.ndarray, poly: np.ndarray) -> bool:
    """Does segment a-b enter the convex (counter-clockwise) polygon's interior?"""
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward for counter-clockwise
    t_lo, t_hi = 0.0, 1.0
    d = b - a
    for p, n in zip(poly, normals):
        num = float(np.dot(p - a, n))
        den = float(np.dot(d, n))
        if abs(den) < 1e-12:  # parallel to this edge: inside it never, or all along
            if num <= 1e-9:
                return False
            continue
        t = num / den
        if den > 0:
            t_hi = min(t_hi, t)
        else:
            t_lo = max(t_lo, t)
        if t_lo > t_hi - 1e-9:
            return False
    return True


def inside_polygon(p: np.ndarray, poly: np.ndarray) -> bool:
    """Is p strictly inside the convex (counter-clockwise) polygon?"""
    edges = np.roll(poly, -1, axis=0) - poly
    rel = p - poly
    return bool(np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] > 1e-9))


def shortest_route(rects: Iterable[Rect], start: Tuple[float, float], goal: Tuple[float, float],
                   r: float, walls: Walls) -> Optional[np.ndarray]:
    """The shortest route (K, 2), start to goal, of a disc of radius ``r`` among the
    rectangles ``rects`` inside the room's ``walls``; None when there is none. Dijkstra
    over the visibility graph of the grown polygons' vertices (those inside the room and
    outside every other grown polygon)."""
    polys = [grown_polygon(*rect, r) for rect in rects]
    nodes = [np.asarray(start, dtype=float), np.asarray(goal, dtype=float)]
    for poly in polys:
        nodes += [p for p in poly if walls.x_min + r < p[0] < walls.x_max - r and walls.y_min + r < p[1] < walls.y_max - r
                  and not any(inside_polygon(p, q) for q in polys)]
    n = len(nodes)
    dist = np.full(n, np.inf)
    dist[0] = 0.0
    previous = np.full(n, -1)
    done = np.zeros(n, bool)
    for _ in range(n):
        u = int(np.argmin(np.where(done, np.inf, dist)))
        if not np.isfinite(dist[u]) or u == 1:
            break
        done[u] = True
        for v in range(n):
            if done[v]:
                continue
            d = float(np.hypot(*(nodes[v] - nodes[u])))
            if dist[u] + d < dist[v] and not any(segment_enters(nodes[u], nodes[v], q) for q in polys):
                dist[v] = dist[u] + d
                previous[v] = u
    if not np.isfinite(dist[1]):
        return None
    route = [1]
    while route[-1] != 0:
        route.append(int(previous[route[-1]]))
    return np.array([nodes[k] for k in reversed(route)])


def shortest_length(rects: Iterable[Rect], start: Tuple[float, float], goal: Tuple[float, float],
                    r: float, walls: Walls) -> float:
    """Length (m) of :func:`shortest_route`; inf when there is none."""
    route = shortest_route(rects, start, goal, r, walls)
    return polyline_length(route) if route is not None else math.inf


def _rect_distances(x: np.ndarray, y: np.ndarray, rect: Rect) -> np.ndarray:
    """Distances (m) from points to a rectangle (0 inside)."""
    cx, cy, yaw, hx, hy = rect
    return point_rect_distance(x, y, Pose2D(cx, cy, yaw), (hx, hy))


def world_shortest_length(world: SemanticMap, start: Tuple[float, float], goal: Tuple[float, float],
                          r: float = INSCRIBED_RADIUS,
                          cubes: Optional[Sequence[Tuple[float, float, float]]] = None) -> float:
    """Shortest route (m) of a disc of radius ``r`` (default the footprint's inscribed
    radius: a lower bound for the footprint at any heading) in the true world: the table
    top and the cubes (at ``cubes`` or the map's poses)."""
    return shortest_length(world_rects(world, cubes), start, goal, r, world.room.walls)


def polyline_length(xy: np.ndarray) -> float:
    """Length (m) of a polyline (N, 2)."""
    xy = np.asarray(xy, dtype=float)
    return float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0
