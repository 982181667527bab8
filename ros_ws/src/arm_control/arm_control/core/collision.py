"""Clearances of the arm from itself, the table, the floor and the target, vectorised.

Pure numpy. Every solid is a union-free convex *piece*: an oriented box (centre, rotation,
half extents) grown by a rounding radius (a sphere is a zero box with a radius). A URDF
box is one piece. A cylinder is the intersection of two boxes (its circumscribed square
prism at 0 and 45 degrees about its axis: an octagonal prism that contains it); the
distance to an intersection is at least the larger of the distances to its boxes, so a
cylinder's distance is the maximum over its pieces (and over both sides' pieces when
both are cylinders).

Distances are **lower bounds** (a "clear" verdict is never optimistic; a conservative
one only costs margin): alternating projections between the two boxes give a pair of
points and from it a direction ``n``; the boxes' separation along ``n`` (support
functions) is a lower bound of their distance, tight at convergence. A bounding-sphere
test skips pairs farther apart than ``ClearanceConfig.cap``; every clearance is capped
there (beyond it, more clearance does not matter).

Pairs checked: each moving link (the arm from the lift carriage to the fingers) against
every fixed robot link (base, wheels, torso, and the camera and LiDAR housings, which the
URDF gives only visual geometry: they are included from it) and against every other
moving link, except a link and its parent (they touch at the joint). Units: m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Table

from .kinematics import KinematicChain, Primitive, transform

SELF, TABLE, FLOOR, OBJECT = "self", "table", "floor", "object"
CATEGORIES = (SELF, TABLE, FLOOR, OBJECT)
OCTAGON_TURN = math.pi / 4  # rad, the second box of a cylinder
FLOOR_HALF = (20.0, 20.0, 0.5)  # m, a slab whose top is the floor plane z = 0
TINY = 1e-12
CACHE_SIZE = 8  # obstacle signatures whose pair arrays a checker keeps
MAX_ITERATIONS = 128  # alternating projections at most, per box pair
BOUND_TOLERANCE = 1e-3  # m, a pair is done when its lower and upper distance bounds are this close


@dataclass(frozen=True)
class ClearanceConfig:
    """How distances are computed."""
    cap: float = 0.15  # m, clearances are capped here; farther pairs skip the exact test
    iterations: int = 16  # alternating projections per box pair
    visual_obstacle_links: Tuple[str, ...] = ("rgbd_camera_link", "lidar_link")  # m, no collision geometry


@dataclass(frozen=True)
class Piece:
    """One convex piece in a parent frame (a link's or base_link)."""
    frame: np.ndarray  # 4 x 4, pose of the box centre
    half: np.ndarray  # (3,) m, half extents
    radius: float  # m, rounding
    shape: int  # pieces of one solid share this id
    name: str  # link or obstacle name


def pieces_of(prim: Primitive, shape: int, name: str, parent: Optional[np.ndarray] = None) -> List[Piece]:
    """The convex pieces of a URDF primitive (in its link frame, or ``parent`` @ it)."""
    T = prim.origin if parent is None else parent @ prim.origin
    if prim.kind == "box":
        return [Piece(T, np.array(prim.size) / 2.0, 0.0, shape, name)]
    if prim.kind == "sphere":
        return [Piece(T, np.zeros(3), prim.size[0], shape, name)]
    radius, length = prim.size
    return cylinder_pieces(T, radius, length, shape, name)


def cylinder_pieces(frame: np.ndarray, radius: float, length: float, shape: int, name: str) -> List[Piece]:
    """Two boxes whose intersection (an octagonal prism) contains the cylinder (axis: z of frame)."""
    half = np.array([radius, radius, length / 2.0])
    c, s = math.cos(OCTAGON_TURN), math.sin(OCTAGON_TURN)
    turn = transform(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))
    return [Piece(frame, half, 0.0, shape, name), Piece(frame @ turn, half, 0.0, shape, name)]


