"""The 2-D world the LiDAR sees, and exact ray casting against it.

Pure numpy. A :class:`WorldMap` is the room's inner wall faces (an axis-aligned
rectangle) plus yawed rectangular prisms (:class:`Box`): every obstacle and table leg
whose vertical extent covers the scan plane. :func:`expected_ranges` casts every beam
of every particle against it, vectorised over particles x beams.

Frames and units: ``map`` frame, metres, radians, REP 103 (x forward, y left, yaw
counter-clockwise from +x).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Sequence, Tuple

import numpy as np
from navgrasp_common.core.semantic_map import SemanticMap

DEFAULT_SCAN_HEIGHT = 0.30  # m, LiDAR scan plane above the floor
CULL_ANGLE_MARGIN = 1e-9  # rad, slack on the culling test against rounding
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Box:
    """Footprint of a vertical prism: centre (m), yaw (rad), half extents (m) along its
    own x and y. ``movable`` marks objects that may be pushed away from the map pose."""
    cx: float
    cy: float
    yaw: float
    half_x: float
    half_y: float
    name: str = ""
    movable: bool = False

    def __post_init__(self) -> None:
        for label in ("cx", "cy", "yaw", "half_x", "half_y"):
            if not math.isfinite(getattr(self, label)):
                raise ValueError(f"Box.{label} must be finite, got {getattr(self, label)!r}")
        if self.half_x <= 0.0 or self.half_y <= 0.0:
            raise ValueError(f"Box half extents must be positive, got "
                             f"({self.half_x!r}, {self.half_y!r})")

    @property
    def radius(self) -> float:
        """Radius (m) of the circle around the centre that contains the footprint."""
        return math.hypot(self.half_x, self.half_y)


@dataclass(frozen=True)
class WorldMap:
    """Inner wall faces (m) of the room and the boxes the scan plane cuts."""
    x_min: float
    x_max: float
    y_min: float
    y_max: float
    boxes: Tuple[Box, ...] = ()
    # Box parameters as arrays for the ray caster, filled in __post_init__.
    _box_array: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for label in ("x_min", "x_max", "y_min", "y_max"):
            if not math.isfinite(getattr(self, label)):
                raise ValueError(f"WorldMap.{label} must be finite, got {getattr(self, label)!r}")
        if not self.x_min < self.x_max:
            raise ValueError(f"WorldMap needs x_min < x_max, got {self.x_min} >= {self.x_max}")
        if not self.y_min < self.y_max:
            raise ValueError(f"WorldMap needs y_min < y_max, got {self.y_min} >= {self.y_max}")
        boxes = tuple(self.boxes)
        if not all(isinstance(b, Box) for b in boxes):
            raise ValueError("WorldMap.boxes must hold Box instances")
        object.__setattr__(self, "boxes", boxes)
        # Columns: cx, cy, cos(yaw), sin(yaw), half_x, half_y, bounding radius.
        arr = np.array([[b.cx, b.cy, math.cos(b.yaw), math.sin(b.yaw), b.half_x, b.half_y,
                         b.radius] for b in boxes], dtype=float).reshape(len(boxes), 7)
        arr.setflags(write=False)
        object.__setattr__(self, "_box_array", arr)

    @classmethod
    def from_semantic_map(cls, doc: SemanticMap,
                          scan_height: float = DEFAULT_SCAN_HEIGHT) -> "WorldMap":
        """The world a scan plane ``scan_height`` (m) above the floor cuts, from the
        semantic map: the walls; every floor obstacle whose height reaches the scan plane
        (movable boxes); the four table legs when they reach it (floor to ``height -
        top_thickness``); the table top when its slab ``[height - top_thickness, height]``
        covers the plane."""
        h = float(scan_height)
        if not (math.isfinite(h) and h >= 0.0):
            raise ValueError(f"scan_height must be finite and >= 0, got {scan_height}")
        boxes: List[Box] = []
        for obs in doc.obstacles:
            if obs.size[2] >= h:  # resting on the floor: z from 0 to size[2]
                boxes.append(Box(obs.pose.x, obs.pose.y, obs.pose.yaw, obs.size[0] / 2.0, obs.size[1] / 2.0,
                                 obs.name, movable=True))
        t = doc.table
        leg_top = t.height - t.top_thickness  # m, legs stand from the floor to the top's underside
        if leg_top >= h:
            for i, (lx, ly) in enumerate(t.legs):
                boxes.append(Box(lx, ly, t.pose.yaw, t.leg_size / 2.0, t.leg_size / 2.0, f"table_leg{i}"))
        if leg_top <= h <= t.height:
            boxes.append(Box(t.pose.x, t.pose.y, t.pose.yaw, t.size[0] / 2.0, t.size[1] / 2.0, "table_top"))
        w = doc.room.walls
        return cls(w.x_min, w.x_max, w.y_min, w.y_max, tuple(boxes))

    def walls_only(self) -> "WorldMap":
        """The same room with no boxes."""
        return WorldMap(self.x_min, self.x_max, self.y_min, self.y_max, ())

    def static_only(self) -> "WorldMap":
        """The room without the movable boxes (cubes): walls and table."""
        return WorldMap(self.x_min, self.x_max, self.y_min, self.y_max,
                        tuple(b for b in self.boxes if not b.movable))

    def movable_only(self) -> "WorldMap":
        """The room with only its movable boxes."""
        return WorldMap(self.x_min, self.x_max, self.y_min, self.y_max,
                        tuple(b for b in self.boxes if b.movable))

    def split(self) -> Tuple["WorldMap", "WorldMap"]:
        """(static_only(), movable_only()), built once per map."""
        cached = self.__dict__.get("_split")
        if cached is None:
            cached = (self.static_only(), self.movable_only())
            object.__setattr__(self, "_split", cached)
        return cached


# ---------------------------------------------------------------- ray casting
def expected_ranges(world: WorldMap, poses: np.ndarray, beam_angles: np.ndarray,
                    range_max: float, sensor_offset: Sequence[float] = (0.0, 0.0),
                    cull: bool = True, split_movable: bool = False):
    """Distance (m) along each beam from the sensor to the first wall or box surface.

    ``poses``: (N, 3) base poses [x (m), y (m), yaw (rad)] in the map frame, or one (3,)
    pose. ``beam_angles``: (B,) beam directions (rad) in base_link. ``sensor_offset``:
    sensor position (m) in base_link. Returns (N, B) (or (B,) for one pose): the exact
    distance, +inf where it exceeds ``range_max`` (m). A sensor inside a box, or outside
    the room's inner wall faces, reads 0 on every beam that starts inside the solid.

    ``cull`` skips (box, beam) pairs that no particle's ray can reach, from the cloud's
    bounding circle and heading spread; results are the same as ``cull=False``.

    ``split_movable``: return (ranges, static ranges), the second without the movable
    boxes, for the same cost as one cast (walls and fixed boxes are cast once).
    """
    poses = np.asarray(poses, dtype=float)
    single = poses.ndim == 1
    poses = poses.reshape(-1, 3)
    angles = np.asarray(beam_angles, dtype=float).reshape(-1)
    n, b = poses.shape[0], angles.shape[0]
    if n == 0 or b == 0:
        out = np.full((n, b), np.inf)
        return out[0] if single else out
    yaw = poses[:, 2]
    cyaw, syaw = np.cos(yaw), np.sin(yaw)
    offx, offy = float(sensor_offset[0]), float(sensor_offset[1])
    ox = poses[:, 0] + cyaw * offx - syaw * offy  # (N,) m
    oy = poses[:, 1] + syaw * offx + cyaw * offy
    ca, sa = np.cos(angles), np.sin(angles)
    # Beam directions in the map frame, by angle addition: (N, B) unit vectors.
    dx = np.multiply.outer(cyaw, ca)
    dx -= np.multiply.outer(syaw, sa)
    dy = np.multiply.outer(syaw, ca)
    dy += np.multiply.outer(cyaw, sa)

    ranges = _wall_ranges(world, ox, oy, dx, dy)
    if not split_movable:
        if world.boxes:
            _box_ranges(world, ox, oy, cyaw, syaw, angles, dx, dy, ranges, range_max, cull)
        ranges[ranges > range_max] = np.inf
        return ranges[0] if single else ranges
    static_world, movable_world = world.split()
    if static_world.boxes:
        _box_ranges(static_world, ox, oy, cyaw, syaw, angles, dx, dy, ranges, range_max, cull)
    static = ranges.copy()
    if movable_world.boxes:
        _box_ranges(movable_world, ox, oy, cyaw, syaw, angles, dx, dy, ranges, range_max, cull)
    for r in (ranges, static):
        r[r > range_max] = np.inf
    return (ranges[0], static[0]) if single else (ranges, static)


def _wall_ranges(world: WorldMap, ox: np.ndarray, oy: np.ndarray, dx: np.ndarray,
                 dy: np.ndarray) -> np.ndarray:
    """(N, B) distance (m) to the inner wall faces; 0 for sensors outside the room."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = (np.where(dx > 0.0, world.x_max, world.x_min) - ox[:, None]) / dx
        ty = (np.where(dy > 0.0, world.y_max, world.y_min) - oy[:, None]) / dy
    # A zero direction component divides to +-inf or NaN; such a face is never hit.
    tx[dx == 0.0] = np.inf
    ty[dy == 0.0] = np.inf
    t = np.minimum(tx, ty)
    outside = (ox < world.x_min) | (ox > world.x_max) | (oy < world.y_min) | (oy > world.y_max)
    if outside.any():
        t[outside] = 0.0
    return t


