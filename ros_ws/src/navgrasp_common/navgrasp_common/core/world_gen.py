"""Seeded random worlds: table pose, target spot and five cubes, always solvable.

Pure numpy. ``generate_world(seed)`` returns a :class:`WorldSpec`; the same seed gives
the same world on every machine. A layout is accepted only when a collision-free route
for the robot's footprint exists from the spawn pose to the approach pose beside the
table's long edge nearest the target (checked on an occupancy grid, see
:func:`solvable`); otherwise it is resampled.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Obstacle, Room, SemanticMap, Table, Walls

ROOM_HALF = 5.0  # m, walls at x, y = +-5
ROOM_HEIGHT = 10.0  # m
WALL_THICKNESS = 0.1  # m
TABLE_SIZE = (1.5, 0.8)  # m, top length (local x) and depth (local y)
TABLE_HEIGHT = 0.625  # m, top surface above the floor
TABLE_TOP_THICKNESS = 0.05  # m
TABLE_LEG_SIZE = 0.06  # m, square legs
TABLE_LEG_INSET = 0.05  # m, leg centre inset from the top's corner
TARGET_RADIUS = 0.04  # m
TARGET_HEIGHT = 0.12  # m
TARGET_MASS = 0.5  # kg
TARGET_OFFSET_RANGE = (0.6, 0.3)  # m, |dx|, |dy| in the table frame
CUBE_SIZE = 0.4  # m
CUBE_MASS = 10.0  # kg
CUBE_COLORS = (  # name, rgba; order fixed by the contract
    ("blue", (0.0, 0.2, 1.0, 1.0)),
    ("pink", (1.0, 0.4, 0.75, 1.0)),
    ("orange", (1.0, 0.55, 0.0, 1.0)),
    ("yellow", (1.0, 0.9, 0.0, 1.0)),
    ("black", (0.05, 0.05, 0.05, 1.0)),
)
CLEARANCE = 0.2  # m, between cubes, and between cubes and the table
ROBOT_RADIUS = 0.36  # m, circumscribed footprint radius (0.5 x 0.5 with wheels)
SPAWN_CLEARANCE = 0.3  # m, free ring around the spawn footprint
APPROACH_GAP = 0.08  # m, least gap between the base's front and the table edge when grasping
GRASP_REACH = 0.60  # m, preferred base-centre-to-target distance (arm comfortably bent)
ROBOT_HALF_LENGTH = 0.25  # m
GRID_RESOLUTION = 0.05  # m
ROUTE_MARGIN = 0.05  # m, extra inflation of obstacles for the route check


@dataclass
class Cube:
    name: str
    color: str
    rgba: Tuple[float, float, float, float]
    pose: Pose2D
    size: float = CUBE_SIZE
    mass: float = CUBE_MASS


@dataclass
class WorldSpec:
    seed: int
    table: Pose2D
    target_offset: Tuple[float, float]  # table frame, m
    cubes: List[Cube]
    attempts: int = 1  # layouts drawn before this solvable one
    approach: Optional[Pose2D] = None  # approach pose next to the target's nearest long edge
    table_size: Tuple[float, float] = TABLE_SIZE
    table_height: float = TABLE_HEIGHT

    @property
    def target_xy(self) -> Tuple[float, float]:
        return table_to_world(self.table, *self.target_offset)

    @property
    def target_z(self) -> float:
        """Cylinder centre height when resting on the table."""
        return self.table_height + TARGET_HEIGHT / 2.0

    def table_legs(self) -> List[Tuple[float, float]]:
        """World xy of the four leg centres."""
        return [table_to_world(self.table, lx, ly) for lx, ly in table_leg_offsets()]

    def semantic_map(self) -> SemanticMap:
        """The robot's prior knowledge (initial_map.json): everything except the target."""
        room = Room((2 * ROOM_HALF, 2 * ROOM_HALF, ROOM_HEIGHT),
                    Walls(-ROOM_HALF, ROOM_HALF, -ROOM_HALF, ROOM_HALF), WALL_THICKNESS)
        table = Table(self.table, tuple(self.table_size), self.table_height, TABLE_TOP_THICKNESS,
                      TABLE_LEG_SIZE, tuple(self.table_legs()))
        obstacles = tuple(Obstacle(c.name, c.color, c.pose, (c.size,) * 3, c.mass) for c in self.cubes)
        return SemanticMap("map", self.seed, room, table, obstacles)


