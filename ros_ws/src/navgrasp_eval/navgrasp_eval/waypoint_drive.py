"""Scripted drives through a generated world, for benchmarks and golden bags.

Not autonomy: the driver steers on the TRUE pose (/ground_truth/odom), like a test rig
pushing a robot along a chosen path, so that the localization under test is measured on
a known, repeatable drive. A plan for a world covers what the localization issue asks
for: a route past the cubes (the occupancy-grid route keeps the footprint just clear of
them), turns in place where the route bends sharply, arcs where it bends gently, and a
straight push that moves a cube out of its mapped place.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from sim_bridge.core.world_gen import (CUBE_SIZE, ROBOT_HALF_LENGTH, Pose2D, WorldSpec, find_route,
                                       occupancy_grid, staging_pose)

CRUISE = 0.3  # m/s
PUSH_SPEED = 0.25  # m/s
REVERSE_SPEED = -0.2  # m/s
MAX_OMEGA = 0.6  # rad/s
TURN_IN_PLACE = 0.6  # rad: larger heading errors are turned on the spot
REACHED = 0.12  # m
NEAR = 0.3  # m, a waypoint this close and behind the base counts as reached
PUSH_RUN_UP = 0.45  # m between the base's front and the cube face before pushing
PUSH_DISTANCE = 0.5  # m the cube is pushed
BACK_OFF = 0.5  # m reversed after the push


@dataclass
class Leg:
    """Drive to (x, y); mode 'route' (turn or arc), 'straight' (no turning on the spot)
    or 'reverse' (straight back until level with the point)."""
    x: float
    y: float
    mode: str = "route"
    speed: float = CRUISE


def _line_free(blocked: np.ndarray, centres: np.ndarray, a, b) -> bool:
    res = centres[1] - centres[0]
    n = int(math.hypot(b[0] - a[0], b[1] - a[1]) / (res / 2)) + 2
    for t in np.linspace(0.0, 1.0, n):
        x, y = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
        i = int(np.clip((x - centres[0]) / res + 0.5, 0, len(centres) - 1))
        j = int(np.clip((y - centres[0]) / res + 0.5, 0, len(centres) - 1))
        if blocked[i, j]:
            return False
    return True


def simplify(path: np.ndarray, spec: WorldSpec) -> List[Tuple[float, float]]:
    """Grid path -> few waypoints, keeping each straight leg clear of the inflated map."""
    blocked, centres = occupancy_grid(spec, 0.36)
    out = [tuple(path[0])]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not _line_free(blocked, centres, path[i], path[j]):
            j -= 1
        out.append(tuple(path[j]))
        i = j
    return out[1:]


def plan(spec: WorldSpec) -> List[Leg]:
    """Route to a cube, push it PUSH_DISTANCE away from the spawn, back off, route to the
    table's staging pose (on a map with the cube where it was pushed to)."""
    cubes = sorted(spec.cubes, key=lambda c: math.hypot(c.pose.x, c.pose.y))
    for cube in cubes:
        c = np.array([cube.pose.x, cube.pose.y])
        u = c / np.linalg.norm(c)
        contact = CUBE_SIZE / 2 + ROBOT_HALF_LENGTH
        pre = c - u * (contact + PUSH_RUN_UP)
        route = find_route(spec, goal=Pose2D(float(pre[0]), float(pre[1]), 0.0))
        if route is None:
            continue
        end = c - u * contact + u * PUSH_DISTANCE
        back = end - u * BACK_OFF
        moved = dataclasses.replace(cube, pose=dataclasses.replace(
            cube.pose, x=float(c[0] + u[0] * PUSH_DISTANCE), y=float(c[1] + u[1] * PUSH_DISTANCE)))
        after = dataclasses.replace(spec, cubes=[moved if k is cube else k for k in spec.cubes])
        home = find_route(after, start=tuple(back), goal=staging_pose(spec.table, spec.target_offset))
        legs = [Leg(x, y) for x, y in simplify(route, spec)]
        legs += [Leg(*end, mode="straight", speed=PUSH_SPEED), Leg(*back, mode="reverse",
                                                                   speed=REVERSE_SPEED)]
        if home is not None:
            legs += [Leg(x, y) for x, y in simplify(home, after)]
        return legs
    raise RuntimeError(f"seed {spec.seed}: no cube can be reached for a push")


def plan_length(start: Tuple[float, float], legs: List[Leg]) -> float:
    pts = [start] + [(leg.x, leg.y) for leg in legs]
    return float(sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:])))


class WaypointDriver:
    """(v, omega) for the true pose; ``done`` once every leg is driven."""

    def __init__(self, legs: List[Leg]) -> None:
        self.legs = list(legs)
        self.index = 0

    @property
    def done(self) -> bool:
        return self.index >= len(self.legs)

    def command(self, x: float, y: float, yaw: float) -> Tuple[float, float]:
        while not self.done:
            leg = self.legs[self.index]
            dx, dy = leg.x - x, leg.y - y
            ahead = dx * math.cos(yaw) + dy * math.sin(yaw)  # m along the heading
            if leg.mode == "reverse":
                if ahead > -0.02:  # passed it, backwards
                    self.index += 1
                    continue
                return leg.speed, 0.0  # straight back, heading held by the wheels
            dist = math.hypot(dx, dy)
            # a point right beside or behind the base cannot be reached by turning on the
            # spot (base_link circles the turning centre): count it as reached
            if dist > REACHED and not (dist < NEAR and ahead < 0.0):
                break
            self.index += 1
        if self.done:
            return 0.0, 0.0
        bearing = math.atan2(dy, dx)
        err = math.atan2(math.sin(bearing - yaw), math.cos(bearing - yaw))
        omega = float(np.clip(2.0 * err, -MAX_OMEGA, MAX_OMEGA))
        if leg.mode == "route" and abs(err) > TURN_IN_PLACE:
            return 0.0, omega
        dist = math.hypot(dx, dy)
        speed = leg.speed if dist > 0.3 or self.index + 1 < len(self.legs) else leg.speed * max(dist / 0.3, 0.3)
        return speed, omega


def drive_duration(spec: WorldSpec, legs: Optional[List[Leg]] = None, limit: float = 90.0) -> float:
    """Sim seconds that comfortably cover the plan (travel + turns), at most ``limit``."""
    legs = legs if legs is not None else plan(spec)
    return min(limit, 5.0 + plan_length((0.0, 0.0), legs) / 0.22 + 3.0 * len(legs))