def _candidate_pairs(world: WorldMap, ox: np.ndarray, oy: np.ndarray, cyaw: np.ndarray,
                     syaw: np.ndarray, angles: np.ndarray,
                     range_max: float) -> Tuple[np.ndarray, np.ndarray]:
    """(beam, box) index pairs that some particle's ray may hit within range_max.

    Conservative: every sensor origin lies in a circle (centre m, radius r) and every
    heading within ``spread`` of ``yaw_ref``. The directions from any point of that
    circle to any point of a box's bounding circle (radius rb, centre at distance d) lie
    within asin((r + rb) / d) of the centre line; a beam is kept when its heading
    interval meets that cone. Pairs come sorted by beam.
    """
    arr = world._box_array
    mx = 0.5 * (ox.min() + ox.max())
    my = 0.5 * (oy.min() + oy.max())
    r = float(np.sqrt(np.max((ox - mx) ** 2 + (oy - my) ** 2)))
    yaw_ref = math.atan2(float(syaw.sum()), float(cyaw.sum()))
    dev = np.arctan2(syaw * math.cos(yaw_ref) - cyaw * math.sin(yaw_ref),
                     cyaw * math.cos(yaw_ref) + syaw * math.sin(yaw_ref))
    spread = float(np.max(np.abs(dev)))  # rad
    vx, vy = arr[:, 0] - mx, arr[:, 1] - my
    d = np.hypot(vx, vy)  # (K,) m
    reach = r + arr[:, 6]
    in_range = d - reach <= range_max
    with np.errstate(divide="ignore", invalid="ignore"):
        half = np.where(d > reach, np.arcsin(np.minimum(reach / d, 1.0)), math.pi)
    bearing = np.arctan2(vy, vx)  # (K,)
    delta = np.subtract.outer(yaw_ref + angles, bearing)  # (B, K)
    delta = np.abs(np.mod(delta + math.pi, _TWO_PI) - math.pi)
    keep = (delta <= spread + half + CULL_ANGLE_MARGIN) & in_range
    beam_idx, box_idx = np.nonzero(keep)
    return beam_idx, box_idx


