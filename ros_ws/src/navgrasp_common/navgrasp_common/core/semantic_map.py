"""The semantic map (/semantic_map, initial_map.json) as typed data: one writer, one parser.

The robot's prior knowledge of a world: the room, the table and the floor obstacles
(cubes), never the target. The simulator writes it (:meth:`SemanticMap.to_json`), every
autonomy node reads it with :func:`parse_semantic_map`, the one guarded entry point for
the text: any malformed input (bad JSON, nesting too deep, a missing or wrong field)
raises :class:`SemanticMapError` with a one-line message naming the field.

Units: metres, radians, kilograms; poses in the ``map`` frame (DESIGN.md section 3).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, List, Mapping, Tuple

from .pose import Pose2D
from .text_input import guarded_parse

MAX_TEXT_BYTES = 1 << 20  # a semantic map is a few kB; refuse anything absurdly large


class SemanticMapError(ValueError):
    """The semantic map text or document is malformed (one line, naming the field)."""


@dataclass(frozen=True)
class Walls:
    """Inner wall faces of the rectangular room (m)."""
    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """(x, y) at least ``margin`` inside the walls."""
        return (self.x_min + margin <= x <= self.x_max - margin
                and self.y_min + margin <= y <= self.y_max - margin)

    def room_behind(self, x: float, y: float, yaw: float) -> float:
        """Distance (m) from (x, y) straight back, against heading ``yaw``, to a wall."""
        dx, dy = -math.cos(yaw), -math.sin(yaw)
        out = math.inf
        for d, p, lo, hi in ((dx, x, self.x_min, self.x_max), (dy, y, self.y_min, self.y_max)):
            if d > 1e-12:
                out = min(out, (hi - p) / d)
            elif d < -1e-12:
                out = min(out, (lo - p) / d)
        return out


@dataclass(frozen=True)
class Room:
    size: Tuple[float, float, float]  # m, x y z
    walls: Walls
    wall_thickness: float  # m


@dataclass(frozen=True)
class Table:
    pose: Pose2D  # centre of the footprint on the floor, yaw of its long side (local x)
    size: Tuple[float, float]  # m, top length (local x) and depth (local y)
    height: float  # m, top surface above the floor
    top_thickness: float  # m
    leg_size: float  # m, square legs
    legs: Tuple[Tuple[float, float], ...]  # leg centres in map (m)

    def to_world(self, dx: float, dy: float) -> Tuple[float, float]:
        """A point in the table frame, in map."""
        return self.pose.apply(dx, dy)

    def to_local(self, x: float, y: float) -> Tuple[float, float]:
        """A map point in the table frame."""
        return self.pose.to_local(x, y)

    def distance_to_top(self, x: float, y: float) -> float:
        """Distance (m) from a map point to the top's footprint (0 on or inside it)."""
        lx, ly = self.to_local(x, y)
        ex, ey = abs(lx) - self.size[0] / 2.0, abs(ly) - self.size[1] / 2.0
        return math.hypot(max(ex, 0.0), max(ey, 0.0))


@dataclass(frozen=True)
class Obstacle:
    name: str
    color: str
    pose: Pose2D  # centre of the footprint on the floor
    size: Tuple[float, float, float]  # m, along its own x, y and up
    mass: float  # kg


@dataclass(frozen=True)
class SemanticMap:
    frame_id: str
    seed: int
    room: Room
    table: Table
    obstacles: Tuple[Obstacle, ...]

    def to_dict(self) -> dict:
        """The JSON document (initial_map.json)."""
        w = self.room.walls
        t = self.table
        return {
            "frame_id": self.frame_id,
            "seed": self.seed,
            "room": {"size": list(self.room.size),
                     "walls": {"x_min": w.x_min, "x_max": w.x_max, "y_min": w.y_min, "y_max": w.y_max},
                     "wall_thickness": self.room.wall_thickness},
            "table": {"pose": _pose_dict(t.pose), "size": list(t.size), "height": t.height,
                      "top_thickness": t.top_thickness, "leg_size": t.leg_size,
                      "legs": [list(p) for p in t.legs]},
            "obstacles": [{"name": o.name, "color": o.color, "pose": _pose_dict(o.pose),
                           "size": list(o.size), "mass": o.mass} for o in self.obstacles],
        }

    def to_json(self, indent: int | None = None) -> str:
        """The text published on /semantic_map (``indent=None``) or written to a file."""
        return json.dumps(self.to_dict(), indent=indent, sort_keys=True)

    def obstacle(self, name: str) -> Obstacle:
        for o in self.obstacles:
            if o.name == name:
                return o
        raise KeyError(name)


def _pose_dict(p: Pose2D) -> dict:
    return {"x": p.x, "y": p.y, "yaw": p.yaw}


# ---------------------------------------------------------------- parsing
def parse_semantic_map(text: str | bytes) -> SemanticMap:
    """The one guarded entry point for semantic map text (JSON), through
    :func:`~navgrasp_common.core.text_input.guarded_parse`. Raises
    :class:`SemanticMapError`, one line, for anything malformed."""
    return guarded_parse(text, "semantic_map", lambda t: semantic_map_from_dict(json.loads(t)),
                         error=SemanticMapError, max_chars=MAX_TEXT_BYTES)


