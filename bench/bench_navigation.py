#!/usr/bin/env python3
"""Benchmark of navigation: planner_node against the seed report's method, in lockstep.

For each seeded world (seeds 100-129 by default) the bridge, the particle filter and
planner_node run as processes in lockstep (arm lift raised to 0.45 m so the stowed
forearm clears the table edge; camera at 1 Hz, nothing here uses it), and this script,
a lockstep participant, sends one goal at 1 sim-s: the world's grasp approach pose
(``generate_world(seed).approach``; the benchmark may use the world generator, the
planner sees only the filter's poses and the semantic map). The run ends 1 sim-s after
the planner reports succeeded or failed, or 60 sim-s after the goal.

The same world is then driven with the seed report's method (navgrasp_eval.seed_navigation:
a straight line, one bypass waypoint, its radii and P gains, a final turn on the spot;
the last waypoint counts as reached within 1.5 cm, the planner's own tolerance): this
script is the controller then, steering on the filter's /localization/pose (read 20 ms
late, as the planner does), never on ground truth.

Per world and in total, for both: reached (done within 3 cm and 2 degrees of the goal
by ground truth, within 60 sim-s), time to goal, final position and heading error
(ground truth 1 sim-s after done), the driven path length (ground truth, goal to done)
over the shortest collision-free drive on the true map, least clearance of the footprint
(0.5 x 0.5 m rectangle, wheels included) to the walls, the table top and the cubes at
their true poses (/viz/scene) along the driven trajectory, how far any cube was pushed,
and contact (footprint within 2 mm) with the table or the walls. The shortest drive is
``navgrasp_eval.shortest_drive``'s: a search over a state lattice of the skid-steer base
(straight drives along 32 headings between the points of a 2.5 cm grid, turns on the
spot about the turning point), the footprint (rectangle and wheel discs) clear at every
state, from the true start to the goal; base_link's length, as the driven length is.
Beside it, the ratio to the shortest route of a disc of the footprint's inscribed radius
(0.25 m; ``navgrasp_eval.nav_geometry``: a visibility graph over the table and the cubes
grown by it): a lower bound of any drive, so that ratio is an upper bound of the true one.

Then one extra world, two cubes in a row across the direct route (``world_edits``: one on
the direct route's midpoint, one behind it where the seed's single bypass leads), driven
both ways; then the planner's CPU in a realtime run (bridge at 1x, filter and planner
outside lockstep), from /proc, over the windows without a replan. ``--plot`` writes a
top-down plot (map, inflated costmap, planned path, driven trajectories of both
methods) of the first world and the extra world to ros_ws/src/planner/doc/navigation.png.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import statistics
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import benchlib
import numpy as np
from benchlib import cpu_seconds
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from nav_msgs.msg import Path as PathMsg
from navgrasp_common.core.pose import Pose2D, quaternion_of_yaw, wrap_angle, yaw_of_quaternion
from navgrasp_common.core.semantic_map import parse_semantic_map
from navgrasp_common.launch import NodeProcess
from navgrasp_common.stamps import NS_PER_S, ns_of, time_of
from navgrasp_eval import seed_navigation as seed_nav
from navgrasp_eval.harness import RELIABLE, bridge, ros_node, run_lockstep, use_own_domain
from navgrasp_eval.nav_geometry import (HALF_LENGTH, HALF_WIDTH, INSCRIBED_RADIUS, cube_rects, footprint_gaps,
                                        polyline_length, world_shortest_length)
from planner.core.costmap import Costmap
from planner.core.global_planner import plan_path
from planner.parameters import PARAMS as PLANNER_PARAMS
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sim_bridge.core.world_edits import apply_edits, parse_world_edits
from navgrasp_common.core.world_gen import WorldSpec, generate_world
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

RESULTS_NAME = "bench_navigation"
PLOT_PATH = benchlib.ROOT / "ros_ws" / "src" / "planner" / "doc" / "navigation.png"
DRIVER = "bench_driver"  # this script's lockstep participant name
METHODS = ("ours", "seed")
GOAL_AT_NS = 1_000_000_000  # the goal is sent at this instant
REACH_WITHIN_S = 60.0  # sim s after the goal
HOLD_S = 1.0  # sim s recorded after done (the settled pose)
XY_TOL = 0.03  # m
YAW_TOL = math.radians(2.0)
SEED_GOAL_RADIUS = 0.015  # m, the seed's last waypoint counts as reached within this
CONTACT_GAP = 0.002  # m, footprint this close to the table or a wall counts as contact
PUSH_LIMIT = 0.01  # m
TARGETS = {"reached": 30, "final_xy_p95": 0.03, "final_yaw_p95_deg": 2.0, "ratio_median": 1.15,
           "time_median_s": 20.0}
CPU_TARGET = 0.10  # of one core, realtime, between replans
ARM_RAISED = [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]  # lift up: the stowed forearm clears the table edge
CAMERA_RATE_HZ = 1.0  # nobody reads the camera here
GT_RATE_HZ = 50.0
SCENE_RATE_HZ = 10.0
POSE_DELAY_NS = int(round(PLANNER_PARAMS.defaults()["pose_delay_s"] * NS_PER_S))  # the planner's
LOCKSTEP_TIMEOUT_S = 30.0  # wall s the bridge waits for a participant's ack
RUN_TIMEOUT_S = 400.0  # wall s for one drive
STOP_TIMEOUT_S = 20.0
LOG_TAIL = 3000
TWO_CUBE_SEEDS = range(300, 340)  # the extra world: the first of these the design fits
TWO_CUBE_FRACTIONS = (0.7, 0.6, 0.5, 0.4)  # where the second cube goes along the seed's second leg
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


# ---------------------------------------------------------------------- messages
def goal_msg(stamp_ns: int, goal: Pose2D) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), "map"
    msg.pose.position.x, msg.pose.position.y = float(goal.x), float(goal.y)
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = quaternion_of_yaw(goal.yaw)
    return msg


def _yaw(q) -> float:
    return yaw_of_quaternion(q.x, q.y, q.z, q.w)


def _remove(*paths: str) -> None:
    for path in paths:
        if path and os.path.exists(path):
            os.remove(path)


class Record:
    """What one drive leaves: ground truth, cube poses, statuses, paths, the costmap."""

    def __init__(self, node, n_cubes: int):
        self.truth: List[Tuple[int, float, float, float]] = []
        self.cubes: List[Tuple[int, np.ndarray]] = []  # (stamp, (n, 3) x y yaw)
        self.paths: List[Tuple[int, np.ndarray]] = []
        self.statuses: List[dict] = []
        self.costmap: Optional[OccupancyGrid] = None
        self.n_cubes = n_cubes
        self.subs = [
            node.create_subscription(Odometry, "/ground_truth/odom", self._on_truth, RELIABLE),
            node.create_subscription(MarkerArray, "/viz/scene", self._on_scene, RELIABLE)]

    def listen_to_planner(self, node) -> None:
        self.subs.append(node.create_subscription(String, "/navigate/status", self._on_status, RELIABLE))
        node.create_subscription(PathMsg, "/planner/path", self._on_path, RELIABLE)
        node.create_subscription(OccupancyGrid, "/planner/costmap", self._on_costmap, LATCHED_QOS)

    def _on_truth(self, m: Odometry) -> None:
        p = m.pose.pose
        self.truth.append((ns_of(m.header.stamp), p.position.x, p.position.y, _yaw(p.orientation)))

    def _on_scene(self, m: MarkerArray) -> None:
        cubes = sorted((mk.id, mk.pose.position.x, mk.pose.position.y, _yaw(mk.pose.orientation))
                       for mk in m.markers if mk.ns == "cubes")
        if len(cubes) == self.n_cubes and m.markers:
            self.cubes.append((ns_of(m.markers[0].header.stamp), np.array([c[1:] for c in cubes])))

    def _on_status(self, m: String) -> None:
        self.statuses.append(json.loads(m.data))

    def _on_path(self, m: PathMsg) -> None:
        self.paths.append((ns_of(m.header.stamp), np.array(
            [(p.pose.position.x, p.pose.position.y, _yaw(p.pose.orientation)) for p in m.poses])))

    def _on_costmap(self, m: OccupancyGrid) -> None:
        self.costmap = m


class SeedController:
    """The seed report's navigation as this script's controller: plans once from the first
    filter pose after the goal time, then the P controller on each instant's pose."""

    def __init__(self, goal: Pose2D, goal_radius: float = SEED_GOAL_RADIUS):
        self.goal = goal
        self.goal_radius = goal_radius
        self.map = None
        self.poses: List[Tuple[int, Pose2D]] = []
        self.waypoints: Optional[List[Pose2D]] = None
        self.index = 0
        self.done_ns: Optional[int] = None

    def on_map(self, m: String) -> None:
        self.map = parse_semantic_map(m.data)

    def on_pose(self, m: PoseWithCovarianceStamped) -> None:
        p = m.pose.pose
        self.poses.append((ns_of(m.header.stamp), Pose2D(p.position.x, p.position.y, _yaw(p.orientation))))

    def command(self, stamp_ns: int) -> Tuple[float, float]:
        """(v, omega) at instant ``stamp_ns``: the pose stamped at or before it minus the delay."""
        usable = [p for s, p in self.poses if s <= stamp_ns - POSE_DELAY_NS]
        if stamp_ns < GOAL_AT_NS or not usable or self.map is None or self.done_ns is not None:
            return 0.0, 0.0
        pose = usable[-1]
        self.poses = self.poses[len(usable) - 1:]
        if self.waypoints is None:
            self.waypoints = seed_nav.plan(self.map, pose, self.goal)
        v, w, self.index = seed_nav.command(pose, self.waypoints, self.index, self.goal_radius)
        if self.index > len(self.waypoints):
            self.done_ns = stamp_ns
        return v, w