def _box_ranges(world: WorldMap, ox: np.ndarray, oy: np.ndarray, cyaw: np.ndarray,
                syaw: np.ndarray, angles: np.ndarray, dx: np.ndarray, dy: np.ndarray,
                ranges: np.ndarray, range_max: float, cull: bool) -> None:
    """Lower ``ranges`` (N, B, m) in place to the nearest box hit (slab test)."""
    arr = world._box_array
    if cull:
        beam_idx, box_idx = _candidate_pairs(world, ox, oy, cyaw, syaw, angles, range_max)
        if beam_idx.size == 0:
            return
    else:
        k, b = arr.shape[0], angles.shape[0]
        beam_idx = np.repeat(np.arange(b), k)
        box_idx = np.tile(np.arange(k), b)
    bx, by, bc, bs, hx, hy = (arr[box_idx, j] for j in range(6))
    # Ray origin and direction in each box's frame: (N, P).
    px = ox[:, None] - bx
    py = oy[:, None] - by
    lx = px * bc + py * bs
    ly = py * bc - px * bs
    rdx, rdy = dx[:, beam_idx], dy[:, beam_idx]
    ux = rdx * bc + rdy * bs
    uy = rdy * bc - rdx * bs
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_x = 1.0 / ux
        inv_y = 1.0 / uy
        t1 = (-hx - lx) * inv_x
        t2 = (hx - lx) * inv_x
        t3 = (-hy - ly) * inv_y
        t4 = (hy - ly) * inv_y
        t_near = np.maximum(np.minimum(t1, t2), np.minimum(t3, t4))
        t_far = np.minimum(np.maximum(t1, t2), np.maximum(t3, t4))
        # NaN (a ray parallel to a face, starting exactly on it) compares False: no hit.
        hit = (t_near <= t_far) & (t_far >= 0.0)
    dist = np.where(hit, np.maximum(t_near, 0.0), np.inf)
    # Reduce pairs of the same beam (pairs are sorted by beam), then merge.
    starts = np.flatnonzero(np.r_[True, beam_idx[1:] != beam_idx[:-1]])
    beams = beam_idx[starts]
    nearest = np.minimum.reduceat(dist, starts, axis=1)
    ranges[:, beams] = np.minimum(ranges[:, beams], nearest)