def table_leg_offsets() -> List[Tuple[float, float]]:
    """Leg centres in the table frame (m)."""
    lx = TABLE_SIZE[0] / 2 - TABLE_LEG_INSET
    ly = TABLE_SIZE[1] / 2 - TABLE_LEG_INSET
    return [(sx * lx, sy * ly) for sx in (-1, 1) for sy in (-1, 1)]


def table_to_world(table: Pose2D, dx: float, dy: float) -> Tuple[float, float]:
    return table.apply(dx, dy)


def world_to_table(table: Pose2D, x: float, y: float) -> Tuple[float, float]:
    return table.to_local(x, y)


def approach_pose(table: Pose2D, target_offset: Tuple[float, float],
                  gap: float = APPROACH_GAP) -> Pose2D:
    """Base pose beside the long edge nearest the target, facing the table, level with it.

    The base centre is ``GRASP_REACH`` from the target, but never closer to the edge than
    ``gap`` in front of the base (targets deep on the table are reached with a straighter arm).
    """
    edge_to_target = TABLE_SIZE[1] / 2 - abs(target_offset[1])
    return _pose_beside_edge(table, target_offset,
                             max(gap + ROBOT_HALF_LENGTH, GRASP_REACH - edge_to_target))


def staging_pose(table: Pose2D, target_offset: Tuple[float, float]) -> Pose2D:
    """Where the free-space route ends: straight back from the approach pose, far enough
    from the table that the robot's turning circle clears it. The last leg is a straight
    drive forward to :func:`approach_pose`."""
    return _pose_beside_edge(table, target_offset, ROBOT_RADIUS + ROUTE_MARGIN + GRID_RESOLUTION)


def _pose_beside_edge(table: Pose2D, target_offset: Tuple[float, float], distance: float) -> Pose2D:
    dx, dy = target_offset
    side = 1.0 if dy >= 0 else -1.0
    dist = TABLE_SIZE[1] / 2 + distance
    x, y = table_to_world(table, dx, side * dist)
    yaw = math.atan2(math.sin(table.yaw - side * math.pi / 2), math.cos(table.yaw - side * math.pi / 2))
    return Pose2D(x, y, yaw)


def point_rect_distance(px, py, centre: Pose2D, half: Tuple[float, float]):
    """Distance (vectorised over px, py) from points to a yawed rectangle (0 inside)."""
    c, s = math.cos(centre.yaw), math.sin(centre.yaw)
    ddx, ddy = px - centre.x, py - centre.y
    lx = np.abs(c * ddx + s * ddy) - half[0]
    ly = np.abs(-s * ddx + c * ddy) - half[1]
    return np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))


def occupancy_grid(spec: WorldSpec, inflation: float,
                   resolution: float = GRID_RESOLUTION) -> Tuple[np.ndarray, np.ndarray]:
    """Boolean grid (True = centre of the robot may not be there) and cell centres (1D)."""
    n = int(round(2 * ROOM_HALF / resolution))
    centres = -ROOM_HALF + resolution * (np.arange(n) + 0.5)
    gx, gy = np.meshgrid(centres, centres, indexing="ij")
    blocked = (np.abs(gx) > ROOM_HALF - inflation) | (np.abs(gy) > ROOM_HALF - inflation)
    half_table = (TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2)
    blocked |= point_rect_distance(gx, gy, spec.table, half_table) < inflation
    for cube in spec.cubes:
        blocked |= point_rect_distance(gx, gy, cube.pose, (cube.size / 2, cube.size / 2)) < inflation
    return blocked, centres


def find_route(spec: WorldSpec, start=(0.0, 0.0), goal: Optional[Pose2D] = None,
               inflation: float = ROBOT_RADIUS + ROUTE_MARGIN) -> Optional[np.ndarray]:
    """Cell-centre path (k x 2, m) of the inflated footprint from start to goal, or None.

    Breadth-first search on a 4-connected occupancy grid; the robot's footprint is a
    circle of radius ``inflation`` so it may turn anywhere on the path.
    """
    goal = goal or spec.approach
    blocked, centres = occupancy_grid(spec, inflation)
    n = len(centres)

    def cell(x, y):
        return (int(np.clip((x + ROOM_HALF) / GRID_RESOLUTION, 0, n - 1)),
                int(np.clip((y + ROOM_HALF) / GRID_RESOLUTION, 0, n - 1)))

    s, g = cell(*start), cell(goal.x, goal.y)
    if blocked[s] or blocked[g]:
        return None
    parent = {s: s}
    queue = deque([s])
    while queue:
        here = queue.popleft()
        if here == g:
            path = [here]
            while path[-1] != s:
                path.append(parent[path[-1]])
            cells = np.array(path[::-1])
            return centres[cells]
        i, j = here
        for nxt in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= nxt[0] < n and 0 <= nxt[1] < n and nxt not in parent and not blocked[nxt]:
                parent[nxt] = here
                queue.append(nxt)
    return None