# ---------------------------------------------------------------------- one drive
def drive(seed: int, method: str, edits: Optional[dict] = None) -> Dict[str, object]:
    """Drive world ``seed`` (with ``edits``) to its approach pose with ``method``; the
    record of the drive and how it ended."""
    spec = generate_world(seed)
    goal = spec.approach
    limit_ns = GOAL_AT_NS + int(REACH_WITHIN_S * NS_PER_S)
    hold_ns = int(HOLD_S * NS_PER_S)
    duration = (limit_ns + hold_ns) / NS_PER_S + 0.5
    params = dict(seed=seed, duration_s=duration, camera_rate_hz=CAMERA_RATE_HZ, initial_arm=ARM_RAISED,
                  ground_truth_rate_hz=GT_RATE_HZ, scene_markers_rate_hz=SCENE_RATE_HZ,
                  lockstep_timeout_s=LOCKSTEP_TIMEOUT_S)
    if edits:
        params["world_edits"] = json.dumps(edits)
    ours = method == "ours"
    if ours:
        params.update(lockstep_participants=["planner", "particle_filter", DRIVER],
                      lockstep_followers=["particle_filter", DRIVER])
    else:
        params.update(lockstep_participants=["particle_filter", DRIVER], lockstep_followers=["particle_filter"])
    procs = [NodeProcess("localization", "particle_filter_node", {"use_sim_time": True})]
    if ours:
        procs.append(NodeProcess("planner", "planner_node", {"use_sim_time": True, "goal_sources": [DRIVER]}))
    state = {"last_ns": 0, "done_ns": None, "outcome": "timeout", "sent": False}
    ctl = SeedController(goal)
    wall0 = time.perf_counter()
    try:
        with ros_node(DRIVER) as (node, executor), bridge(**params) as proc:
            rec = Record(node, len(spec.cubes))
            if ours:
                rec.listen_to_planner(node)
                goal_pub = node.create_publisher(PoseStamped, "/navigate/goal", RELIABLE)
            else:
                rec.subs.append(node.create_subscription(PoseWithCovarianceStamped, "/localization/pose",
                                                         ctl.on_pose, RELIABLE))
                node.create_subscription(String, "/semantic_map", ctl.on_map, LATCHED_QOS)
                cmd_pub = node.create_publisher(TwistStamped, "/cmd_vel", RELIABLE)

            def on_instant(stamp_ns: int) -> None:
                state["last_ns"] = stamp_ns
                if ours:
                    if not state["sent"] and stamp_ns >= GOAL_AT_NS:
                        goal_pub.publish(goal_msg(GOAL_AT_NS, goal))
                        state["sent"] = True
                    return
                v, w = ctl.command(stamp_ns)
                if ctl.done_ns is not None and state["done_ns"] is None:
                    state["done_ns"], state["outcome"] = ctl.done_ns, "done"
                msg = TwistStamped()
                msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), "base_link"
                msg.twist.linear.x, msg.twist.angular.z = float(v), float(w)
                cmd_pub.publish(msg)

            def finished() -> bool:
                if ours and state["done_ns"] is None:
                    end = next((s for s in rec.statuses if s["goal_stamp"] == GOAL_AT_NS
                                and s["state"] in ("succeeded", "failed")), None)
                    if end is not None:
                        state["done_ns"] = end["stamp"]
                        state["outcome"] = end["state"] + (f" ({end['reason']})" if end["reason"] else "")
                last = state["last_ns"]
                return (state["done_ns"] is not None and last >= state["done_ns"] + hold_ns) or \
                    last >= limit_ns + hold_ns

            upstream = None if ours else {"particle_filter": POSE_DELAY_NS}
            run_lockstep(node, executor, proc, on_instant, timeout=RUN_TIMEOUT_S, matched=rec.subs,
                         upstream=upstream, until=finished)
            executor.spin_once(timeout_sec=0.2)
        _remove(proc.log_path, proc.map_path)
    finally:
        codes = [(p.name, p.stop(STOP_TIMEOUT_S), p) for p in procs]
    for name, code, p in codes:
        if code not in (0, -signal.SIGINT):
            raise RuntimeError(f"{name} exited with {code}:\n{p.log()[-LOG_TAIL:]}")
        _remove(p.log_path)
    return {"seed": seed, "method": method, "goal": goal, "outcome": state["outcome"],
            "done_ns": state["done_ns"], "wall_s": time.perf_counter() - wall0, "record": rec,
            "waypoints": ctl.waypoints, "edits": edits}