# ---------------------------------------------------------------- the world around the arm
@dataclass(frozen=True)
class Obstacles:
    """Obstacle pieces in base_link, by category."""
    pieces: Tuple[Piece, ...]
    categories: Tuple[str, ...]  # per piece

    @cached_property
    def frames(self) -> np.ndarray:
        """(m, 4, 4) piece poses."""
        return np.stack([p.frame for p in self.pieces]) if self.pieces else np.zeros((0, 4, 4))

    @cached_property
    def signature(self) -> tuple:
        """Everything but the poses: obstacle sets with equal signatures share pair arrays."""
        return tuple((p.name, p.shape, c, p.half.tobytes(), p.radius) for p, c in zip(self.pieces, self.categories))

    def with_pieces(self, pieces: Sequence[Piece], category: str) -> "Obstacles":
        start = max((p.shape for p in self.pieces), default=-1) + 1
        shifted = []
        for p in pieces:
            shifted.append(Piece(p.frame, p.half, p.radius, start + p.shape, p.name))
        return Obstacles(self.pieces + tuple(shifted), self.categories + (category,) * len(shifted))


def map_to_base_matrix(base: Pose2D) -> np.ndarray:
    """4 x 4 transform taking map coordinates to base_link (base on the floor plane)."""
    c, s = math.cos(base.yaw), math.sin(base.yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, s], [-s, c]]
    T[:2, 3] = [-(c * base.x + s * base.y), s * base.x - c * base.y]
    return T


