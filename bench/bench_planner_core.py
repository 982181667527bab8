#!/usr/bin/env python3
"""Benchmark of the planner core: time of a full-room replan over seeded worlds, no ROS.

For each world (``generate_world(seed)``, seeds 100-129 by default, as the navigation
benchmark) the costmap is built from its semantic map and plans are made from the spawn
(0, 0, 0) to the world's grasp approach pose and to every other approach pose beside the
table's long edges that fits (base centre 0.33 m from the edge, facing it, at 0 and
+-0.5 m along it). Each plan is timed in two ways:

- *replan after a costmap change* (the target): a scan changed a cell first, so the
  distance transform, the cost, the search grid are recomputed inside the timed call
  (the node's usual replan: the live layer changes with most scans);
- *plan on a current costmap*: the same call again with nothing changed.

Wall and CPU time (``time.process_time``), the median of ``--repeats`` calls per plan.
``--lengths`` also compares the free route (spawn -> staging point) with the true
shortest route of a disc (navgrasp_eval.nav_geometry: a visibility graph over the
obstacles grown by the radius) for r = the lethal and the circumscribed radius.
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from typing import Dict, List, Optional

import benchlib
import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import SemanticMap
from navgrasp_eval.nav_geometry import shortest_length, world_rects
from planner.core.costmap import Costmap
from planner.core.global_planner import PlanFailure, SearchConfig, plan_path
from navgrasp_common.core.world_gen import generate_world

RESULTS_NAME = "planner_core"
EDGE_DISTANCE = 0.33  # m, base centre to the table edge at a grasp approach (front 8 cm off)
ALONG = (-0.5, 0.0, 0.5)  # m, approach positions along the long edge from its middle
SPAWN = Pose2D(0.0, 0.0, 0.0)
TARGET_MEDIAN_MS = 50.0  # wall ms, replan after a costmap change (issue 13)


def approach_goals(m: SemanticMap) -> List[Pose2D]:
    """Approach poses beside both long edges of the table, facing it."""
    t = m.table
    out = []
    for side in (1.0, -1.0):
        for dx in ALONG:
            x, y = t.pose.apply(dx, side * (t.size[1] / 2 + EDGE_DISTANCE))
            out.append(Pose2D(x, y, math.atan2(math.sin(t.pose.yaw - side * math.pi / 2),
                                               math.cos(t.pose.yaw - side * math.pi / 2))))
    return out


def time_world(seed: int, repeats: int, cfg: SearchConfig, lengths: bool) -> Dict[str, object]:
    """Every plan of world ``seed``: timings (ms), expansions, clearance, length ratios."""
    spec = generate_world(seed)
    m = spec.semantic_map()
    t0 = time.perf_counter()
    cm = Costmap(m)
    cm.cost()
    out: Dict[str, object] = {"seed": seed, "build_ms": 1e3 * (time.perf_counter() - t0), "plans": []}
    for goal in [spec.approach, *approach_goals(m)]:
        first = plan_path(cm, SPAWN, goal, cfg)
        if first.failure is PlanFailure.GOAL_IN_OBSTACLE:
            continue  # a cube or a wall next to this spot of the edge
        wall, again, cpu, cpu_again = [], [], [], []
        res = first
        for k in range(repeats):
            cm.mark_blocked(np.array([[4.9 - 0.05 * k, 4.9]]))  # a scan changed a cell: grids stale
            t0, c0 = time.perf_counter(), time.process_time()
            plan_path(cm, SPAWN, goal, cfg)
            t1, c1 = time.perf_counter(), time.process_time()
            res = plan_path(cm, SPAWN, goal, cfg)  # again, nothing changed
            t2, c2 = time.perf_counter(), time.process_time()
            wall.append(1e3 * (t1 - t0))
            again.append(1e3 * (t2 - t1))
            cpu.append(1e3 * (c1 - c0))
            cpu_again.append(1e3 * (c2 - c1))
            cm.clear_blocked()
        plan = {"goal": [goal.x, goal.y, goal.yaw], "true_approach": goal is spec.approach, "ok": res.ok,
                "replan_ms": statistics.median(wall), "replan_cpu_ms": statistics.median(cpu),
                "plan_ms": statistics.median(again), "plan_cpu_ms": statistics.median(cpu_again),
                "failure": None if res.ok else res.failure.value}
        if res.ok:
            path = res.path
            k = path.approach_from if path.approach_from is not None else len(path) - 1
            free = path.poses[:k + 1, :2]
            plan["expansions"] = res.expansions
            plan["clearance"] = float(min(cm.distance_at(x, y) for x, y in free))
            if lengths:
                ours = float(np.hypot(*np.diff(free, axis=0).T).sum())
                fp = cm.cfg.footprint
                for label, r in (("lethal", cm.cfg.lethal_radius), ("circumscribed", fp.circumscribed_radius)):
                    best = shortest_length(world_rects(m), (SPAWN.x, SPAWN.y), tuple(free[-1]), r, m.room.walls)
                    if math.isfinite(best) and best > 0:
                        plan[f"ratio_{label}"] = ours / best
        out["plans"].append(plan)
    return out


def stats(xs) -> str:
    return (f"median {statistics.median(xs):.1f} p95 {benchlib.percentile(xs, 95):.1f} max {max(xs):.1f}"
            if xs else "none")


def parse_args(argv: Optional[List[str]] = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(100, 130)))
    ap.add_argument("--repeats", type=int, default=3, help="timed calls per plan (the median is kept)")
    ap.add_argument("--lengths", action="store_true", help="compare with the true shortest routes")
    ap.add_argument("--cost-weight", type=float, default=SearchConfig().cost_weight)
    args = ap.parse_args(argv)
    benchlib.require_at_least(ap, args, 1, "repeats")
    return args


def main(argv: Optional[List[str]] = None) -> int:
    opts = parse_args(argv)
    cfg = SearchConfig(cost_weight=opts.cost_weight)
    print(f"planner core benchmark: seeds {opts.seeds[0]}-{opts.seeds[-1]} ({len(opts.seeds)} worlds), "
          f"{opts.repeats} repeats, cost_weight {cfg.cost_weight}; {benchlib.machine_line()}", flush=True)
    worlds = []
    for k, seed in enumerate(opts.seeds):
        w = time_world(seed, opts.repeats, cfg, opts.lengths)
        worlds.append(w)
        true = next((p for p in w["plans"] if p["true_approach"]), None)
        benchlib.progress(k + 1, len(opts.seeds), f"seed {seed}: {len(w['plans'])} plans, true approach "
                          + (f"replan {true['replan_ms']:.1f} ms" if true else "refused"))
    plans = [p for w in worlds for p in w["plans"]]
    ok = [p for p in plans if p["ok"]]
    replan = [p["replan_ms"] for p in plans]
    true = [p["replan_ms"] for p in plans if p["true_approach"]]
    print(f"\n{len(plans)} plans spawn -> approach ({len(true)} to the worlds' true approach poses), "
          f"{len(plans) - len(ok)} unreachable")
    print(f"costmap build + inflation (ms wall): {stats([w['build_ms'] for w in worlds])}")
    print(f"replan after a costmap change (ms wall): {stats(replan)}; CPU: "
          f"{stats([p['replan_cpu_ms'] for p in plans])}")
    print(f"  to the true approach poses only (ms wall): {stats(true)}")
    print(f"plan on a current costmap (ms wall): {stats([p['plan_ms'] for p in plans])}; CPU: "
          f"{stats([p['plan_cpu_ms'] for p in plans])}")
    print(f"A* expansions: {stats([p['expansions'] for p in ok])}")
    print(f"least clearance of the free route (m): median {statistics.median(p['clearance'] for p in ok):.3f} "
          f"min {min(p['clearance'] for p in ok):.3f}")
    for label in ("lethal", "circumscribed"):
        xs = [p[f"ratio_{label}"] for p in ok if f"ratio_{label}" in p]
        if xs:
            print(f"free route length / shortest for a disc of the {label} radius: median "
                  f"{statistics.median(xs):.3f} p95 {benchlib.percentile(xs, 95):.3f} max {max(xs):.3f} (n {len(xs)})")
    figs = [benchlib.Figure("full-room replan after a costmap change, median (wall)", statistics.median(replan),
                            "ms", f"<= {TARGET_MEDIAN_MS:g}", statistics.median(replan) <= TARGET_MEDIAN_MS, decimals=1),
            benchlib.Figure("same, p95 (wall)", benchlib.percentile(replan, 95), "ms", decimals=1),
            benchlib.Figure("same, median CPU", statistics.median(p["replan_cpu_ms"] for p in plans), "ms",
                            decimals=1),
            benchlib.Figure("plans that found a path", len(ok), "", text=f"{len(ok)}/{len(plans)}")]
    return benchlib.finish(RESULTS_NAME, opts, figs, worlds=worlds)


if __name__ == "__main__":
    sys.exit(main())
