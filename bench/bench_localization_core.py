#!/usr/bin/env python3
"""Speed benchmark of the localization core (no ROS): one particle-filter step.

For a few generated worlds (``navgrasp_common.core.world_gen.generate_world``) it takes poses
along the robot's route from the spawn to the table (the world's own solvability route),
spreads a cloud around each like a tracking filter (std 3 cm in x and y, 1 deg in yaw),
simulates the scan there (exact ranges + 0.02 m noise) and times one full step:

    predict   sampled odometry motion of every particle
    update    expected ranges + beam model + weights (never resamples on its own here)
    resample  low-variance resampling, forced every step (the worst case)
    total     predict + update + resample

It also times the two parts of ``update`` separately on the same clouds (``cast``:
expected_ranges with culling; ``likelihood``: the beam model) and, every
``--brute-every`` step, the cast without culling for comparison.

Prints median and p90 per stage, compares the median total with the target, writes
results/localization_core.json and exits 1 when the target is missed.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Dict, List

import benchlib
import numpy as np
from localization.core.localizer import LocalizerConfig
from localization.core.motion import twist_delta
from localization.core.particle_filter import ParticleFilter
from localization.core.world_map import WorldMap, expected_ranges
from localization.parameters import PARAMS
from navgrasp_common.core import world_gen

RESULTS_NAME = "localization_core"
RESULTS_PATH = benchlib.RESULTS_DIR / f"{RESULTS_NAME}.json"
TARGET_TOTAL_MS = 2.0  # median full step, 500 particles, 36 beams, 5 cubes + 4 legs
DEFAULT_PARTICLES = 500
DEFAULT_UPDATES = 600
DEFAULT_SEEDS = (0, 1, 2)
DEFAULT_BRUTE_EVERY = 10  # time the un-culled cast every this many steps
WARMUP_STEPS = 20  # untimed steps first (allocations, caches)
BEAMS = 36
RANGE_MAX = 5.0  # m
RANGE_MIN = 0.12  # m
LIDAR_NOISE = 0.02  # m
CLOUD_STD = (0.03, 0.03, math.radians(1.0))  # m, m, rad: a tracking filter's spread
SCAN_DT = 0.05  # s, 20 Hz scans
SPEED = 0.3  # m/s, odometry motion per step
TURN_RATE = 0.2  # rad/s
NS_PER_MS = 1e6
P90 = 90.0  # percentile
RNG_SEED = 12345  # the scans' noise


def route_poses(spec: world_gen.WorldSpec, count: int) -> np.ndarray:
    """``count`` poses (x, y, yaw) evenly along the spawn-to-staging route, facing along it."""
    staging = world_gen.staging_pose(spec.table, spec.target_offset)
    route = world_gen.find_route(spec, goal=staging)
    if route is None or len(route) < 2:
        raise RuntimeError(f"seed {spec.seed}: no route")
    seg = np.diff(route, axis=0)
    s = np.r_[0.0, np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))]
    at = np.linspace(0.0, s[-1], count)
    x = np.interp(at, s, route[:, 0])
    y = np.interp(at, s, route[:, 1])
    i = np.clip(np.searchsorted(s, at, side="right") - 1, 0, len(seg) - 1)
    yaw = np.arctan2(seg[i, 1], seg[i, 0])
    return np.column_stack([x, y, yaw])


def percentiles(samples_ns: List[int]) -> Dict[str, float]:
    """Median and p90 (ms) and count of durations in ns."""
    a = np.asarray(samples_ns, dtype=float) / NS_PER_MS
    return {"median_ms": float(np.median(a)), "p90_ms": float(np.percentile(a, P90)),
            "n": int(a.size)}


def node_config() -> LocalizerConfig:
    """The particle filter node's default configuration (its parameter table)."""
    return PARAMS.config(PARAMS.defaults())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--particles", type=int, default=DEFAULT_PARTICLES)
    ap.add_argument("--updates", type=int, default=DEFAULT_UPDATES,
                    help="timed steps in all, split over the seeds (>= 300 recommended)")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(DEFAULT_SEEDS))
    ap.add_argument("--brute-every", type=int, default=DEFAULT_BRUTE_EVERY,
                    help="time the un-culled cast every N steps (0: never)")
    ap.add_argument("--target-ms", type=float, default=TARGET_TOTAL_MS)
    ap.add_argument("--output", type=Path, default=RESULTS_PATH)
    args = ap.parse_args(argv)
    benchlib.require_positive(ap, args, "particles", "updates")
    benchlib.require(ap, bool(args.seeds), "--seeds needs at least one seed")
    benchlib.require_at_least(ap, args, 0, "brute_every")

    rng = np.random.default_rng(RNG_SEED)
    cfg = node_config()
    model, noise = cfg.beams, cfg.motion
    beams = np.arange(BEAMS) * (2.0 * math.pi / BEAMS)
    delta = twist_delta(SPEED, TURN_RATE, SCAN_DT)
    times: Dict[str, List[int]] = {k: [] for k in
                                   ("predict", "update", "resample", "total", "cast",
                                    "likelihood", "cast_uncull")}
    boxes_per_world = []
    per_seed = [args.updates // len(args.seeds) + (i < args.updates % len(args.seeds))
                for i in range(len(args.seeds))]
    step = 0
    for seed, count in zip(args.seeds, per_seed):
        spec = world_gen.generate_world(seed)
        world = WorldMap.from_semantic_map(spec.semantic_map())
        boxes_per_world.append(len(world.boxes))
        pf = ParticleFilter(args.particles, np.random.default_rng(seed),
                            resample_ess_ratio=0.0)  # resampling is forced below
        poses = route_poses(spec, count + WARMUP_STEPS)
        for k, truth in enumerate(poses):
            pf.init_gaussian(truth, np.diag(np.square(CLOUD_STD)))
            scan = expected_ranges(world, truth, beams, RANGE_MAX).copy()
            hit = np.isfinite(scan)
            scan[hit] = np.clip(scan[hit] + rng.normal(0.0, LIDAR_NOISE, int(hit.sum())),
                                RANGE_MIN, RANGE_MAX)
            t0 = time.perf_counter_ns()
            pf.predict(delta, noise, SCAN_DT)
            t1 = time.perf_counter_ns()
            pf.update(scan, beams, world, model)
            t2 = time.perf_counter_ns()
            pf.resample()
            t3 = time.perf_counter_ns()
            expected = expected_ranges(world, pf.particles, beams, model.cast_range)
            t4 = time.perf_counter_ns()
            model.log_likelihood(expected, scan)
            t5 = time.perf_counter_ns()
            if k < WARMUP_STEPS:
                continue
            times["predict"].append(t1 - t0)
            times["update"].append(t2 - t1)
            times["resample"].append(t3 - t2)
            times["total"].append(t3 - t0)
            times["cast"].append(t4 - t3)
            times["likelihood"].append(t5 - t4)
            if args.brute_every and step % args.brute_every == 0:
                t6 = time.perf_counter_ns()
                expected_ranges(world, pf.particles, beams, model.cast_range, cull=False)
                times["cast_uncull"].append(time.perf_counter_ns() - t6)
            step += 1

    stats = {k: percentiles(v) for k, v in times.items() if v}
    median_total = stats["total"]["median_ms"]
    passed = median_total <= args.target_ms
    print(f"localization core: {args.particles} particles, {BEAMS} beams, "
          f"{step} timed steps over seeds {args.seeds} (boxes per world {boxes_per_world}); "
          f"{benchlib.machine_line()}")
    for name, st in stats.items():
        print(f"  {name:<12} median {st['median_ms']:7.3f} ms   p90 {st['p90_ms']:7.3f} ms")
    print(f"  median full step {median_total:.3f} ms vs target {args.target_ms:.1f} ms: "
          f"{benchlib.verdict(passed)}")
    result = {
        "benchmark": "localization_core",
        "particles": args.particles, "beams": BEAMS, "updates": step, "seeds": args.seeds,
        "boxes_per_world": boxes_per_world, "cloud_std": list(CLOUD_STD),
        "resample": "forced every step",
        "stages": stats, "target_total_ms": args.target_ms,
        "median_total_ms": median_total, "passed": passed,
        "machine": benchlib.machine(),
        "timestamp": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    path = benchlib.write_results(RESULTS_NAME, result, args.output)
    print(f"  wrote {benchlib.shown_path(path)}")
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
