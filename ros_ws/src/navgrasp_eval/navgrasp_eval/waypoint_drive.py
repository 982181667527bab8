"""Scripted drives through a generated world, for benchmarks and golden bags.

Not autonomy: the driver steers on the TRUE pose (/ground_truth/odom), like a test rig
pushing a robot along a chosen path, so that the localization under test is measured on
a known, repeatable drive. A plan for a world covers what the localization issue asks
for: a route past the cubes (the occupancy-grid route keeps the footprint just clear of
them), turns in place where the route bends sharply, arcs where it bends gently, and a
straight push that moves a cube out of its mapped place.

:func:`blocked_plan` drives of another kind hold the base against something while the
wheels keep turning ('press' legs, timed in sim seconds): a wall, the table's long edge,
or a cube pinned against a wall.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from navgrasp_common.core.world_gen import (CUBE_SIZE, ROBOT_HALF_LENGTH, ROBOT_RADIUS, ROOM_HALF, TABLE_SIZE,
                                       Pose2D, WorldSpec, find_route, occupancy_grid, staging_pose)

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
PRESS_SPEED = 0.3  # m/s commanded into the obstacle
PRESS_STALL_S = 5.0  # sim s the wheels keep turning after the base's expected contact
PRESS_RUN_UP = 0.5  # m between the base's front and the obstacle when the press starts
PRESS_BEYOND = 1.0  # m past the contact that the press aims at (only its bearing matters)
PRESS_ACCEL_S = 1.0  # sim s added to the run-up time for the base to reach PRESS_SPEED
PRESS_CLEARANCE = ROBOT_RADIUS + 0.05  # m, other objects kept this far from a press's line
BLOCKED_KINDS = ("wall", "table", "cube")


@dataclass
class Leg:
    """Drive to (x, y); mode 'route' (turn or arc), 'straight' (no turning on the spot),
    'reverse' (straight back until level with the point) or 'press' (turn on the spot to
    ``heading``, then drive at ``speed`` holding it for ``hold_s`` sim s whatever the base
    does: it ends square against an obstacle with the wheels turning)."""
    x: float
    y: float
    mode: str = "route"
    speed: float = CRUISE
    hold_s: float = 0.0
    heading: Optional[float] = None  # rad, 'press': held on this heading (None: towards the point)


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
        self._press_from: Optional[float] = None  # sim s the current press leg began driving

    @property
    def done(self) -> bool:
        return self.index >= len(self.legs)

    def command(self, x: float, y: float, yaw: float, t: Optional[float] = None) -> Tuple[float, float]:
        """(v m/s, omega rad/s) at the true pose; ``t`` (sim s) is needed by 'press' legs."""
        while not self.done:
            leg = self.legs[self.index]
            dx, dy = leg.x - x, leg.y - y
            ahead = dx * math.cos(yaw) + dy * math.sin(yaw)  # m along the heading
            if leg.mode == "press":
                if t is None:
                    raise ValueError("a 'press' leg needs the sim time")
                if self._press_from is not None and t - self._press_from >= leg.hold_s:
                    self._press_from = None
                    self.index += 1
                    continue
                err = _heading_error(dx, dy, yaw) if leg.heading is None else \
                    math.atan2(math.sin(leg.heading - yaw), math.cos(leg.heading - yaw))
                if self._press_from is None and abs(err) > 0.05:
                    return 0.0, float(np.clip(2.0 * err, -MAX_OMEGA, MAX_OMEGA))  # face it first
                if self._press_from is None:
                    self._press_from = t
                return leg.speed, float(np.clip(2.0 * err, -MAX_OMEGA, MAX_OMEGA))
            if leg.mode == "reverse":
                if ahead > -0.02:  # passed it, backwards
                    self.index += 1
                    continue
                return leg.speed, 0.0  # straight back, heading held by the wheels
            dist = math.hypot(dx, dy)
            # a point right beside or behind the base cannot be reached by turning on the
            # spot (base_link circles the turning centre): count it as reached; before a
            # press (which turns on the spot first) twice as far counts, or the slowed base
            # may circle the point
            before_press = self.index + 1 < len(self.legs) and self.legs[self.index + 1].mode == "press"
            if dist > REACHED * (2.0 if before_press else 1.0) and not (dist < NEAR and ahead < 0.0):
                break
            self.index += 1
        if self.done:
            return 0.0, 0.0
        err = _heading_error(dx, dy, yaw)
        omega = float(np.clip(2.0 * err, -MAX_OMEGA, MAX_OMEGA))
        if leg.mode == "route" and abs(err) > TURN_IN_PLACE:
            return 0.0, omega
        dist = math.hypot(dx, dy)
        # slow down at the end of the plan and before a press (arriving fast, the base may
        # circle the point instead of reaching it)
        stop = self.index + 1 >= len(self.legs) or self.legs[self.index + 1].mode == "press"
        speed = leg.speed if dist > 0.3 or not stop else leg.speed * max(dist / 0.3, 0.3)
        return speed, omega


def _heading_error(dx: float, dy: float, yaw: float) -> float:
    """Bearing of (dx, dy) minus ``yaw``, wrapped to [-pi, pi] (rad)."""
    bearing = math.atan2(dy, dx)
    return math.atan2(math.sin(bearing - yaw), math.cos(bearing - yaw))


def drive_duration(spec: WorldSpec, legs: Optional[List[Leg]] = None, limit: float = 90.0) -> float:
    """Sim seconds that comfortably cover the plan (travel + turns + presses), at most
    ``limit``. A press leg counts with its hold time, not its (unreachable) length."""
    legs = legs if legs is not None else plan(spec)
    route = [leg for leg in legs if leg.mode != "press"]
    held = sum(leg.hold_s + 5.0 for leg in legs if leg.mode == "press")  # + turning to face it
    return min(limit, 5.0 + plan_length((0.0, 0.0), route) / 0.22 + 3.0 * len(route) + held)


# ---------------------------------------------------------------------- blocked drives
def _clear_line(spec: WorldSpec, a, b, clearance: float, skip=None) -> bool:
    """True when no cube (but ``skip``) and no part of the table comes within
    ``clearance`` (m) of the segment a -> b."""
    pts = np.linspace(a, b, max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) / 0.05) + 2))
    rects = [(c.pose, (c.size / 2, c.size / 2)) for c in spec.cubes if c is not skip]
    rects.append((spec.table, (TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2)))
    for pose, (hx, hy) in rects:
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        ddx, ddy = pts[:, 0] - pose.x, pts[:, 1] - pose.y
        lx = np.abs(c * ddx + s * ddy) - hx
        ly = np.abs(-s * ddx + c * ddy) - hy
        if np.min(np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))) < clearance:
            return False
    return True


def _press_legs(spec: WorldSpec, start, normal, contact_travel: float, after: Optional[WorldSpec] = None
                ) -> Optional[List[Leg]]:
    """Route to ``start``, press along the unit vector ``normal`` (the base's front first
    touches something after ``contact_travel`` m), reverse to ``start``, route back to the
    spawn (on ``after``, the world as the press leaves it). None when a route is missing."""
    start = np.asarray(start, dtype=float)
    if np.any(np.abs(start) > ROOM_HALF - PRESS_CLEARANCE):
        return None
    route = find_route(spec, goal=Pose2D(float(start[0]), float(start[1]), 0.0))
    if route is None:
        return None
    aim = start + normal * (contact_travel + PRESS_BEYOND)
    hold = contact_travel / PRESS_SPEED + PRESS_ACCEL_S + PRESS_STALL_S
    legs = [Leg(x, y) for x, y in simplify(route, spec)]
    legs += [Leg(*aim, mode="press", speed=PRESS_SPEED, hold_s=hold,
                 heading=math.atan2(normal[1], normal[0])),
             Leg(*start, mode="reverse", speed=REVERSE_SPEED)]
    home = find_route(after or spec, start=tuple(start), goal=Pose2D(0.0, 0.0, 0.0))
    if home is not None:
        legs += [Leg(x, y) for x, y in simplify(home, after or spec)]
    return legs


def blocked_plan(spec: WorldSpec, kind: str) -> List[Leg]:
    """A drive that holds the base against an obstacle for PRESS_STALL_S with the wheels
    turning at PRESS_SPEED, then backs off and drives back to the spawn:

    - ``wall``: square to a wall, at the first of a few spots along each wall with a clear
      run-up;
    - ``table``: from the staging pose straight into the table's long edge (the base
      passes under the top until its upper body meets the edge);
    - ``cube``: a cube pushed into the wall nearest it until it is pinned there: a free
      10 kg cube (friction 0.5, 49 N) never stalls the base (hundreds of N of traction),
      a pinned one does.
    """
    if kind == "wall":
        for offset in (0.0, 1.0, -1.0, 2.0, -2.0, 3.0, -3.0):
            for normal in ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)):
                n = np.array(normal)
                along = np.array([-n[1], n[0]]) * offset
                contact = n * (ROOM_HALF - ROBOT_HALF_LENGTH) + along  # base_link at the touch
                start = contact - n * PRESS_RUN_UP
                if not _clear_line(spec, start, contact, PRESS_CLEARANCE):
                    continue
                legs = _press_legs(spec, start, n, PRESS_RUN_UP)
                if legs is not None:
                    return legs
    elif kind == "table":
        stage = staging_pose(spec.table, spec.target_offset)
        n = np.array([math.cos(stage.yaw), math.sin(stage.yaw)])
        edge = ROBOT_RADIUS + 0.05 + 0.05  # staging_pose's distance, base_link to the edge
        legs = _press_legs(spec, (stage.x, stage.y), n, edge - ROBOT_HALF_LENGTH)
        if legs is not None:
            return legs
    elif kind == "cube":
        def wall_gap(cube):
            return ROOM_HALF - max(abs(cube.pose.x), abs(cube.pose.y))
        for cube in sorted(spec.cubes, key=wall_gap):
            c = np.array([cube.pose.x, cube.pose.y])
            axis = int(np.argmax(np.abs(c)))
            n = np.zeros(2)
            n[axis] = math.copysign(1.0, c[axis])
            rest = c.copy()  # the cube pinned: its face (yaw not counted) on the wall
            rest[axis] = n[axis] * (ROOM_HALF - CUBE_SIZE / 2)
            contact = CUBE_SIZE / 2 + ROBOT_HALF_LENGTH
            start = c - n * (contact + PRESS_RUN_UP)
            if not _clear_line(spec, start, rest, PRESS_CLEARANCE, skip=cube):
                continue
            pinned = dataclasses.replace(cube, pose=dataclasses.replace(
                cube.pose, x=float(rest[0]), y=float(rest[1])))
            after = dataclasses.replace(spec, cubes=[pinned if k is cube else k for k in spec.cubes])
            travel = PRESS_RUN_UP + float(np.linalg.norm(rest - c))
            legs = _press_legs(spec, start, n, travel, after)
            if legs is not None:
                return legs
    else:
        raise ValueError(f"unknown blocked drive {kind!r}; one of {BLOCKED_KINDS}")
    raise RuntimeError(f"seed {spec.seed}: no clear {kind} press found")