def drive_retrying(seed: int, method: str, edits: Optional[dict] = None) -> Dict[str, object]:
    """:func:`drive`, once more when the graph fails (a participant timed out on a loaded
    machine); the lockstep drive is deterministic, so the retry measures the same drive."""
    try:
        return drive(seed, method, edits)
    except (RuntimeError, AssertionError, TimeoutError) as exc:
        print(f"  seed {seed} {method}: the run failed ({str(exc)[:2000]}); once more", flush=True)
        return drive(seed, method, edits)


# ---------------------------------------------------------------------- figures of a drive
def true_world(seed: int, edits: Optional[dict]) -> WorldSpec:
    """The world as built in physics (the edits applied)."""
    spec = generate_world(seed)
    return apply_edits(spec, parse_world_edits(json.dumps(edits)))[1] if edits else spec


def figures(run: Dict[str, object]) -> Dict[str, object]:
    """The figures of one drive (see the module docstring)."""
    rec: Record = run["record"]
    spec = true_world(run["seed"], run["edits"])
    goal: Pose2D = run["goal"]
    truth = np.array(rec.truth)
    done = run["done_ns"]
    end_ns = done if done is not None else GOAL_AT_NS + int(REACH_WITHIN_S * NS_PER_S)
    driven = truth[(truth[:, 0] >= GOAL_AT_NS) & (truth[:, 0] <= end_ns)]
    start = truth[truth[:, 0] <= GOAL_AT_NS][-1]
    final = truth[-1]
    err_xy = float(math.hypot(final[1] - goal.x, final[2] - goal.y))
    err_yaw = float(abs(wrap_angle(final[3] - goal.yaw)))
    time_s = (done - GOAL_AT_NS) / NS_PER_S if done is not None else math.nan
    ok_outcome = run["outcome"] in ("succeeded", "done")
    reached = bool(ok_outcome and time_s <= REACH_WITHIN_S and err_xy <= XY_TOL and err_yaw <= YAW_TOL)
    length = polyline_length(driven[:, 1:3])
    world = spec.semantic_map()
    shortest = benchlib.shortest_drive_length(world, start[1:4], (goal.x, goal.y, goal.yaw))
    disc = world_shortest_length(world, (start[1], start[2]), (goal.x, goal.y), INSCRIBED_RADIUS)
    # clearance along the whole record after the goal (driving and holding), cubes where they were then
    cube_t = np.array([s for s, _ in rec.cubes])
    gaps = {"wall": math.inf, "table": math.inf, "cube": math.inf}
    for t, x, y, yaw in truth[truth[:, 0] >= GOAL_AT_NS]:
        k = max(int(np.searchsorted(cube_t, t, side="right")) - 1, 0)
        g = footprint_gaps(world, x, y, yaw, [tuple(c) for c in rec.cubes[k][1]])
        for key in gaps:
            gaps[key] = min(gaps[key], g[key])
    first = rec.cubes[0][1]
    pushed = max(float(np.hypot(*(c[:, :2] - first[:, :2]).T).max()) for _, c in rec.cubes)
    planned = rec.paths[0][1] if rec.paths else None
    return {"seed": run["seed"], "method": run["method"], "outcome": run["outcome"], "reached": reached,
            "time_s": time_s, "final_xy": err_xy, "final_yaw_deg": math.degrees(err_yaw),
            "length": length, "shortest": shortest, "ratio": length / shortest if 0 < shortest < math.inf else math.nan,
            "disc": disc, "ratio_disc": length / disc if disc > 0 else math.nan,
            "planned_length": polyline_length(planned[:, :2]) if planned is not None else None,
            "clearance": min(gaps.values()), "gap_wall": gaps["wall"], "gap_table": gaps["table"],
            "gap_cube": gaps["cube"], "cube_pushed": pushed,
            "contact_table": gaps["table"] <= CONTACT_GAP, "contact_wall": gaps["wall"] <= CONTACT_GAP,
            "replans": next((s["replans"] for s in reversed(rec.statuses) if s["goal_stamp"] == GOAL_AT_NS), None),
            "wall_s": run["wall_s"]}


