"""Timing and path quality of a full-room replan over generated worlds (not a test).

    python ros_ws/src/planner/test/time_planning.py [--worlds 30] [--repeats 3] [--lengths]

The worlds are the generator's semantic maps stored with the localization tests (seeds
0-39; the planner may not import the simulator). The target is not in a semantic map, so
the goals are grasp approach poses beside the table's long edges (base centre 0.33 m
from the edge, facing it, at 0 and +-0.5 m along it): every one whose footprint fits.
Each plan from the spawn (0, 0, 0) is timed in two ways:

- *replan after a costmap change*: a scan changed a cell first, so the distance
  transform, the cost, the search grid are recomputed inside the timed call (the node's
  usual replan: the live layer changes with most scans);
- *plan on a current costmap*: the same call again with nothing changed.

``--lengths`` also compares the length of the free route (spawn -> staging point) with
the true shortest route for a disc robot of radius r (a visibility graph over the
obstacles grown by r, arcs replaced by circumscribed polygons), for r = the lethal radius
and r = the circumscribed radius.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, ".."), os.path.join(HERE, "..", "..", "navgrasp_common")]

from navgrasp_common.core.pose import Pose2D  # noqa: E402
from navgrasp_common.core.semantic_map import SemanticMap, semantic_map_from_dict  # noqa: E402

from planner.core.costmap import Costmap  # noqa: E402
from planner.core.global_planner import PlanFailure, SearchConfig, plan_path  # noqa: E402

MAPS = os.path.join(HERE, "..", "..", "localization", "test", "data", "semantic_maps.json")
EDGE_DISTANCE = 0.33  # m, base centre to the table edge at a grasp approach (front 8 cm off)
ALONG = (-0.5, 0.0, 0.5)  # m, approach positions along the long edge from its middle

ARC_POINTS = 6  # polygon vertices per rounded corner of a grown rectangle
SPAWN = Pose2D(0.0, 0.0, 0.0)


def grown_polygon(cx, cy, yaw, hx, hy, r):
    """Vertices (K, 2) of a rectangle grown by r, its round corners circumscribed."""
    pts = []
    c, s = math.cos(yaw), math.sin(yaw)
    rr = r / math.cos(math.pi / 4 / ARC_POINTS)  # polygon outside the arc
    for k, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
        a0 = math.pi / 2 * k
        for j in range(ARC_POINTS + 1):
            a = a0 + math.pi / 2 * (j / ARC_POINTS)
            lx, ly = sx * hx + rr * math.cos(a), sy * hy + rr * math.sin(a)
            pts.append((cx + c * lx - s * ly, cy + s * lx + c * ly))
    return np.array(pts)


def _crosses(a, b, poly):
    """Does segment a-b enter the convex polygon's interior?"""
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward for counter-clockwise
    t_lo, t_hi = 0.0, 1.0
    d = b - a
    for p, n in zip(poly, normals):
        num = float(np.dot(p - a, n))
        den = float(np.dot(d, n))
        if abs(den) < 1e-12:  # parallel to this edge: inside it never, or all along
            if num <= 1e-9:
                return False
            continue
        t = num / den
        if den > 0:
            t_hi = min(t_hi, t)
        else:
            t_lo = max(t_lo, t)
        if t_lo > t_hi - 1e-9:
            return False
    return True


def approach_goals(m: SemanticMap):
    """Approach poses beside both long edges of the table, facing it."""
    t = m.table
    out = []
    for side in (1.0, -1.0):
        for dx in ALONG:
            x, y = t.pose.apply(dx, side * (t.size[1] / 2 + EDGE_DISTANCE))
            out.append(Pose2D(x, y, math.atan2(math.sin(t.pose.yaw - side * math.pi / 2),
                                               math.cos(t.pose.yaw - side * math.pi / 2))))
    return out


def shortest_length(m: SemanticMap, start, goal, r) -> float:
    """True shortest route length (m) of a disc of radius r from start to goal."""
    t = m.table
    rects = [(t.pose.x, t.pose.y, t.pose.yaw, t.size[0] / 2, t.size[1] / 2)]
    rects += [(o.pose.x, o.pose.y, o.pose.yaw, o.size[0] / 2, o.size[1] / 2) for o in m.obstacles]
    polys = [grown_polygon(*rect, r) for rect in rects]
    lim = 5.0 - r
    nodes = [np.array(start), np.array(goal)]
    for poly in polys:
        nodes += [p for p in poly if abs(p[0]) < lim and abs(p[1]) < lim
                  and not any(_inside(p, q) for q in polys)]
    n = len(nodes)
    dist = np.full(n, np.inf)
    dist[0] = 0.0
    done = np.zeros(n, bool)
    for _ in range(n):
        u = int(np.argmin(np.where(done, np.inf, dist)))
        if not np.isfinite(dist[u]) or u == 1:
            break
        done[u] = True
        for v in range(n):
            if done[v]:
                continue
            d = float(np.hypot(*(nodes[v] - nodes[u])))
            if dist[u] + d < dist[v] and not any(_crosses(nodes[u], nodes[v], q) for q in polys):
                dist[v] = dist[u] + d
    return float(dist[1])