def final_leg_clear(spec: WorldSpec, start: Pose2D, end: Pose2D,
                    clearance: float = ROBOT_RADIUS + ROUTE_MARGIN) -> bool:
    """True when no cube or wall comes within ``clearance`` of the straight leg start -> end."""
    pts = np.linspace((start.x, start.y), (end.x, end.y), 20)
    if np.any(np.abs(pts) > ROOM_HALF - clearance):
        return False
    for cube in spec.cubes:
        if np.any(point_rect_distance(pts[:, 0], pts[:, 1], cube.pose,
                                   (cube.size / 2, cube.size / 2)) < clearance):
            return False
    return True


def solvable(spec: WorldSpec) -> bool:
    """Route from the spawn to the staging pose, then a clear straight leg to the approach."""
    staging = staging_pose(spec.table, spec.target_offset)
    return (find_route(spec, goal=staging) is not None
            and final_leg_clear(spec, staging, spec.approach))


@dataclass
class WorldLimits:
    """Sampling bounds, m."""
    table_margin: float = 0.4  # table corners at least this far from the walls
    table_spawn_distance: float = 1.8  # table centre at least this far from the spawn
    max_attempts: int = 500


def _sample_table(rng: np.random.Generator, limits: WorldLimits) -> Pose2D:
    half_diag = math.hypot(*TABLE_SIZE) / 2
    span = ROOM_HALF - limits.table_margin
    while True:
        yaw = float(rng.uniform(-math.pi, math.pi))
        c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
        ex = c * TABLE_SIZE[0] / 2 + s * TABLE_SIZE[1] / 2  # half extents of the yawed box
        ey = s * TABLE_SIZE[0] / 2 + c * TABLE_SIZE[1] / 2
        x = float(rng.uniform(-span + ex, span - ex))
        y = float(rng.uniform(-span + ey, span - ey))
        if math.hypot(x, y) >= max(limits.table_spawn_distance, half_diag + ROBOT_RADIUS):
            return Pose2D(x, y, yaw)


def _sample_cubes(rng: np.random.Generator, table: Pose2D) -> Optional[List[Cube]]:
    half_diag = CUBE_SIZE / math.sqrt(2)
    span = ROOM_HALF - half_diag - 0.05
    cubes: List[Cube] = []
    for name_index, (color, rgba) in enumerate(CUBE_COLORS):
        for _ in range(200):
            x, y = (float(v) for v in rng.uniform(-span, span, size=2))
            yaw = float(rng.uniform(-math.pi / 4, math.pi / 4))
            if math.hypot(x, y) < ROBOT_RADIUS + SPAWN_CLEARANCE + half_diag:
                continue
            if point_rect_distance(np.array(x), np.array(y), table,
                                (TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2)) < half_diag + CLEARANCE:
                continue
            if any(math.hypot(x - c.pose.x, y - c.pose.y) < 2 * half_diag + CLEARANCE for c in cubes):
                continue
            cubes.append(Cube(f"obstacle{name_index}", color, rgba, Pose2D(x, y, yaw)))
            break
        else:
            return None
    return cubes


def generate_world(seed: int, limits: Optional[WorldLimits] = None) -> WorldSpec:
    """The solvable world for ``seed``. Raises RuntimeError if none is found in budget."""
    limits = limits or WorldLimits()
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x6E61]))  # 'na'
    for attempt in range(1, limits.max_attempts + 1):
        table = _sample_table(rng, limits)
        offset = (float(rng.uniform(-TARGET_OFFSET_RANGE[0], TARGET_OFFSET_RANGE[0])),
                  float(rng.uniform(-TARGET_OFFSET_RANGE[1], TARGET_OFFSET_RANGE[1])))
        cubes = _sample_cubes(rng, table)
        if cubes is None:
            continue
        spec = WorldSpec(seed=int(seed), table=table, target_offset=offset, cubes=cubes,
                         attempts=attempt, approach=approach_pose(table, offset))
        if solvable(spec):
            return spec
    raise RuntimeError(f"no solvable world for seed {seed} in {limits.max_attempts} attempts")