def line(f: Dict[str, object]) -> str:
    """One method's figures of one world, for the progress line."""
    contact = ", ".join(k[8:] for k in ("contact_table", "contact_wall") if f[k]) or "none"
    t = f"{f['time_s']:.1f} s" if math.isfinite(f["time_s"]) else "-"
    return (f"{f['method']}: {'reached' if f['reached'] else 'NOT reached'} ({f['outcome']}) in {t}, "
            f"final {100 * f['final_xy']:.2f} cm / {f['final_yaw_deg']:.2f} deg, ratio {f['ratio']:.3f} "
            f"({f['length']:.2f} / {f['shortest']:.2f} m), clearance {100 * f['clearance']:.1f} cm, "
            f"cube pushed {100 * f['cube_pushed']:.1f} cm, contact {contact} [{f['wall_s']:.0f} wall s]")


def totals(rows: Sequence[Dict[str, object]]) -> Dict[str, object]:
    """Figures over the worlds of one method."""
    reached = [r for r in rows if r["reached"]]
    times = [r["time_s"] for r in reached]
    return {"worlds": len(rows), "reached": len(reached),
            "final_xy_p95": benchlib.percentile([r["final_xy"] for r in rows], 95),
            "final_yaw_p95_deg": benchlib.percentile([r["final_yaw_deg"] for r in rows], 95),
            "final_xy_max": max(r["final_xy"] for r in rows),
            # a world without a lattice drive (none so far) has no ratio; worlds_ratio counts those with one
            "ratio_median": benchlib.percentile([r["ratio"] for r in rows if math.isfinite(r["ratio"])], 50),
            "ratio_max": max((r["ratio"] for r in rows if math.isfinite(r["ratio"])), default=math.nan),
            "worlds_ratio": sum(math.isfinite(r["ratio"]) for r in rows),
            "ratio_disc_median": benchlib.percentile([r["ratio_disc"] for r in rows], 50),
            "planned_ratio_median": benchlib.percentile(
                [r["planned_length"] / r["shortest"] for r in rows if r["planned_length"]], 50),
            "time_median_s": statistics.median(times) if times else math.nan,
            "time_max_s": max(times) if times else math.nan,
            "clearance_min": min(r["clearance"] for r in rows),
            "clearance_median": statistics.median(r["clearance"] for r in rows),
            "cube_pushed_max": max(r["cube_pushed"] for r in rows),
            "worlds_cube_pushed": sum(r["cube_pushed"] > PUSH_LIMIT for r in rows),
            "worlds_contact": sum(bool(r["contact_table"] or r["contact_wall"]) for r in rows)}


