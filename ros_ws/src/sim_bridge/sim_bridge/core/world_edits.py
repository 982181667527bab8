"""Test-only changes to a generated world: the bridge's ``world_edits`` parameter.

Tests and benchmarks need worlds the generator would not draw (two cubes in a row across
the route, a walled-in pocket), a map that lies (a cube that is not where the semantic
map says) and a target that moves after a goal was sent (a missed grasp). One JSON
object, every key optional::

    {"cubes":          {"obstacle0": [x, y, yaw], ...},
     "unmapped_cubes": {"obstacle1": [x, y, yaw], ...},
     "target_moves":   [[t_s, dx, dy], ...],
     "target_nudges":  [[within_m, dx, dy], ...]}

``cubes`` move before the semantic map is written (map and physics agree);
``unmapped_cubes`` move in physics only (the semantic map keeps the generated pose);
``target_moves`` teleport the cylinder by (dx, dy) in the map frame, at rest, at the
first control instant at or after sim time ``t_s``; ``target_nudges`` do the same at the
first instant the gripper's TCP comes within ``within_m`` of the cylinder's centre (each
once, in order: a grasp that closes on nothing, whenever the arm gets there). Poses are in
the map frame (m, rad).
Pure Python: :func:`parse_world_edits` raises :class:`WorldEditsError` naming the bad
key or value; :func:`apply_edits` gives the world to map and the world to build.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Dict, List, Tuple

from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.text_input import guarded_parse

from navgrasp_common.core.world_gen import WorldSpec

KEYS = ("cubes", "unmapped_cubes", "target_moves", "target_nudges")


class WorldEditsError(ValueError):
    """A ``world_edits`` text that is not the documented JSON object."""


@dataclass(frozen=True)
class WorldEdits:
    cubes: Dict[str, Pose2D] = dataclasses.field(default_factory=dict)
    unmapped_cubes: Dict[str, Pose2D] = dataclasses.field(default_factory=dict)
    target_moves: Tuple[Tuple[float, float, float], ...] = ()  # (t_s, dx, dy), sorted by t_s
    target_nudges: Tuple[Tuple[float, float, float], ...] = ()  # (within_m, dx, dy), in order

    @property
    def empty(self) -> bool:
        return not (self.cubes or self.unmapped_cubes or self.target_moves or self.target_nudges)


def _numbers(value, count: int, where: str) -> List[float]:
    if (not isinstance(value, list) or len(value) != count
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        raise WorldEditsError(f"world_edits: {where} must be a list of {count} numbers, got {value!r}")
    out = [float(v) for v in value]
    if not all(math.isfinite(v) for v in out):
        raise WorldEditsError(f"world_edits: {where} must be finite, got {value!r}")
    return out


def _poses(value, key: str) -> Dict[str, Pose2D]:
    if not isinstance(value, dict):
        raise WorldEditsError(f"world_edits: {key} must be an object of name: [x, y, yaw], got {value!r}")
    return {str(name): Pose2D(*_numbers(pose, 3, f"{key}.{name}")) for name, pose in value.items()}


def parse_world_edits(text: str) -> WorldEdits:
    """The edits in ``text`` ('' or whitespace: none)."""
    if not text.strip():
        return WorldEdits()
    return guarded_parse(text, "world_edits", lambda t: _edits_of(json.loads(t)), error=WorldEditsError)


def _edits_of(data) -> WorldEdits:
    if not isinstance(data, dict):
        raise WorldEditsError(f"world_edits must be a JSON object, got {type(data).__name__}")
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise WorldEditsError(f"world_edits: unknown keys {unknown} (known: {', '.join(KEYS)})")
    lists = {}
    for key, first in (("target_moves", "t_s"), ("target_nudges", "within_m")):
        items = data.get(key, [])
        if not isinstance(items, list):
            raise WorldEditsError(f"world_edits: {key} must be a list of [{first}, dx, dy], got {items!r}")
        lists[key] = [tuple(_numbers(m, 3, f"{key}[{i}]")) for i, m in enumerate(items)]
    if any(m[0] < 0.0 for m in lists["target_moves"]):
        raise WorldEditsError("world_edits: target_moves times must be >= 0")
    if any(m[0] <= 0.0 for m in lists["target_nudges"]):
        raise WorldEditsError("world_edits: target_nudges distances must be > 0")
    return WorldEdits(_poses(data.get("cubes", {}), "cubes"),
                      _poses(data.get("unmapped_cubes", {}), "unmapped_cubes"),
                      tuple(sorted(lists["target_moves"])), tuple(lists["target_nudges"]))


def _moved(spec: WorldSpec, poses: Dict[str, Pose2D], key: str) -> WorldSpec:
    names = {c.name for c in spec.cubes}
    unknown = sorted(set(poses) - names)
    if unknown:
        raise WorldEditsError(f"world_edits: {key} names unknown cubes {unknown} (world has {sorted(names)})")
    cubes = [dataclasses.replace(c, pose=poses.get(c.name, c.pose)) for c in spec.cubes]
    return dataclasses.replace(spec, cubes=cubes)


def apply_edits(spec: WorldSpec, edits: WorldEdits) -> Tuple[WorldSpec, WorldSpec]:
    """(world the semantic map describes, world the physics builds) for ``spec``."""
    mapped = _moved(spec, edits.cubes, "cubes")
    return mapped, _moved(mapped, edits.unmapped_cubes, "unmapped_cubes")
