#!/usr/bin/env python3
"""Speed benchmark of the perception core's process_frame on real rendered frames.

Renders frames with ``sim_bridge.core.sim.Simulation`` (several seeded worlds, the robot
at 0.6 to 2.5 m from the target, facing it from various bearings with the target's centre
in plain sight, plus views turned away from it and one view of a cube per world), then
times ``perception.core.pipeline.process_frame`` on each: one warm-up call, then
``--repeats`` timed calls per frame, the frame's figure being the median of its calls. Prints median and p90 over frames of the total and of each stage,
and the target error against the ground truth as a sanity check (not a target here: the
system benchmark measures accuracy). Writes results/perception_core.json.

Exit code 0 when the median total is at most the target (10 ms per 320x240 frame), 1 when
it is not, 2 when no frame could be rendered.
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from typing import Dict, List

import benchlib
import numpy as np
from benchlib import T_map_optical, percentile
from navgrasp_common.core.pose import quaternion_of_yaw
from perception.core.geometry import CameraIntrinsics
from perception.core.pipeline import process_frame
from sim_bridge.core.sim import SimConfig, Simulation, camera_intrinsics
from navgrasp_common.core.world_gen import ROOM_HALF, generate_world

RESULTS_NAME = "perception_core"
TARGET_MEDIAN_MS = 10.0  # full core pipeline per 320x240 frame, median
DEFAULT_SEEDS = (0, 1, 2, 3, 4)
DISTANCES_M = (0.6, 1.0, 1.5, 2.5)  # base-to-target distances, one view each per seed
AWAY_VIEWS = 1  # views per seed with the robot turned away from the target
BEARING_SPREAD_RAD = 0.6  # bearing jitter around the approach direction (rad)
YAW_JITTER_RAD = 0.15  # heading jitter, keeps the target somewhere in the field of view
ROOM_MARGIN_M = 0.45  # base centre kept this far inside the walls (m)
CUBE_VIEW_M = 1.5  # base-to-cube distance of the cube views (m)
POSE_TRIES = 30  # bearings tried per view until the target is in plain sight
DEFAULT_REPEATS = 5  # timed calls per frame
RNG_SEED = 12345  # the view sampling
EXIT_NO_FRAMES = 2


def target_in_sight(sim: Simulation, target: np.ndarray) -> bool:
    """True when the ray from the camera to the target's centre hits the target first."""
    cam, _ = sim.link_pose("rgbd_camera_link")
    hit = sim.client.rayTest(cam.tolist(), target.tolist())[0]
    return hit[0] == sim.target_id