# ---------------------------------------------------------------- free space
@dataclass(frozen=True)
class Footprint:
    """The base's outline at the floor (chassis and wheels) in base_link: ``front`` and
    ``back`` (m) along x, ``half_width`` (m) along y, and what overlapping the map costs a
    particle.

    A pose whose outline reaches more than ``margin`` (m) into a wall or a static box
    (table legs) cannot be the robot's: its particle dies (weight 0). A mapped cube may
    have been pushed away, so a pose overlapping a cube's mapped footprint is possible;
    its weight is only multiplied by ``movable_weight`` (1: no cost). ``enabled`` False
    turns the test off (free space is not checked at all).
    """
    front: float = 0.25
    back: float = 0.25
    half_width: float = 0.275
    margin: float = 0.02
    movable_weight: float = 1.0
    enabled: bool = True

    def __post_init__(self) -> None:
        for label in ("front", "back", "half_width", "margin", "movable_weight"):
            value = getattr(self, label)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"Footprint.{label} must be finite and >= 0, got {value!r}")
        if self.front + self.back <= 0.0 or self.half_width <= 0.0:
            raise ValueError("Footprint needs a positive length and width")
        if self.movable_weight > 1.0:
            raise ValueError(f"Footprint.movable_weight must be in [0, 1], got {self.movable_weight!r}")

    def log_weights(self, world: WorldMap, poses: np.ndarray) -> np.ndarray:
        """(N,) log-weight factors of poses (N, 3); see :meth:`log_weights_of`."""
        n = np.asarray(poses).reshape(-1, 3).shape[0]
        if not self.enabled:
            return np.zeros(n)
        return self.log_weights_of(*overlap_depths(world, poses, self))

    def log_weights_of(self, static: np.ndarray, movable: np.ndarray) -> np.ndarray:
        """(N,) log-weight factors from the depths (N,) of :func:`overlap_depths`: -inf for
        a pose in a wall or a static box (deeper than ``margin``), log(movable_weight) for
        one in a mapped cube, else 0. When every pose would die, none is killed: they are
        ranked by depth instead (-0.5 (depth / margin)^2), so the least impossible ones
        survive the resampling."""
        dead = static > self.margin
        if dead.all():
            return -0.5 * np.square(static / max(self.margin, 1e-3))
        out = np.zeros(static.shape[0])
        out[dead] = -np.inf
        if self.movable_weight < 1.0:
            with np.errstate(divide="ignore"):
                out[~dead & (movable > self.margin)] = math.log(self.movable_weight)
        return out


