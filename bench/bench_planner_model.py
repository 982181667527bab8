"""The planner's navigator driving an ideal skid-steer model to the approach pose of the
navigation benchmark's worlds: no ROS, no physics, about 2 s a world.

The :class:`planner.core.navigator.Navigator` (the node's core: plan, follow, replan)
gets the exact pose of a base that turns about a point ``icr_offset`` ahead of base_link
(``follower.predict_pose``: the turning point moves like a unicycle) at 20 Hz, as the
filter publishes it, and its command acts one control period late, as in the lockstep
graph. It is what the
graph benchmark (``scripts/bench.sh navigation``) measures without the simulator, the
filter and DDS: the path ratio here came out within 0.01 of the graph's on the same 30
worlds. Use it to try planner parameters in a minute; the graph benchmark is the judge.

Per world: reached (the navigator's own tolerance), time to goal (s after the goal),
base_link's driven length over the shortest drive of the footprint on the true map (the
graph benchmark's reference: ``navgrasp_eval.shortest_drive``, a state-lattice search,
cached in ``results/shortest_drives.json``), the planned path and the part of the length
driven while turning on the spot (|v| < 0.03 m/s) over the same, the driven length over
the shortest route of the inscribed disc (a lower bound of any drive, so that ratio is an
upper bound), and the largest distance of base_link from the path it was following while
cruising (> 0.2 m/s, after the first metre).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import sys
from typing import Dict, List, Optional

import benchlib
import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.world_gen import generate_world
from navgrasp_eval.nav_geometry import INSCRIBED_RADIUS, world_shortest_length
from planner.core.config import PlannerConfig
from planner.core.follower import predict_pose
from planner.core.navigator import NavigatorConfig, Navigator, NavState

RESULTS_NAME = "planner_model"
NS = 1_000_000_000
POSE_PERIOD_S = 0.05  # the filter's rate
GOAL_AT_S = 1.0
TIME_LIMIT_S = 60.0  # after the goal, as in the graph benchmark
RATIO_TARGET = 1.15  # issue 13, median (judged in the graph)
TURNING_SPEED = 0.03  # m/s, slower than this the base counts as turning on the spot
CRUISE_SPEED = 0.2  # m/s, the cross-track error is taken above this speed ...
CRUISE_AFTER_M = 1.0  # ... after this much driving (the start's turn on the spot moves base_link off)


def distance_to_path(poses: np.ndarray, x: float, y: float) -> float:
    """Distance (m) from (x, y) to the polyline of path poses (N, 3)."""
    a, b = poses[:-1, :2], poses[1:, :2]
    if len(a) == 0:
        return float(math.hypot(poses[0, 0] - x, poses[0, 1] - y))
    q = np.array([x, y])
    ab = b - a
    u = np.clip(((q - a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-12), 0.0, 1.0)
    return float(np.sqrt((((a + u[:, None] * ab) - q) ** 2).sum(axis=1)).min())


def drive(seed: int, cfg: PlannerConfig, nav_cfg: NavigatorConfig) -> Dict[str, object]:
    """One world from the spawn to its true approach pose."""
    spec = generate_world(seed)
    world = spec.semantic_map()
    nav = Navigator(cfg, nav_cfg)
    nav.set_map(world)
    period = cfg.follower.control_period
    icr = cfg.follower.icr_offset
    pose = Pose2D(0.0, 0.0, 0.0)
    goal_ns = int(round(GOAL_AT_S * NS))
    nav.set_goal(spec.approach, goal_ns, goal_ns, pose)
    planned = nav.path.length if nav.path is not None else math.nan
    acting = (0.0, 0.0)  # the command sent one period ago acts now
    seen, seen_ns = pose, goal_ns
    length = turning = deviation = 0.0
    steps = int(round(TIME_LIMIT_S / period))
    pose_ns = int(round(POSE_PERIOD_S * NS))
    next_pose_ns = goal_ns
    t_ns = goal_ns
    for k in range(steps):
        t_ns = goal_ns + int(round(k * period * NS))
        if t_ns >= next_pose_ns:
            seen, seen_ns = pose, t_ns
            next_pose_ns += pose_ns
        command = nav.step(t_ns, seen, seen_ns)
        v, w = acting
        acting = command
        nxt = predict_pose(pose, v, w, period, icr)
        step = math.hypot(nxt.x - pose.x, nxt.y - pose.y)
        length += step
        if abs(v) < TURNING_SPEED:
            turning += step
        pose = nxt
        if nav.path is not None and v > CRUISE_SPEED and length > CRUISE_AFTER_M:
            deviation = max(deviation, distance_to_path(np.asarray(nav.path.poses), pose.x, pose.y))
        if nav.status.state is not NavState.ACTIVE:
            break
    a = spec.approach
    shortest = benchlib.shortest_drive_length(world, (0.0, 0.0, 0.0), (a.x, a.y, a.yaw))
    disc = world_shortest_length(world, (0.0, 0.0), (a.x, a.y), INSCRIBED_RADIUS)
    status = nav.status
    return {"seed": seed, "state": status.state.value, "reason": status.reason,
            "reached": status.state is NavState.SUCCEEDED, "time_s": (t_ns - goal_ns) / NS,
            "length": length, "shortest": shortest, "ratio": length / shortest,
            "planned_ratio": planned / shortest, "turning_share": turning / shortest,
            "disc": disc, "ratio_disc": length / disc,
            "cross_track_max": deviation, "replans": status.replans, "retries": status.retries,
            "final_error": math.hypot(pose.x - spec.approach.x, pose.y - spec.approach.y)}


def parse_args(argv: Optional[List[str]] = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(100, 130)))
    ap.add_argument("--cost-weight", type=float, help="search.cost_weight (default: the planner's)")
    ap.add_argument("--align-distance", type=float, help="approach.align_distance, m (default: the planner's)")
    ap.add_argument("--replan-min-gain", type=float, default=NavigatorConfig().replan_min_gain)
    return ap.parse_args(argv)


def configured(opts: argparse.Namespace) -> PlannerConfig:
    cfg = PlannerConfig()
    search = cfg.search
    if opts.cost_weight is not None:
        search = dataclasses.replace(search, cost_weight=opts.cost_weight)
    if opts.align_distance is not None:
        search = dataclasses.replace(search, approach=dataclasses.replace(search.approach,
                                                                          align_distance=opts.align_distance))
    return dataclasses.replace(cfg, search=search)


def main(argv: Optional[List[str]] = None) -> int:
    opts = parse_args(argv)
    cfg = configured(opts)
    nav_cfg = NavigatorConfig(replan_min_gain=opts.replan_min_gain)
    print(f"planner on the kinematic model: {len(opts.seeds)} worlds ({opts.seeds[0]}-{opts.seeds[-1]}), "
          f"cost_weight {cfg.search.cost_weight}, align_distance {cfg.search.approach.align_distance} m, "
          f"replan_min_gain {nav_cfg.replan_min_gain}; {benchlib.machine_line()}", flush=True)
    rows = []
    for k, seed in enumerate(opts.seeds):
        r = drive(seed, cfg, nav_cfg)
        rows.append(r)
        benchlib.progress(k + 1, len(opts.seeds), f"seed {seed}: {r['state']} {r['reason']} in {r['time_s']:.1f} s, "
                          f"ratio {r['ratio']:.3f} (planned {r['planned_ratio']:.3f}, turning on the spot "
                          f"{r['turning_share']:.3f}), cross-track {100 * r['cross_track_max']:.1f} cm")
    reached = [r for r in rows if r["reached"]]
    ratio = statistics.median(r["ratio"] for r in rows)
    figs = [benchlib.Figure("reached", len(reached), "", f"{len(rows)}/{len(rows)}", len(reached) == len(rows),
                            text=f"{len(reached)}/{len(rows)}"),
            benchlib.Figure("path length / shortest drive, median", ratio, "", f"<= {RATIO_TARGET}",
                            ratio <= RATIO_TARGET, decimals=3),
            benchlib.Figure("planned path / shortest drive, median", statistics.median(r["planned_ratio"] for r in rows),
                            "", decimals=3),
            benchlib.Figure("path length / the inscribed disc's shortest route (a lower bound), median",
                            statistics.median(r["ratio_disc"] for r in rows), "", decimals=3),
            benchlib.Figure("driven turning on the spot / shortest drive, median",
                            statistics.median(r["turning_share"] for r in rows), "", decimals=3),
            benchlib.Figure("cross-track error cruising, median of the worlds' largest",
                            100 * statistics.median(r["cross_track_max"] for r in rows), "cm", decimals=1),
            benchlib.Figure("time to goal, median (reached)",
                            statistics.median(r["time_s"] for r in reached) if reached else math.nan, "s",
                            decimals=1)]
    return benchlib.finish(RESULTS_NAME, opts, figs, worlds=rows)


if __name__ == "__main__":
    sys.exit(main())