def semantic_map_from_dict(doc: Any) -> SemanticMap:
    """A parsed JSON document -> :class:`SemanticMap`; raises :class:`SemanticMapError`."""
    if not isinstance(doc, Mapping):
        raise SemanticMapError(f"semantic_map: expected a JSON object, got {type(doc).__name__}")
    frame = doc.get("frame_id", "map")
    if frame != "map":
        raise SemanticMapError(f"frame_id: expected 'map', got {frame!r}")
    seed = doc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise SemanticMapError(f"seed: expected an integer, got {type(seed).__name__}")
    room = _get(doc, "room", "")
    walls_doc = _get(room, "walls", "room")
    bounds = {k: _finite(_get(walls_doc, k, "room.walls"), f"room.walls.{k}")
              for k in ("x_min", "x_max", "y_min", "y_max")}
    if not bounds["x_min"] < bounds["x_max"]:
        raise SemanticMapError("room.walls.x_min must be < room.walls.x_max")
    if not bounds["y_min"] < bounds["y_max"]:
        raise SemanticMapError("room.walls.y_min must be < room.walls.y_max")
    walls = Walls(**bounds)
    size = room.get("size", [walls.x_max - walls.x_min, walls.y_max - walls.y_min, 10.0])
    thickness = room.get("wall_thickness", 0.1)
    parsed_room = Room(tuple(_positive_list(size, 3, "room.size")), walls,  # type: ignore[arg-type]
                       _positive(thickness, "room.wall_thickness"))

    obstacles: List[Obstacle] = []
    items = _get(doc, "obstacles", "")
    if not isinstance(items, list):
        raise SemanticMapError("obstacles: expected a list")
    for i, obs in enumerate(items):
        where = f"obstacles[{i}]"
        if not isinstance(obs, Mapping):
            raise SemanticMapError(f"{where}: expected an object")
        pose = _pose(_get(obs, "pose", where), f"{where}.pose")
        osize = _positive_list(_get(obs, "size", where), 3, f"{where}.size")
        name = obs.get("name", f"obstacle{i}")
        color = obs.get("color", "")
        if not isinstance(name, str):
            raise SemanticMapError(f"{where}.name: expected a string")
        if not isinstance(color, str):
            raise SemanticMapError(f"{where}.color: expected a string")
        mass = _positive(obs.get("mass", 1.0), f"{where}.mass")
        obstacles.append(Obstacle(name, color, pose, tuple(osize), mass))  # type: ignore[arg-type]

    table = _get(doc, "table", "")
    tpose = _pose(_get(table, "pose", "table"), "table.pose")
    tsize = _positive_list(_get(table, "size", "table"), 2, "table.size")
    height = _positive(_get(table, "height", "table"), "table.height")
    top = _positive(_get(table, "top_thickness", "table"), "table.top_thickness")
    if top >= height:
        raise SemanticMapError("table.top_thickness must be < table.height")
    leg = _positive(_get(table, "leg_size", "table"), "table.leg_size")
    legs_doc = _get(table, "legs", "table")
    if not isinstance(legs_doc, list):
        raise SemanticMapError("table.legs: expected a list of [x, y]")
    legs = []
    for i, xy in enumerate(legs_doc):
        where = f"table.legs[{i}]"
        if not isinstance(xy, (list, tuple)) or len(xy) != 2:
            raise SemanticMapError(f"{where}: expected [x, y]")
        legs.append(tuple(_finite(v, where) for v in xy))
    parsed_table = Table(tpose, tuple(tsize), height, top, leg, tuple(legs))  # type: ignore[arg-type]
    return SemanticMap("map", seed, parsed_room, parsed_table, tuple(obstacles))


def _get(doc: Any, key: str, where: str) -> Any:
    """``doc[key]``; ``where`` is the dotted path of ``doc`` ("" at the top)."""
    path = f"{where}.{key}" if where else key
    if not isinstance(doc, Mapping):
        raise SemanticMapError(f"{where or 'semantic_map'}: expected an object")
    if key not in doc:
        raise SemanticMapError(f"{path}: missing")
    return doc[key]


def _finite(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SemanticMapError(f"{where}: expected a number, got {type(value).__name__}")
    out = float(value)
    if not math.isfinite(out):
        raise SemanticMapError(f"{where}: must be finite, got {out}")
    return out


def _positive(value: Any, where: str) -> float:
    out = _finite(value, where)
    if out <= 0.0:
        raise SemanticMapError(f"{where}: must be > 0, got {out}")
    return out


def _positive_list(value: Any, length: int, where: str) -> List[float]:
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise SemanticMapError(f"{where}: expected a list of {length} numbers")
    return [_positive(v, f"{where}[{i}]") for i, v in enumerate(value)]


def _pose(value: Any, where: str) -> Pose2D:
    if not isinstance(value, Mapping):
        raise SemanticMapError(f"{where}: expected an object with x, y, yaw")
    return Pose2D(*(_finite(_get(value, k, where), f"{where}.{k}") for k in ("x", "y", "yaw")))