def figure_list(t: Dict[str, object]) -> List[benchlib.Figure]:
    """The targets of issue 13 as figures of one method's totals."""
    F = benchlib.Figure
    n = t["worlds"]
    return [
        F("reached (3 cm, 2 deg, <= 60 sim-s)", t["reached"], "", f"{n}/{n}", t["reached"] == n,
          text=f"{t['reached']}/{n}"),
        F("final position error p95", 100 * t["final_xy_p95"], "cm", "<= 3", t["final_xy_p95"] <= XY_TOL, decimals=2),
        F("final heading error p95", t["final_yaw_p95_deg"], "deg", "<= 2",
          t["final_yaw_p95_deg"] <= math.degrees(YAW_TOL), decimals=2),
        F(f"path length / shortest drive, median ({t['worlds_ratio']} of {n} worlds have one)", t["ratio_median"],
          "", "<= 1.15", t["ratio_median"] <= TARGETS["ratio_median"] and t["worlds_ratio"] == n),
        F("path length / shortest drive, max", t["ratio_max"], ""),
        F("planned path / shortest drive, median", t["planned_ratio_median"], ""),
        F("path length / the inscribed disc's shortest route (a lower bound), median", t["ratio_disc_median"], ""),
        F("largest cube push", 100 * t["cube_pushed_max"], "cm", "<= 1", t["cube_pushed_max"] <= PUSH_LIMIT,
          decimals=2),
        F("worlds with table or wall contact", t["worlds_contact"], "", "0", t["worlds_contact"] == 0,
          text=str(t["worlds_contact"])),
        F("least footprint clearance", 100 * t["clearance_min"], "cm", decimals=1),
        F("time to goal, median (reached)", t["time_median_s"], "sim-s", "<= 20",
          bool(t["time_median_s"] <= TARGETS["time_median_s"]), decimals=1),
    ]


# ---------------------------------------------------------------------- the extra world
def two_cube_world() -> Tuple[int, dict, str]:
    """(seed, world_edits, description) of the first world of TWO_CUBE_SEEDS where two
    cubes fit in a row across the direct route: obstacle0 on the route's midpoint (the
    one the seed's bypass goes around), obstacle1 behind it on the seed's second leg, both
    clear of the table, the walls and the other cubes, and the planner core finds a path."""
    from navgrasp_eval.nav_geometry import polygon_gap, rect_corners, table_rect
    for seed in TWO_CUBE_SEEDS:
        spec = generate_world(seed)
        g = spec.approach
        if math.hypot(g.x, g.y) < 4.0:
            continue
        mid_yaw = math.atan2(g.y, g.x)
        first = {"cubes": {"obstacle0": [g.x / 2, g.y / 2, mid_yaw]}}
        wps = seed_nav.plan(true_world(seed, first).semantic_map(), Pose2D(0.0, 0.0, 0.0), g)
        if len(wps) != 2:
            continue
        w = wps[0]
        for frac in TWO_CUBE_FRACTIONS:
            bx, by = w.x + frac * (g.x - w.x), w.y + frac * (g.y - w.y)
            edits = {"cubes": {**first["cubes"], "obstacle1": [bx, by, math.atan2(g.y - w.y, g.x - w.x)]}}
            world = true_world(seed, edits)
            again = seed_nav.plan(world.semantic_map(), Pose2D(0.0, 0.0, 0.0), g)
            if len(again) != 2 or math.hypot(again[0].x - w.x, again[0].y - w.y) > 1e-9:
                continue  # the seed would go around the other cube
            rects = [rect_corners(*r) for r in cube_rects(world.semantic_map())]
            table = rect_corners(*table_rect(world.semantic_map()))
            fits = all(polygon_gap(rects[i], table) >= 0.5 and np.abs(rects[i]).max() <= 4.5
                       and all(polygon_gap(rects[i], rects[j]) >= 0.2 for j in range(len(rects)) if j != i)
                       for i in (0, 1))
            if not fits or math.hypot(bx - g.x, by - g.y) < 1.0 or math.hypot(bx, by) < 1.0:
                continue
            if not plan_path(Costmap(world.semantic_map()), Pose2D(0.0, 0.0, 0.0), g).ok:
                continue
            text = (f"seed {seed}: obstacle0 at the direct route's midpoint ({g.x / 2:.2f}, {g.y / 2:.2f}), "
                    f"obstacle1 at ({bx:.2f}, {by:.2f}), {frac:.0%} along the seed's second leg "
                    f"(bypass waypoint ({w.x:.2f}, {w.y:.2f}))")
            return seed, edits, text
    raise RuntimeError("no world of TWO_CUBE_SEEDS fits the two-cube design")