def render_frames(seeds, rng: np.random.Generator):
    """The frames of worlds ``seeds`` (views drawn with ``rng``) and the camera intrinsics:
    a list of dicts with seed, distance_m, rgb, depth, T (T_map_optical), truth (target
    centre (3,), None when turned away or for a cube view) and, for a cube view, cube."""
    sim = Simulation(SimConfig())
    frames = []
    try:
        for seed in seeds:
            spec = generate_world(seed)
            sim.build(spec)
            truth = np.array([*spec.target_xy, spec.target_z])
            views = [(d, 0.0) for d in DISTANCES_M] + [(1.0, math.pi)] * AWAY_VIEWS
            for dist, turn in views:
                for _ in range(POSE_TRIES):
                    bearing = spec.approach.yaw + rng.uniform(-BEARING_SPREAD_RAD, BEARING_SPREAD_RAD)
                    x = spec.target_xy[0] - dist * math.cos(bearing)
                    y = spec.target_xy[1] - dist * math.sin(bearing)
                    yaw = bearing + turn + rng.uniform(-YAW_JITTER_RAD, YAW_JITTER_RAD)
                    if max(abs(x), abs(y)) > ROOM_HALF - ROOM_MARGIN_M:
                        continue
                    sim.place_base((x, y, 0.0), quaternion_of_yaw(yaw))
                    if turn != 0.0 or target_in_sight(sim, truth):
                        break
                else:
                    continue  # no clear view at this distance in this world
                f = sim.camera()
                frames.append({"seed": seed, "distance_m": dist, "rgb": f.rgb, "depth": f.depth,
                               "T": T_map_optical(sim), "truth": truth if turn == 0.0 else None})
            # one view of a cube (and whatever else is behind it), for the cube stage's cost
            cube = spec.cubes[seed % len(spec.cubes)]
            bearing = math.atan2(cube.pose.y, cube.pose.x)  # from the room centre outwards
            sim.place_base((cube.pose.x - CUBE_VIEW_M * math.cos(bearing),
                            cube.pose.y - CUBE_VIEW_M * math.sin(bearing), 0.0),
                           quaternion_of_yaw(bearing))
            f = sim.camera()
            frames.append({"seed": seed, "distance_m": CUBE_VIEW_M, "rgb": f.rgb, "depth": f.depth,
                           "T": T_map_optical(sim), "truth": None, "cube": cube})
        cfg = sim.cfg.camera
        intr = CameraIntrinsics(*camera_intrinsics(cfg), cfg.width, cfg.height)
    finally:
        sim.close()
    return frames, intr


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(DEFAULT_SEEDS))
    ap.add_argument("--repeats", type=int, default=DEFAULT_REPEATS, help="timed calls per frame")
    ap.add_argument("--target-ms", type=float, default=TARGET_MEDIAN_MS)
    args = ap.parse_args(argv)
    benchlib.require_positive(ap, args, "repeats")

    frames, intr = render_frames(args.seeds, np.random.default_rng(RNG_SEED))
    if not frames:
        print("no frames rendered", file=sys.stderr)
        return EXIT_NO_FRAMES
    per_frame_total: List[float] = []
    per_stage: Dict[str, List[float]] = {}
    errors_m, detected, false_pos, n_in_view = [], 0, 0, 0
    cube_err_m, cube_found = [], 0
    n_cube_views = sum("cube" in fr for fr in frames)
    for fr in frames:
        process_frame(fr["rgb"], fr["depth"], intr, fr["T"])  # warm-up
        totals, stages = [], {}
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            res = process_frame(fr["rgb"], fr["depth"], intr, fr["T"])
            totals.append(time.perf_counter() - t0)
            for k, v in res.timings.items():
                stages.setdefault(k, []).append(v)
        per_frame_total.append(1e3 * statistics.median(totals))
        for k, v in stages.items():
            per_stage.setdefault(k, []).append(1e3 * statistics.median(v))
        if "cube" in fr:
            cube = fr["cube"]
            det = [c for c in res.cubes if c.color == cube.color]
            cube_found += bool(det)
            if det:
                cube_err_m.append(math.hypot(det[0].position[0] - cube.pose.x,
                                             det[0].position[1] - cube.pose.y))
        elif fr["truth"] is not None:
            n_in_view += 1
            if res.target is not None:
                detected += 1
                errors_m.append(float(np.linalg.norm(res.target.position - fr["truth"])))
        elif res.target is not None:
            false_pos += 1

    median_ms = statistics.median(per_frame_total)
    ok = median_ms <= args.target_ms
    print(f"perception core: {len(frames)} frames (320x240), {args.repeats} timed calls each, "
          f"{benchlib.machine_line()}")
    print(f"  process_frame total: median {median_ms:.2f} ms, p90 {percentile(per_frame_total, 90):.2f} ms, "
          f"max {max(per_frame_total):.2f} ms  (target median <= {args.target_ms:.1f} ms: "
          f"{benchlib.verdict(ok)})")
    for k, v in per_stage.items():
        if k != "total":
            print(f"    {k:13s} median {statistics.median(v):6.2f} ms   p90 {percentile(v, 90):6.2f} ms")
    err_cm = [100 * e for e in errors_m]
    print(f"  sanity: target found in {detected}/{n_in_view} facing views, "
          f"{false_pos} false detections in {len(frames) - n_in_view - n_cube_views} other views; "
          f"centroid error median {percentile(err_cm, 50):.1f} cm, max {percentile(err_cm, 100):.1f} cm")

    cube_cm = [100 * e for e in cube_err_m]
    print(f"  sanity: facing cube found in {cube_found}/{n_cube_views} cube views, position error "
          f"median {percentile(cube_cm, 50):.1f} cm, max {percentile(cube_cm, 100):.1f} cm")

    out = {
        "benchmark": "perception_core", "frames": len(frames), "repeats": args.repeats,
        "seeds": args.seeds, "distances_m": list(DISTANCES_M), "machine": benchlib.machine(),
        "target_median_ms": args.target_ms,
        "total_ms": {"median": median_ms, "p90": percentile(per_frame_total, 90),
                     "max": max(per_frame_total), "per_frame": per_frame_total},
        "stages_ms": {k: {"median": statistics.median(v), "p90": percentile(v, 90)}
                      for k, v in per_stage.items() if k != "total"},
        "sanity": {"target_found": detected, "target_in_view": n_in_view,
                   "false_detections": false_pos, "centroid_error_cm_median": percentile(err_cm, 50),
                   "centroid_error_cm_max": max(err_cm) if err_cm else None,
                   "cube_found": cube_found, "cube_views": n_cube_views,
                   "cube_error_cm_median": percentile(cube_cm, 50),
                   "cube_error_cm_max": max(cube_cm) if cube_cm else None},
        "pass": ok,
    }
    path = benchlib.write_results(RESULTS_NAME, out)
    print(f"results written to {benchlib.shown_path(path)}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