def overlap_depths(world: WorldMap, poses: np.ndarray, fp: Footprint) -> Tuple[np.ndarray, np.ndarray]:
    """How deep (m) the footprint ``fp`` at each pose (N, 3) reaches into the static map
    (the walls' far side, fixed boxes) and into the movable boxes: two (N,) arrays, 0 where
    it is clear. For a box the depth is the separating-axis overlap of the two rectangles
    (the least shift that frees them); for the walls, how far the outline's farthest corner
    lies outside the room's inner faces."""
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    # corners in the map: (N, 4)
    cx_local = np.array([fp.front, fp.front, -fp.back, -fp.back])
    cy_local = np.array([fp.half_width, -fp.half_width, fp.half_width, -fp.half_width])
    cx = p[:, 0:1] + c[:, None] * cx_local - s[:, None] * cy_local
    cy = p[:, 1:2] + s[:, None] * cx_local + c[:, None] * cy_local
    out = np.maximum.reduce([world.x_min - cx, cx - world.x_max, world.y_min - cy, cy - world.y_max])
    static = np.maximum(out.max(axis=1), 0.0)
    movable = np.zeros(p.shape[0])
    if not world.boxes:
        return static, movable
    arr = world._box_array  # cx, cy, cos, sin, half_x, half_y, radius
    # only boxes that some pose's outline can reach (bounding circles): the rest are clear
    mx, my = 0.5 * (p[:, 0].min() + p[:, 0].max()), 0.5 * (p[:, 1].min() + p[:, 1].max())
    reach = float(np.sqrt(np.max((p[:, 0] - mx) ** 2 + (p[:, 1] - my) ** 2))) + \
        math.hypot(max(fp.front, fp.back), fp.half_width)
    near = np.hypot(arr[:, 0] - mx, arr[:, 1] - my) <= reach + arr[:, 6]
    if not near.any():
        return static, movable
    arr = arr[near]
    ax, ay = 0.5 * (fp.front + fp.back), fp.half_width  # half extents of the outline
    off = 0.5 * (fp.front - fp.back)  # outline centre ahead of base_link
    fx, fy = p[:, 0] + c * off, p[:, 1] + s * off  # (N,)
    bx, by, bc, bs, hx, hy = (arr[:, j] for j in range(6))  # (K,)
    dx, dy = bx[None, :] - fx[:, None], by[None, :] - fy[:, None]  # (N, K)
    # cosines between the outline's axes (c, s), (-s, c) and the box's (bc, bs), (-bs, bc)
    cc = c[:, None] * bc[None, :] + s[:, None] * bs[None, :]  # u1 . v1 = u2 . v2
    cs = -c[:, None] * bs[None, :] + s[:, None] * bc[None, :]  # u1 . v2 = -(u2 . v1)
    acc, acs = np.abs(cc), np.abs(cs)
    overlaps = [
        ax + hx * acc + hy * acs - np.abs(dx * c[:, None] + dy * s[:, None]),  # outline x axis
        ay + hx * acs + hy * acc - np.abs(-dx * s[:, None] + dy * c[:, None]),  # outline y axis
        hx + ax * acc + ay * acs - np.abs(dx * bc + dy * bs),  # box x axis
        hy + ax * acs + ay * acc - np.abs(-dx * bs + dy * bc),  # box y axis
    ]
    depth = np.maximum(np.minimum.reduce(overlaps), 0.0)  # (N, K)
    movable_mask = np.array([b.movable for b in world.boxes])[near]
    if (~movable_mask).any():
        static = np.maximum(static, depth[:, ~movable_mask].max(axis=1))
    if movable_mask.any():
        movable = depth[:, movable_mask].max(axis=1)
    return static, movable