# ---------------------------------------------------------------------- CPU in realtime
def realtime_cpu(seed: int, max_wall_s: float) -> Dict[str, float]:
    """The planner's CPU share of one core in a realtime run (bridge at 1x, filter and
    planner outside lockstep, the planner on its 100 Hz timer) while it drives world
    ``seed`` to its approach pose: sampled from /proc every 0.1 s, over the whole drive
    and over the samples without a /planner/path (a replan) in them."""
    spec = generate_world(seed)
    procs = [NodeProcess("localization", "particle_filter_node", {"use_sim_time": True, "lockstep": False}),
             NodeProcess("planner", "planner_node", {"use_sim_time": True, "lockstep": False})]
    planner = procs[1]
    samples: List[Tuple[float, float]] = []  # (wall, CPU s)
    path_wall: List[float] = []
    statuses: List[dict] = []
    clock = [0]
    poses = [0]
    try:
        with ros_node(DRIVER) as (node, executor), bridge(seed=seed, mode="realtime", camera_rate_hz=CAMERA_RATE_HZ,
                                                         initial_arm=ARM_RAISED) as proc:
            node.create_subscription(Clock, "/clock", lambda m: clock.__setitem__(0, ns_of(m.clock)), RELIABLE)
            node.create_subscription(PoseWithCovarianceStamped, "/localization/pose",
                                     lambda m: poses.__setitem__(0, poses[0] + 1), RELIABLE)
            node.create_subscription(PathMsg, "/planner/path", lambda m: path_wall.append(time.monotonic()), RELIABLE)
            node.create_subscription(String, "/navigate/status", lambda m: statuses.append(json.loads(m.data)),
                                     LATCHED_QOS)
            pub = node.create_publisher(PoseStamped, "/navigate/goal", RELIABLE)
            start = time.monotonic()
            while poses[0] < 10 or clock[0] < GOAL_AT_NS:  # the filter is running, the planner has poses
                executor.spin_once(timeout_sec=0.05)
                if time.monotonic() - start > 60.0 or not proc.alive():
                    raise RuntimeError(f"realtime run did not start:\n{proc.log()[-LOG_TAIL:]}")
            goal_ns = clock[0]
            pub.publish(goal_msg(goal_ns, spec.approach))
            t0 = time.monotonic()
            samples.append((t0, cpu_seconds(planner.pid)))
            clock0 = clock[0]
            while time.monotonic() - t0 < max_wall_s:
                end = time.monotonic() + 0.1
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=max(0.0, end - time.monotonic()))
                samples.append((time.monotonic(), cpu_seconds(planner.pid)))
                if any(s["goal_stamp"] == goal_ns and s["state"] in ("succeeded", "failed") for s in statuses):
                    break
            outcome = next((s["state"] + (f" ({s['reason']})" if s["reason"] else "")
                            for s in reversed(statuses) if s["goal_stamp"] == goal_ns), "none")
            sim_rate = (clock[0] - clock0) / NS_PER_S / (time.monotonic() - t0)
        _remove(proc.log_path, proc.map_path)
    finally:
        for p in procs:
            p.stop(STOP_TIMEOUT_S)
            _remove(p.log_path)
    s = np.array(samples)
    dt, dc = np.diff(s[:, 0]), np.diff(s[:, 1])
    quiet = np.array([not any(a < t <= b for t in path_wall) for a, b in zip(s[:-1, 0], s[1:, 0])])
    return {"seed": seed, "outcome": outcome, "wall_s": float(dt.sum()), "replans": len(path_wall),
            "sim_per_wall_s": sim_rate,
            "cpu_share": float(dc.sum() / dt.sum()),
            "cpu_share_between_replans": float(dc[quiet].sum() / dt[quiet].sum()) if quiet.any() else math.nan,
            "windows_between_replans": int(quiet.sum()), "windows": int(len(dt))}