def table_pieces(table: Table, base: Pose2D) -> List[Piece]:
    """The table's top slab and legs (from the semantic map) in base_link."""
    M = map_to_base_matrix(base)
    c, s = math.cos(table.pose.yaw), math.sin(table.pose.yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    top_z = table.height - table.top_thickness / 2.0
    out = [Piece(M @ transform(R, (table.pose.x, table.pose.y, top_z)),
                 np.array([table.size[0] / 2.0, table.size[1] / 2.0, table.top_thickness / 2.0]),
                 0.0, 0, "table_top")]
    leg_h = table.height - table.top_thickness
    for i, (lx, ly) in enumerate(table.legs):
        out.append(Piece(M @ transform(R, (lx, ly, leg_h / 2.0)),
                         np.array([table.leg_size / 2.0, table.leg_size / 2.0, leg_h / 2.0]),
                         0.0, 1 + i, f"table_leg{i}"))
    return out


def floor_pieces() -> List[Piece]:
    half = np.array(FLOOR_HALF)
    return [Piece(transform(None, (0.0, 0.0, -half[2])), half, 0.0, 0, "floor")]


def object_pieces(centre_base: Sequence[float], radius: float, height: float, yaw: float = 0.0,
                  name: str = "target") -> List[Piece]:
    """An upright cylinder centred at ``centre_base`` (base_link, m); its octagon's faces
    turned by ``yaw`` (rad): exact across the fingers when that is the approach's yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return cylinder_pieces(transform(R, centre_base), radius, height, 0, name)


def make_obstacles(table: Optional[Table], base: Optional[Pose2D], floor: bool = True,
                   target: Optional[Tuple] = None) -> Obstacles:
    """Obstacles in base_link: the table (semantic map, at base pose ``base`` in map), the
    floor and optionally the target cylinder ``(centre in base_link, radius, height[, yaw])``."""
    obs = Obstacles((), ())
    if table is not None:
        obs = obs.with_pieces(table_pieces(table, base or Pose2D(0.0, 0.0, 0.0)), TABLE)
    if floor:
        obs = obs.with_pieces(floor_pieces(), FLOOR)
    if target is not None:
        obs = obs.with_pieces(object_pieces(*target), OBJECT)
    return obs


# ---------------------------------------------------------------- box distances
def _to_local(R: np.ndarray, d: np.ndarray) -> np.ndarray:
    """R^T d row-wise: (N, 3, 3), (N, 3) -> (N, 3)."""
    return np.einsum("nji,nj->ni", R, d)


def _to_world(R: np.ndarray, u: np.ndarray) -> np.ndarray:
    """R u row-wise."""
    return np.einsum("nij,nj->ni", R, u)


def _separation(cA, RA, hA, cB, RB, hB, p, q):
    """Lower bound (separation along q - p, >= 0) and upper bound (|q - p|) of the distance."""
    n = q - p
    norm = np.sqrt(np.sum(n * n, axis=1))
    n = n / np.maximum(norm, TINY)[:, None]
    sep = (np.sum(n * (cB - cA), axis=1)
           - np.sum(hA * np.abs(_to_local(RA, n)), axis=1)
           - np.sum(hB * np.abs(_to_local(RB, n)), axis=1))
    return np.where(norm > TINY, np.maximum(sep, 0.0), 0.0), norm


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays (np.cross without its axis handling)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def _sat_lower_bound(cA, RA, hA, cB, RB, hB) -> np.ndarray:
    """Largest separation over the 15 separating-axis candidates of two boxes (a lower
    bound of their distance; exact when the closest features are edge-edge or face-*)."""
    d = cB - cA
    axes = [RA[:, :, i] for i in range(3)] + [RB[:, :, j] for j in range(3)]
    axes += [_cross(RA[:, :, i], RB[:, :, j]) for i in range(3) for j in range(3)]
    best = np.zeros(len(d))
    for n in axes:
        norm = np.sqrt(np.sum(n * n, axis=1))
        ok = norm > 1e-9
        n = n / np.maximum(norm, 1e-9)[:, None]
        sep = (np.abs(np.sum(n * d, axis=1)) - np.sum(hA * np.abs(_to_local(RA, n)), axis=1)
               - np.sum(hB * np.abs(_to_local(RB, n)), axis=1))
        best = np.where(ok, np.maximum(best, sep), best)
    return best


def box_distance_lower_bound(cA: np.ndarray, RA: np.ndarray, hA: np.ndarray,
                             cB: np.ndarray, RB: np.ndarray, hB: np.ndarray,
                             iterations: int, max_iterations: int = MAX_ITERATIONS,
                             tolerance: float = BOUND_TOLERANCE, enough: float = math.inf) -> np.ndarray:
    """(N,) lower bounds of the distances (m, >= 0) between oriented boxes A and B.

    ``c`` (N, 3) centres, ``R`` (N, 3, 3) rotations (columns: box axes), ``h`` (N, 3) half
    extents. Alternating projections run ``iterations`` times; a pair whose lower and upper
    bounds then differ by more than ``tolerance`` takes the separating-axis bound too, and
    if still unresolved (and its bound below ``enough``) goes on in rounds of doubling
    length up to ``max_iterations``. 0 means the boxes touch or overlap (or the bound is
    not conclusive).
    """
    q = cB.copy()
    p = cA.copy()
    lower = np.zeros(len(cA))
    active = np.arange(len(cA))
    done, rounds, first = 0, iterations, True
    while active.size:
        a = active
        ca, Ra, ha, cb, Rb, hb = cA[a], RA[a], hA[a], cB[a], RB[a], hB[a]
        pa, qa = p[a], q[a]
        for _ in range(rounds):
            pa = ca + _to_world(Ra, np.clip(_to_local(Ra, qa - ca), -ha, ha))
            qa = cb + _to_world(Rb, np.clip(_to_local(Rb, pa - cb), -hb, hb))
        p[a], q[a] = pa, qa
        done += rounds
        lb, ub = _separation(ca, Ra, ha, cb, Rb, hb, pa, qa)
        lower[a] = np.maximum(lower[a], lb)
        open_ = (ub - lower[a] > tolerance) & (lower[a] < enough)
        if first and np.any(open_):
            sub = a[open_]
            lower[sub] = np.maximum(lower[sub], _sat_lower_bound(cA[sub], RA[sub], hA[sub], cB[sub], RB[sub], hB[sub]))
            open_ = (ub - lower[a] > tolerance) & (lower[a] < enough)
        first = False
        if done >= max_iterations:
            break
        active = a[open_]
        rounds = min(done, max_iterations - done)
    return lower


# ---------------------------------------------------------------- the checker
@dataclass(frozen=True)
class _Pairs:
    """Pair arrays of the robot against one obstacle set."""
    pairs: np.ndarray  # (n, 2) piece indices (robot pieces, then obstacle pieces)
    half: np.ndarray  # (P + m, 3)
    radius: np.ndarray  # (P + m,)
    order: np.ndarray  # pairs sorted by solid pair
    starts: np.ndarray  # first sorted pair of each solid pair
    columns: Dict[str, np.ndarray]  # solid pairs per category
    solid_names: List[Tuple[str, str]]


@dataclass(frozen=True)
class Clearances:
    """Per configuration (B,): the smallest clearance (m, capped) in each category and
    the two solids that have it."""
    by_category: Dict[str, np.ndarray]
    closest: Dict[str, List[Tuple[str, str]]]

    def of(self, category: str) -> np.ndarray:
        return self.by_category[category]


class CollisionChecker:
    """The robot's convex pieces and the self pairs worth checking, built once per chain."""

    def __init__(self, chain: KinematicChain, config: ClearanceConfig = ClearanceConfig()):
        self.chain = chain
        self.config = config
        model = chain.model
        has_collision = {p.link for p in model.collisions}
        prims = [p for p in model.collisions if p.link in chain.link_index]
        prims += [p for p in model.visuals if p.link in config.visual_obstacle_links
                  and p.link not in has_collision and p.link in chain.link_index]
        pieces: List[Piece] = []
        for shape, prim in enumerate(prims):
            pieces.extend(pieces_of(prim, shape, prim.link))
        self.pieces: Tuple[Piece, ...] = tuple(pieces)
        self._link_of_piece = np.array([chain.link_index[p.name] for p in pieces])
        self._local = np.stack([p.frame for p in pieces])
        self._half = np.stack([p.half for p in pieces])
        self._radius = np.array([p.radius for p in pieces])
        self._shape = np.array([p.shape for p in pieces])
        moving = set(chain.moving_links)
        self.moving_piece = np.array([p.name in moving for p in pieces])
        pairs = []
        for i, a in enumerate(pieces):
            for j, b in enumerate(pieces):
                if j <= i or a.shape == b.shape or a.name == b.name:
                    continue
                if a.name not in moving and b.name not in moving:
                    continue
                if self._adjacent(a.name, b.name):
                    continue
                pairs.append((i, j))
        self.self_pairs = np.array(pairs, dtype=int).reshape(-1, 2)
        self.self_link_pairs = sorted({tuple(sorted((pieces[i].name, pieces[j].name))) for i, j in pairs})
        self._cache: List[Tuple[tuple, _Pairs]] = []

    def _adjacent(self, a: str, b: str) -> bool:
        pj = self.chain.parent_joint
        return (a in pj and pj[a].parent == b) or (b in pj and pj[b].parent == a)

    def piece_frames(self, Q: np.ndarray, finger_positions: Optional[Dict[str, float]] = None) -> np.ndarray:
        """(B, P, 4, 4) robot piece poses in base_link."""
        frames = self.chain.link_frames_batch(Q, finger_positions)
        return frames[:, self._link_of_piece] @ self._local

    def _prepare(self, obstacles: Obstacles) -> "_Pairs":
        """Pair arrays for these obstacles (cached for the last few obstacle sets)."""
        key = obstacles.signature
        for cached, prepared in self._cache:
            if cached == key:
                return prepared
        n_robot = len(self.pieces)
        moving = np.flatnonzero(self.moving_piece)
        n_obs = len(obstacles.pieces)
        if n_obs:
            obs_half = np.stack([p.half for p in obstacles.pieces])
            obs_radius = np.array([p.radius for p in obstacles.pieces])
            obs_shape = np.array([p.shape for p in obstacles.pieces]) + int(self._shape.max()) + 1
            env = np.stack(np.meshgrid(moving, np.arange(n_obs) + n_robot, indexing="ij"), -1).reshape(-1, 2)
        else:
            obs_half = np.zeros((0, 3))
            obs_radius = obs_shape = np.zeros(0)
            env = np.zeros((0, 2), dtype=int)
        pairs = np.concatenate([self.self_pairs, env])
        shape = np.concatenate([self._shape, obs_shape]).astype(int)
        cats = np.array([SELF] * len(self.self_pairs) + [obstacles.categories[j - n_robot] for j in env[:, 1]])
        solid_key = shape[pairs[:, 0]] * (shape.max() + 1) + shape[pairs[:, 1]]
        order = np.argsort(solid_key, kind="stable")
        key_sorted = solid_key[order]
        starts = np.flatnonzero(np.r_[True, key_sorted[1:] != key_sorted[:-1]])
        first = order[starts]
        names = [p.name for p in self.pieces] + [p.name for p in obstacles.pieces]
        columns = {cat: np.flatnonzero(cats[first] == cat) for cat in CATEGORIES}
        solid_names = [(names[pairs[f, 0]], names[pairs[f, 1]]) for f in first]
        prepared = _Pairs(pairs, np.concatenate([self._half, obs_half]),
                          np.concatenate([self._radius, obs_radius]), order, starts, columns, solid_names)
        self._cache = ([(key, prepared)] + self._cache)[:CACHE_SIZE]
        return prepared

    def clearances(self, Q: np.ndarray, obstacles: Obstacles,
                   finger_positions: Optional[Dict[str, float]] = None) -> Clearances:
        """Clearances (capped at ``config.cap``) of configurations ``Q`` (B, n)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        B = Q.shape[0]
        prep = self._prepare(obstacles)
        robot = self.piece_frames(Q, finger_positions)  # (B, P, 4, 4)
        obs_frames = obstacles.frames
        frames = np.concatenate([robot, np.broadcast_to(obs_frames, (B,) + obs_frames.shape)], axis=1)
        dist = self._pair_distances(frames, prep.half, prep.radius, prep.pairs)  # (B, npairs)
        # a solid pair's distance is the max over its pieces' combinations
        solid = np.maximum.reduceat(dist[:, prep.order], prep.starts, axis=1)  # (B, nsolids)
        out: Dict[str, np.ndarray] = {}
        closest: Dict[str, List[Tuple[str, str]]] = {}
        cap = self.config.cap
        rows = np.arange(B)
        for cat in CATEGORIES:
            cols = prep.columns[cat]
            if cols.size == 0:
                out[cat] = np.full(B, cap)
                closest[cat] = [("", "")] * B
                continue
            sub = solid[:, cols]
            arg = np.argmin(sub, axis=1)
            out[cat] = np.minimum(sub[rows, arg], cap)
            closest[cat] = [prep.solid_names[cols[a]] for a in arg]
        return Clearances(out, closest)

    def _pair_distances(self, frames: np.ndarray, half: np.ndarray, radius: np.ndarray,
                        pairs: np.ndarray) -> np.ndarray:
        B = frames.shape[0]
        ia, ib = pairs[:, 0], pairs[:, 1]
        pos, rot = frames[:, :, :3, 3], frames[:, :, :3, :3]
        cA, cB = pos[:, ia], pos[:, ib]  # (B, n, 3)
        bound = np.linalg.norm(half, axis=1) + radius
        centre_gap = np.linalg.norm(cA - cB, axis=2) - bound[ia] - bound[ib]  # lower bound
        cap = self.config.cap
        dist = np.minimum(np.maximum(centre_gap, 0.0), cap)
        near = centre_gap < cap
        if np.any(near):
            b, k = np.nonzero(near)
            d = box_distance_lower_bound(cA[b, k], rot[b, ia[k]], half[ia[k]],
                                         cB[b, k], rot[b, ib[k]], half[ib[k]],
                                         self.config.iterations, enough=cap)
            dist[b, k] = np.minimum(d - radius[ia[k]] - radius[ib[k]], cap)
        return dist.reshape(B, -1)