def _inside(p, poly) -> bool:
    edges = np.roll(poly, -1, axis=0) - poly
    rel = p - poly
    return bool(np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] > 1e-9))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=3, help="timed calls per world (the median is kept)")
    ap.add_argument("--lengths", action="store_true", help="compare with the true shortest routes")
    ap.add_argument("--cost-weight", type=float, default=SearchConfig().cost_weight)
    ap.add_argument("--maps", default=MAPS, help="JSON {seed: semantic map document}")
    opts = ap.parse_args()
    cfg = SearchConfig(cost_weight=opts.cost_weight)
    plan_ms, replan_ms, build_ms, expansions, ratios = [], [], [], [], {}
    plan_cpu, replan_cpu = [], []
    clearances = []
    with open(opts.maps, encoding="utf-8") as fh:
        stored = json.load(fh)
    seeds = sorted(stored, key=int)[:opts.worlds]
    unreachable = 0
    for seed in seeds:
        m = semantic_map_from_dict(stored[seed])
        t0 = time.perf_counter()
        cm = Costmap(m)
        cm.cost()
        build_ms.append(1e3 * (time.perf_counter() - t0))
        for goal in approach_goals(m):
            first = plan_path(cm, SPAWN, goal, cfg)
            if first.failure is PlanFailure.GOAL_IN_OBSTACLE:
                continue  # a cube or a wall next to this spot of the edge
            runs, reruns, cpu = [], [], []
            for k in range(opts.repeats):
                cm.mark_blocked(np.array([[4.9 - 0.05 * k, 4.9]]))  # a scan changed a cell: grids stale
                t0, c0 = time.perf_counter(), time.process_time()
                plan_path(cm, SPAWN, goal, cfg)
                reruns.append(1e3 * (time.perf_counter() - t0))
                t0, c1 = time.perf_counter(), time.process_time()
                res = plan_path(cm, SPAWN, goal, cfg)  # again, nothing changed
                runs.append(1e3 * (time.perf_counter() - t0))
                cpu.append((1e3 * (time.process_time() - c1), 1e3 * (c1 - c0)))
                cm.clear_blocked()
            plan_ms.append(statistics.median(runs))
            replan_ms.append(statistics.median(reruns))
            plan_cpu.append(statistics.median(c[0] for c in cpu))
            replan_cpu.append(statistics.median(c[1] for c in cpu))
            if not res.ok:
                unreachable += 1
                continue
            expansions.append(res.expansions)
            path = res.path
            k = path.approach_from if path.approach_from is not None else len(path) - 1
            free = path.poses[:k + 1, :2]
            d = np.array([cm.distance_at(x, y) for x, y in free])
            clearances.append(float(d.min()))
            if opts.lengths:
                ours = float(np.hypot(*np.diff(free, axis=0).T).sum())
                end = tuple(free[-1])
                fp = cm.cfg.footprint
                for label, r in (("lethal", cm.cfg.lethal_radius), ("circumscribed", fp.circumscribed_radius)):
                    best = shortest_length(m, (SPAWN.x, SPAWN.y), end, r)
                    if math.isfinite(best) and best > 0:
                        ratios.setdefault(label, []).append(ours / best)

    def stats(xs):
        return f"median {statistics.median(xs):.1f} p95 {np.percentile(xs, 95):.1f} max {max(xs):.1f}"

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{len(seeds)} worlds, {len(plan_ms)} plans spawn -> approach, cost_weight {cfg.cost_weight}; "
          f"unreachable {unreachable}; load average {load:.1f} on {os.cpu_count()} cores")
    print(f"costmap build + inflation (ms wall): {stats(build_ms)}")
    print(f"replan after a costmap change (ms wall): {stats(replan_ms)}; CPU: {stats(replan_cpu)}")
    print(f"plan on a current costmap (ms wall): {stats(plan_ms)}; CPU: {stats(plan_cpu)}")
    print(f"A* expansions: median {statistics.median(expansions):.0f} max {max(expansions)}")
    print(f"least clearance of the free route (m): median {statistics.median(clearances):.3f} "
          f"min {min(clearances):.3f}")
    for label, xs in ratios.items():
        print(f"free route length / shortest for a disc of the {label} radius: median {statistics.median(xs):.3f} "
              f"p95 {np.percentile(xs, 95):.3f} max {max(xs):.3f} (n {len(xs)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