# ---------------------------------------------------------------------- plot
def plot(panels: Sequence[Tuple[Dict[str, object], Dict[str, object]]], path: Path) -> None:
    """Top-down plots: per world (ours, seed), ours with the inflated costmap and the
    planned path, the seed's with its waypoints; ground-truth trajectories."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as Patch
    from navgrasp_eval.nav_geometry import rect_corners, table_rect
    fig, axes = plt.subplots(len(panels), 2, figsize=(11, 5.2 * len(panels)), squeeze=False)
    for row, (ours, seed) in zip(axes, panels):
        spec = true_world(ours["seed"], ours["edits"])
        world = spec.semantic_map()
        goal = ours["goal"]
        for ax, run in zip(row, (ours, seed)):
            rec: Record = run["record"]
            if run is ours and rec.costmap is not None:
                info = rec.costmap.info
                grid = np.array(rec.costmap.data, dtype=float).reshape(info.height, info.width)
                grid[grid < 0] = np.nan
                ext = (info.origin.position.x, info.origin.position.x + info.width * info.resolution,
                       info.origin.position.y, info.origin.position.y + info.height * info.resolution)
                ax.imshow(grid, origin="lower", extent=ext, cmap="Greys", vmin=0, vmax=130, alpha=0.8)
            ax.add_patch(Patch(rect_corners(*table_rect(world)), closed=True, fc="tan", ec="saddlebrown",
                               label="table"))
            for k, rect in enumerate(cube_rects(world)):
                ax.add_patch(Patch(rect_corners(*rect), closed=True, fc="none", ec="tab:blue", lw=1.5,
                                   label="cube (map)" if k == 0 else None))
            moved = [k for k, (a, b) in enumerate(zip(rec.cubes[0][1], rec.cubes[-1][1]))
                     if math.hypot(*(b[:2] - a[:2])) > PUSH_LIMIT]
            for n, k in enumerate(moved):
                x, y, yaw = rec.cubes[-1][1][k]
                ax.add_patch(Patch(rect_corners(x, y, yaw, *cube_rects(world)[k][3:]), closed=True, fc="none",
                                   ec="tab:red", ls="--", lw=1.5, label="cube at the end (pushed)" if n == 0 else None))
            truth = np.array(rec.truth)
            truth = truth[truth[:, 0] >= GOAL_AT_NS]
            if run is ours and rec.paths:
                p = rec.paths[0][1]
                ax.plot(p[:, 0], p[:, 1], "--", color="tab:green", lw=1.5, label="planned path (first)")
            if run is seed and run["waypoints"]:
                wp = np.array([[truth[0, 1], truth[0, 2]]] + [[w.x, w.y] for w in run["waypoints"]])
                ax.plot(wp[:, 0], wp[:, 1], "o--", color="tab:purple", lw=1.0, ms=4, label="seed waypoints")
            ax.plot(truth[:, 1], truth[:, 2], "-", color="tab:red" if run is seed else "k", lw=2.0,
                    label="driven (ground truth)")
            for x, y, yaw in truth[-1:, 1:4]:
                ax.add_patch(Patch(rect_corners(x, y, yaw, HALF_LENGTH, HALF_WIDTH), closed=True, fc="none",
                                   ec="0.3", lw=1.0))
            ax.plot([goal.x], [goal.y], "*", color="gold", ms=12, mec="k", label="goal")
            f = run["figures"]
            ax.set_title(f"seed {run['seed']}, {'planner_node' if run is ours else 'seed method'}: "
                         f"{'reached' if f['reached'] else 'not reached'}, ratio {f['ratio']:.2f}, "
                         f"push {100 * f['cube_pushed']:.0f} cm", fontsize=9)
            ax.set_xlim(-5, 5)
            ax.set_ylim(-5, 5)
            ax.set_aspect("equal")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=72)
    plt.close(fig)


# ---------------------------------------------------------------------- main
def print_side_by_side(ours: Sequence[benchlib.Figure], seed: Sequence[benchlib.Figure]) -> None:
    width = max(len(f.name) for f in ours)
    print(f"\n{'figure':<{width}}  {'ours':>10}  {'seed':>10}  {'unit':<5}  {'target':<8}  ours  seed")
    for a, b in zip(ours, seed):
        print(f"{a.name:<{width}}  {a.shown:>10}  {b.shown:>10}  {a.unit:<5}  {a.target:<8}  "
              f"{a.verdict:<4}  {b.verdict}")


def parse_args(argv: Optional[List[str]] = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(100, 130)))
    ap.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    ap.add_argument("--no-extra", action="store_true", help="skip the two-cube world")
    ap.add_argument("--cpu-seconds", type=float, default=40.0, help="wall s at most of the realtime CPU run "
                    "(0: skip it)")
    ap.add_argument("--plot", action="store_true", help=f"write {benchlib.shown_path(PLOT_PATH)}")
    args = ap.parse_args(argv)
    benchlib.require_at_least(ap, args, 0, "cpu_seconds")
    return args


def main(argv: Optional[List[str]] = None) -> int:
    opts = parse_args(argv)
    use_own_domain()
    print(f"navigation benchmark: seeds {' '.join(map(str, opts.seeds))} ({len(opts.seeds)} worlds), methods "
          f"{', '.join(opts.methods)}; goal at {GOAL_AT_NS / NS_PER_S:g} sim-s, reach within {REACH_WITHIN_S:g} "
          f"sim-s; camera {CAMERA_RATE_HZ:g} Hz; ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')}; "
          f"{benchlib.machine_line()}", flush=True)
    rows: Dict[str, List[dict]] = {m: [] for m in opts.methods}
    runs: Dict[Tuple[int, str], dict] = {}
    for k, seed in enumerate(opts.seeds):
        text = []
        for method in opts.methods:
            run = drive_retrying(seed, method)
            run["figures"] = figures(run)
            runs[(seed, method)] = run
            rows[method].append(run["figures"])
            text.append(line(run["figures"]))
        benchlib.progress(k + 1, len(opts.seeds), f"seed {seed}\n    " + "\n    ".join(text))
    tot = {m: totals(rows[m]) for m in opts.methods}
    figs = {m: figure_list(tot[m]) for m in opts.methods}
    print("\nper world (reached / time sim-s / final cm, deg / ratio / clearance cm / push cm / contact):")
    for i, seed in enumerate(opts.seeds):
        cells = []
        for m in opts.methods:
            f = rows[m][i]
            cells.append(f"{m} {'Y' if f['reached'] else 'N'} {f['time_s']:5.1f} {100 * f['final_xy']:6.2f} "
                         f"{f['final_yaw_deg']:5.2f} {f['ratio']:5.3f} {100 * f['clearance']:5.1f} "
                         f"{100 * f['cube_pushed']:5.1f} {'T' if f['contact_table'] else '-'}"
                         f"{'W' if f['contact_wall'] else '-'}")
        print(f"  {seed:4d}  " + "  |  ".join(cells))
    if set(opts.methods) == set(METHODS):
        print_side_by_side(figs["ours"], figs["seed"])
    for m in opts.methods:
        print(f"\n{m}:")
        benchlib.print_figures(figs[m])
    checks = {f"ours: {f.name} {f.target}": bool(f.passed) for f in figs.get("ours", []) if f.passed is not None}
    doc: Dict[str, object] = {"args": vars(opts), "machine": benchlib.machine(), "totals": tot,
                              "figures": {m: [f.as_dict() for f in figs[m]] for m in opts.methods},
                              "worlds": rows}
    extra = None
    if not opts.no_extra:
        seed, edits, text = two_cube_world()
        print(f"\ntwo cubes in a row across the direct route, {text}:")
        extra = {}
        for method in opts.methods:
            run = drive_retrying(seed, method, edits)
            run["figures"] = figures(run)
            extra[method] = run
            print(f"  {line(run['figures'])}")
        doc["two_cubes"] = {"seed": seed, "edits": edits, "design": text,
                            **{m: extra[m]["figures"] for m in extra}}
        if "ours" in extra:
            f = extra["ours"]["figures"]
            checks["two cubes: ours reached without pushing a cube or touching the table"] = bool(
                f["reached"] and f["cube_pushed"] <= PUSH_LIMIT and not f["contact_table"] and not f["contact_wall"])
        if "seed" in extra:
            f = extra["seed"]["figures"]
            print(f"  seed method {'FAILED' if not f['reached'] or f['cube_pushed'] > PUSH_LIMIT else 'did not fail'}"
                  f" here (reached {f['reached']}, cube pushed {100 * f['cube_pushed']:.1f} cm)")
    if opts.cpu_seconds > 0:
        rt = realtime_cpu(opts.seeds[0], opts.cpu_seconds)
        print(f"\nplanner CPU in realtime (bridge at 1x, filter and planner outside lockstep, seed {rt['seed']}, "
              f"goal {rt['outcome']}): {100 * rt['cpu_share']:.1f} % of a core over {rt['wall_s']:.1f} s with "
              f"{rt['replans']} paths published; between replans ({rt['windows_between_replans']} of "
              f"{rt['windows']} 0.1 s windows): {100 * rt['cpu_share_between_replans']:.1f} %; the bridge ran "
              f"{rt['sim_per_wall_s']:.2f} sim-s per wall s")
        checks[f"realtime planner CPU between replans <= {100 * CPU_TARGET:.0f} % of a core"] = \
            rt["cpu_share_between_replans"] <= CPU_TARGET
        doc["realtime_cpu"] = rt
    if opts.plot and set(opts.methods) == set(METHODS):
        panels = [(runs[(opts.seeds[0], "ours")], runs[(opts.seeds[0], "seed")])]
        if extra and set(extra) == set(METHODS):
            panels.append((extra["ours"], extra["seed"]))
        plot(panels, PLOT_PATH)
        print(f"plot: {benchlib.shown_path(PLOT_PATH)} ({PLOT_PATH.stat().st_size // 1024} kB)")
    elif opts.plot:
        print(f"no plot: --plot draws both methods side by side, and this run had only {' '.join(opts.methods)}")
    print()
    benchlib.print_checks(checks)
    doc["checks"] = checks
    path = benchlib.write_results(RESULTS_NAME, doc)
    print(f"results written to {benchlib.shown_path(path)}")
    print(benchlib.summary(checks))
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
