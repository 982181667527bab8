#!/usr/bin/env python3
"""Perception accuracy over 30 seeded random worlds, against ground truth.

For each world (seeds 300-329 by default, not used for tuning) the robot is placed at
many poses around the table with ``sim_bridge.core.sim.Simulation`` (the renderer and
depth noise the sim bridge publishes): camera-to-target distances 0.5 to 3 m, the
target anywhere in the field of view (also cut by the image edge, or hidden behind the
table edge, cubes or legs), views turned away from it, and views of cubes. Each frame
goes through ``perception.core.pipeline.process_frame`` with the true camera pose (so
the figures are perception's own error, not the localization's), and then into a
``SceneMap`` in view order. The same detections also go into the seed report's
configuration (the visible points' centroid, EMA with a 2 m jump gate and a height
gate), so the gain is a ratio measured in one run.

The target's visible fraction in a view is measured by casting rays from the camera to
points spread over the cylinder's camera-facing surface: a point counts when it is in
the image and nothing is in front of it. Truth comes from pybullet's body poses (what
/ground_truth/target_pose publishes).

Prints per-world lines and totals against the targets; writes results/perception.json,
ros_ws/src/perception/doc/accuracy.png (with --plot) and an annotated frame
(doc/debug_frame.png). Exit code 0 when every target is met, 1 when one is not.
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

import benchlib
import numpy as np
from benchlib import T_map_optical, percentile
from navgrasp_common.core.pose import quaternion_of_yaw
from perception.core.geometry import CameraIntrinsics
from perception.core.pipeline import annotate, process_frame
from perception.core.tracking import CHI2_99, EmaTrack, SceneMap
from sim_bridge.core import robot_model as rm
from sim_bridge.core.sim import SimConfig, Simulation, camera_intrinsics
from navgrasp_common.core.world_gen import ROOM_HALF, TABLE_HEIGHT, TARGET_HEIGHT, TARGET_RADIUS, generate_world

RESULTS_NAME = "perception"
DOC_DIR = benchlib.ROOT / "ros_ws" / "src" / "perception" / "doc"
DEBUG_FRAME_SCALE = 2  # the annotated frame is written this many times its size
DEFAULT_SEEDS = tuple(range(300, 330))
TARGETS = {
    "recall": 0.99,  # detected when >= 30 % visible
    "false_detections": 0,  # reported when not in view (or > FALSE_M from the truth)
    "near_median_m": 0.01, "near_p95_m": 0.02,  # <= 1.5 m range
    "far_median_m": 0.03,  # 1.5-3 m
    "cube_error_m": 0.05, "cube_color": 1.0,
    "plane_normal_deg": 2.0, "plane_height_m": 0.01,
    "speed_median_ms": 10.0,
}
VISIBLE_FOR_RECALL = 0.30
FALSE_M = 0.10  # a target reported this far from the truth is a false detection
NEAR_M, FAR_M = 1.5, 3.0
VIEWS_AROUND = 40  # per world: random poses around the target
VIEWS_AWAY = 4  # per world: random poses with the target outside the field of view
VIEWS_CUBE = 2  # per world: facing a cube
POSE_TRIES = 60
ROOM_MARGIN_M = 0.4  # base_link kept this far inside the walls (m)
COLLISION_MARGIN_M = 0.03  # the robot must be this clear of everything (m)
IMAGE_EDGE_SPREAD = 1.15  # target bearing in the image, as a fraction of half the horizontal FOV
# (beyond 1: some views cut the target at the image's side edge)
CUBE_MATCH_M = 0.3  # a cube detection this far from every cube is a false one
SURFACE_SAMPLES = (24, 5)  # around x along the cylinder's side, for the visible fraction


@dataclass
class View:
    seed: int
    kind: str  # around | away | cube
    range_m: float  # camera to target centre
    visible: float  # target's visible fraction 0..1
    target_err_m: Optional[float] = None  # refined centre
    seed_err_m: Optional[float] = None  # raw centroid of the same detection
    target_m2: float = float("nan")  # squared Mahalanobis distance of the error (own covariance)
    detected: bool = False
    ms: float = 0.0
    cubes: List[Dict] = field(default_factory=list)
    plane: Optional[Dict] = None


def robot_clear(sim: Simulation) -> bool:
    """True when the robot is at least COLLISION_MARGIN_M from the table, target and cubes."""
    bodies = [sim.table_id, sim.target_id, *sim.cube_ids]  # walls: ROOM_MARGIN_M; the floor is touched
    return not any(sim.client.getClosestPoints(sim.robot_id, b, COLLISION_MARGIN_M) for b in bodies)


def visible_fraction(sim: Simulation, T: np.ndarray, intr: CameraIntrinsics, centre: np.ndarray) -> float:
    """Fraction of the cylinder's camera-facing surface points that are in the image
    and not hidden (rays from the camera reach the target first)."""
    cam = T[:3, 3]
    n_around, n_up = SURFACE_SAMPLES
    ang = np.linspace(0, 2 * math.pi, n_around, endpoint=False)
    zs = np.linspace(-0.45, 0.45, n_up) * TARGET_HEIGHT
    pts, normals = [], []
    for a in ang:
        for z in zs:
            nrm = np.array([math.cos(a), math.sin(a), 0.0])
            pts.append(centre + TARGET_RADIUS * nrm + (0, 0, z))
            normals.append(nrm)
    for r in (0.0, 0.5):
        for a in ang[::3]:
            pts.append(centre + (r * TARGET_RADIUS * math.cos(a), r * TARGET_RADIUS * math.sin(a),
                                 TARGET_HEIGHT / 2))
            normals.append(np.array([0.0, 0.0, 1.0]))
    pts, normals = np.array(pts), np.array(normals)
    facing = np.einsum("ij,ij->i", normals, cam - pts) > 0
    pts = pts[facing]
    if len(pts) == 0:
        return 0.0
    p_opt = (pts - cam) @ T[:3, :3]  # into the optical frame
    in_front = p_opt[:, 2] > 0.05
    u = intr.fx * p_opt[:, 0] / np.where(in_front, p_opt[:, 2], 1) + intr.cx
    v = intr.fy * p_opt[:, 1] / np.where(in_front, p_opt[:, 2], 1) + intr.cy
    in_image = in_front & (u >= 0) & (u <= intr.width - 1) & (v >= 0) & (v <= intr.height - 1)
    if not in_image.any():
        return 0.0
    ends = pts + 0.002 * (cam - pts) / np.linalg.norm(cam - pts, axis=1, keepdims=True)
    hits = sim.client.rayTestBatch([cam.tolist()] * len(pts), ends.tolist())
    clear = np.array([h[0] in (-1, sim.target_id) for h in hits])
    return float(np.count_nonzero(in_image & clear)) / len(pts)


def place(sim, rng, x, y, yaw) -> bool:
    """Put the robot's base at (x, y) m heading yaw rad; True when that pose is inside the
    room's margin and clear of everything."""
    if max(abs(x), abs(y)) > ROOM_HALF - ROOM_MARGIN_M:
        return False
    sim.place_base((x, y, 0.0), quaternion_of_yaw(yaw))
    return robot_clear(sim)


def views_of_world(sim: Simulation, spec, rng: np.random.Generator, intr: CameraIntrinsics):
    """Yields (kind, T_map_optical) for the world's views; the robot is placed for each."""
    target = np.array([*spec.target_xy])
    half_hfov = math.atan((intr.width / 2) / intr.fx)
    cam_fwd = rm.RobotGeometry().camera_xyz[0]
    for _ in range(VIEWS_AROUND):
        for _ in range(POSE_TRIES):
            d = rng.uniform(0.5, 3.0)  # camera to target, horizontally
            bearing = rng.uniform(-math.pi, math.pi)  # from the target to the camera
            cam_xy = target + d * np.array([math.cos(bearing), math.sin(bearing)])
            off = rng.uniform(-IMAGE_EDGE_SPREAD, IMAGE_EDGE_SPREAD) * half_hfov
            yaw = bearing + math.pi + off  # the target `off` rad from the image centre
            x, y = cam_xy - cam_fwd * np.array([math.cos(yaw), math.sin(yaw)])
            if place(sim, rng, x, y, yaw):
                yield "around", T_map_optical(sim)
                break
    for _ in range(VIEWS_AWAY):
        for _ in range(POSE_TRIES):
            x, y = rng.uniform(-ROOM_HALF + ROOM_MARGIN_M, ROOM_HALF - ROOM_MARGIN_M, 2)
            to_target = math.atan2(target[1] - y, target[0] - x)
            yaw = to_target + rng.uniform(half_hfov + 0.3, 2 * math.pi - half_hfov - 0.3)
            if place(sim, rng, x, y, yaw):
                yield "away", T_map_optical(sim)
                break
    for _ in range(VIEWS_CUBE):
        cube = spec.cubes[int(rng.integers(len(spec.cubes)))]
        for _ in range(POSE_TRIES):
            d, bearing = rng.uniform(1.0, 2.5), rng.uniform(-math.pi, math.pi)
            x, y = cube.pose.x + d * math.cos(bearing), cube.pose.y + d * math.sin(bearing)
            if place(sim, rng, x, y, bearing + math.pi + rng.uniform(-0.3, 0.3)):
                yield "cube", T_map_optical(sim)
                break


def run(seeds, rng_seed: int, debug_png: Optional[Path]):
    """Every view of worlds ``seeds`` (drawn with generator seed ``rng_seed``) through
    process_frame and the scene map. Returns (views, fused: per world the scene map's and
    the seed configuration's errors, the annotated frame to write or None)."""
    sim = Simulation(SimConfig())
    cfg = sim.cfg.camera
    intr = CameraIntrinsics(*camera_intrinsics(cfg), cfg.width, cfg.height)
    rng = np.random.default_rng(rng_seed)
    views: List[View] = []
    fused = []
    best_debug = (-1, None)
    t_start = time.monotonic()
    try:
        for k, seed in enumerate(seeds):
            spec = generate_world(seed)
            sim.build(spec)
            truth = sim.body_pose(sim.target_id)[0]
            cubes_truth = {c.color: np.array(sim.body_pose(b)[0][:2]) for c, b in zip(spec.cubes, sim.cube_ids)}
            scene, ema = SceneMap(), EmaTrack()
            world_views = []
            for kind, T in views_of_world(sim, spec, rng, intr):
                frame = sim.camera()
                t0 = time.perf_counter()
                res = process_frame(frame.rgb, frame.depth, intr, T)
                ms = 1e3 * (time.perf_counter() - t0)
                v = View(seed, kind, float(np.linalg.norm(truth - T[:3, 3])),
                         visible_fraction(sim, T, intr, truth), ms=ms)
                if res.target is not None:
                    v.detected = True
                    v.target_err_m = float(np.linalg.norm(res.target.position - truth))
                    v.seed_err_m = float(np.linalg.norm(res.target.raw_centroid - truth))
                    e = res.target.position - truth
                    v.target_m2 = float(e @ np.linalg.solve(res.target.covariance, e))
                    ema.update(res.target.raw_centroid)
                scene.update(res)
                for det in res.cubes:
                    dists = {c: float(np.linalg.norm(det.position[:2] - p)) for c, p in cubes_truth.items()}
                    nearest = min(dists, key=dists.get)
                    v.cubes.append({"color": det.color, "nearest": nearest, "dist_m": dists[nearest],
                                    "err_m": dists.get(det.color, float("inf"))})
                if res.table is not None:
                    v.plane = {"tilt_deg": res.table.tilt_deg(),
                               "height_err_m": res.table.height_at(*res.table.centroid[:2]) - TABLE_HEIGHT}
                world_views.append(v)
                score = (v.visible >= 0.5) + len(res.cubes) + (res.table is not None)
                if debug_png is not None and v.detected and res.cubes and score > best_debug[0]:
                    best_debug = (score, annotate(frame.rgb, res))
            views += world_views
            ours = float(np.linalg.norm(scene.target.position - truth)) if scene.target else None
            seeds_est = float(np.linalg.norm(ema.estimate - truth)) if ema.estimate is not None else None
            cube_fused = {c: float(np.linalg.norm(t.track.position - cubes_truth[c])) for c, t in scene.cubes.items()}
            plane_fused = None
            if scene.table is not None:
                plane_fused = {"tilt_deg": scene.table.tilt_deg(),
                               "height_err_m": scene.table.height_at(*scene.table.centroid[:2]) - TABLE_HEIGHT}
            fused.append({"seed": seed, "target_err_m": ours, "seed_config_err_m": seeds_est,
                          "cubes_err_m": cube_fused, "plane": plane_fused})
            det = [v for v in world_views if v.visible >= VISIBLE_FOR_RECALL and v.range_m <= FAR_M]
            errs = [100 * v.target_err_m for v in det if v.target_err_m is not None]
            print(f"[{k + 1:2d}/{len(seeds)}] seed {seed}: {len(world_views)} views, target found in "
                  f"{sum(v.detected for v in det)}/{len(det)} >= 30 % visible, per-view error median "
                  f"{percentile(errs, 50):.2f} cm; fused {100 * ours if ours is not None else float('nan'):.2f} cm "
                  f"(seed config {100 * seeds_est if seeds_est is not None else float('nan'):.2f} cm); "
                  f"cubes fused max {100 * max(cube_fused.values()) if cube_fused else float('nan'):.1f} cm "
                  f"[{time.monotonic() - t_start:.0f} s]", flush=True)
    finally:
        sim.close()
    return views, fused, best_debug[1]


def figures(views: List[View], fused: List[Dict]) -> Dict:
    """The accuracy and speed figures (m, degrees, ms) over all views and worlds."""
    seen = [v for v in views if v.visible >= VISIBLE_FOR_RECALL and v.range_m <= FAR_M]
    beyond = [v for v in views if v.visible >= VISIBLE_FOR_RECALL and v.range_m > FAR_M]
    unseen = [v for v in views if v.visible == 0.0]
    partial = [v for v in views if 0.0 < v.visible < VISIBLE_FOR_RECALL]
    wrong = [v for v in views if v.detected and v.target_err_m > FALSE_M and v.range_m <= FAR_M]
    beyond_det = [v for v in beyond if v.detected]
    calibrated = [v for v in seen if v.detected]
    near = [v for v in seen if v.detected and v.range_m <= NEAR_M]
    far = [v for v in seen if v.detected and NEAR_M < v.range_m <= FAR_M]
    cubes = [c for v in views for c in v.cubes]
    planes = [v.plane for v in views if v.plane is not None]
    fused_cubes = [e for f in fused for e in f["cubes_err_m"].values()]
    fused_planes = [f["plane"] for f in fused if f["plane"] is not None]
    ours = [f["target_err_m"] for f in fused if f["target_err_m"] is not None]
    theirs = [f["seed_config_err_m"] for f in fused if f["seed_config_err_m"] is not None]

    def errs(vs, attr):
        return [getattr(v, attr) for v in vs]

    def centre_errors(vs):
        """Median, p95, max of the refined centre's error and median, p95 of the seed's."""
        return {"n": len(vs), "median_m": percentile(errs(vs, "target_err_m"), 50),
                "p95_m": percentile(errs(vs, "target_err_m"), 95),
                "max_m": percentile(errs(vs, "target_err_m"), 100),
                "seed_median_m": percentile(errs(vs, "seed_err_m"), 50),
                "seed_p95_m": percentile(errs(vs, "seed_err_m"), 95)}

    cube_errs = [c["err_m"] for c in cubes]

    return {
        "views": len(views), "worlds": len(fused),
        "views_by_kind": {k: sum(v.kind == k for v in views) for k in ("around", "away", "cube")},
        "target": {
            "visible_ge_30": len(seen), "detected": sum(v.detected for v in seen),
            "recall": sum(v.detected for v in seen) / max(1, len(seen)),
            "partly_visible_lt_30": len(partial), "partly_detected": sum(v.detected for v in partial),
            "not_in_view": len(unseen), "false_when_not_in_view": sum(v.detected for v in unseen),
            "wrong_place_gt_10cm": len(wrong), "false_detections": sum(v.detected for v in unseen) + len(wrong),
            "occluded_views_30_90": sum(0.3 <= v.visible < 0.9 for v in seen),
            "beyond_3m": len(beyond), "beyond_3m_detected": len(beyond_det),
            "beyond_3m_median_m": percentile(errs(beyond_det, "target_err_m"), 50),
            "beyond_3m_max_m": percentile(errs(beyond_det, "target_err_m"), 100),
            "within_99_gate": sum(v.target_m2 <= CHI2_99[3] for v in calibrated) / max(1, len(calibrated)),
            "near": centre_errors(near),
            "far": centre_errors(far),
            "fused": {"median_m": percentile(ours, 50), "max_m": percentile(ours, 100),
                      "seed_config_median_m": percentile(theirs, 50), "seed_config_max_m": percentile(theirs, 100)},
        },
        "cubes": {"detections": len(cubes),
                  "color_right": sum(c["color"] == c["nearest"] and c["dist_m"] <= CUBE_MATCH_M for c in cubes)
                  / max(1, len(cubes)),
                  "median_m": percentile(cube_errs, 50), "p95_m": percentile(cube_errs, 95),
                  "max_m": percentile(cube_errs, 100),
                  "fused_n": len(fused_cubes), "fused_max_m": percentile(fused_cubes, 100)},
        "plane": {"frames": len(planes), "tilt_p95_deg": percentile([p["tilt_deg"] for p in planes], 95),
                  "tilt_max_deg": percentile([p["tilt_deg"] for p in planes], 100),
                  "height_p95_m": percentile([abs(p["height_err_m"]) for p in planes], 95),
                  "height_max_m": percentile([abs(p["height_err_m"]) for p in planes], 100),
                  "fused_tilt_max_deg": percentile([p["tilt_deg"] for p in fused_planes], 100),
                  "fused_height_max_m": percentile([abs(p["height_err_m"]) for p in fused_planes], 100)},
        "speed_ms": {"median": statistics.median(v.ms for v in views), "p90": percentile([v.ms for v in views], 90)},
    }


def verdicts(f: Dict) -> Dict[str, bool]:
    """Target name -> met, for the figures ``f``."""
    t, c, p = f["target"], f["cubes"], f["plane"]
    return {
        "recall": t["recall"] >= TARGETS["recall"],
        "false_detections": t["false_detections"] <= TARGETS["false_detections"],
        "near_median": t["near"]["median_m"] <= TARGETS["near_median_m"],
        "near_p95": t["near"]["p95_m"] <= TARGETS["near_p95_m"],
        "far_median": t["far"]["median_m"] <= TARGETS["far_median_m"],
        "cube_error": c["p95_m"] <= TARGETS["cube_error_m"] and c["fused_max_m"] <= TARGETS["cube_error_m"],
        "cube_color": c["color_right"] >= TARGETS["cube_color"],
        "plane_normal": p["tilt_p95_deg"] <= TARGETS["plane_normal_deg"]
        and p["fused_tilt_max_deg"] <= TARGETS["plane_normal_deg"],
        "plane_height": p["height_p95_m"] <= TARGETS["plane_height_m"]
        and p["fused_height_max_m"] <= TARGETS["plane_height_m"],
        "speed": f["speed_ms"]["median"] <= TARGETS["speed_median_ms"],
    }


def report(f: Dict, ok: Dict[str, bool]) -> None:
    """Print the figures with each target's verdict."""
    t, c, p = f["target"], f["cubes"], f["plane"]

    def mark(key):
        return benchlib.verdict(ok[key])

    cm = 100.0
    print(f"\nperception over {f['worlds']} worlds, {f['views']} views {f['views_by_kind']}; "
          f"{benchlib.machine_line()}")
    print(f"  target recall (>= 30 % visible, <= {FAR_M} m): {t['detected']}/{t['visible_ge_30']} = "
          f"{t['recall']:.3f} (target >= {TARGETS['recall']}: {mark('recall')}); {t['occluded_views_30_90']} "
          f"of these views show it 30-90 % (cut by the image edge or hidden); farther than {FAR_M} m: "
          f"{t['beyond_3m_detected']}/{t['beyond_3m']}")
    print(f"  false detections: {t['false_when_not_in_view']} in {t['not_in_view']} views without it, "
          f"{t['wrong_place_gt_10cm']} placed > 10 cm off within {FAR_M} m (target 0: {mark('false_detections')}); "
          f"detected in {t['partly_detected']}/{t['partly_visible_lt_30']} views showing < 30 %; beyond "
          f"{FAR_M} m error median {cm * t['beyond_3m_median_m']:.1f} cm, max {cm * t['beyond_3m_max_m']:.1f} cm")
    print(f"  covariance: {100 * t['within_99_gate']:.1f} % of the detections within {FAR_M} m lie inside "
          f"their own 99 % Mahalanobis bound (a calibrated covariance: about 99 %)")
    n, fr = t["near"], t["far"]
    print(f"  centre error <= {NEAR_M} m ({n['n']} views): median {cm * n['median_m']:.2f} cm "
          f"(target <= 1: {mark('near_median')}), p95 {cm * n['p95_m']:.2f} cm (target <= 2: "
          f"{mark('near_p95')}), max {cm * n['max_m']:.2f} cm")
    print(f"  centre error {NEAR_M}-{FAR_M} m ({fr['n']} views): median {cm * fr['median_m']:.2f} cm "
          f"(target <= 3: {mark('far_median')}), p95 {cm * fr['p95_m']:.2f} cm, max {cm * fr['max_m']:.2f} cm")
    print(f"  seed report configuration on the same detections (visible points' centroid): "
          f"<= {NEAR_M} m median {cm * n['seed_median_m']:.2f} cm, p95 {cm * n['seed_p95_m']:.2f} cm; "
          f"{NEAR_M}-{FAR_M} m median {cm * fr['seed_median_m']:.2f} cm -> ours is "
          f"{n['seed_median_m'] / n['median_m']:.1f}x / {fr['seed_median_m'] / fr['median_m']:.1f}x better")
    fu = t["fused"]
    print(f"  fused over each world's views: Kalman {cm * fu['median_m']:.2f} cm median, "
          f"{cm * fu['max_m']:.2f} cm max; seed EMA (2 m jump gate) {cm * fu['seed_config_median_m']:.2f} cm "
          f"median, {cm * fu['seed_config_max_m']:.2f} cm max ({fu['seed_config_median_m'] / fu['median_m']:.1f}x)")
    print(f"  cubes: {c['detections']} detections, colour right {100 * c['color_right']:.1f} % "
          f"(target 100 %: {mark('cube_color')}); error median {cm * c['median_m']:.1f} cm, p95 "
          f"{cm * c['p95_m']:.1f} cm, max {cm * c['max_m']:.1f} cm; fused {c['fused_n']} tracks max "
          f"{cm * c['fused_max_m']:.1f} cm (target p95 and fused <= 5 cm: {mark('cube_error')})")
    print(f"  table plane in {p['frames']} frames: tilt p95 {p['tilt_p95_deg']:.2f} deg, max "
          f"{p['tilt_max_deg']:.2f}; fused max {p['fused_tilt_max_deg']:.2f} deg (target <= 2: "
          f"{mark('plane_normal')}); height p95 {cm * p['height_p95_m']:.2f} cm, max {cm * p['height_max_m']:.2f}; "
          f"fused max {cm * p['fused_height_max_m']:.2f} cm (target <= 1: {mark('plane_height')})")
    s = f["speed_ms"]
    print(f"  process_frame per 320x240 frame: median {s['median']:.2f} ms, p90 {s['p90']:.2f} ms "
          f"(target median <= 10: {mark('speed')})")


def plot(views: List[View], path: Path) -> None:
    """Centre error against range per view and detection rate against visible fraction."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    det = [v for v in views if v.detected and v.visible >= VISIBLE_FOR_RECALL and v.range_m <= FAR_M]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    r = [v.range_m for v in det]
    ax[0].scatter(r, [100 * v.seed_err_m for v in det], s=8, c="tab:orange", label="visible points' centroid (seed)")
    ax[0].scatter(r, [100 * v.target_err_m for v in det], s=8, c="tab:blue", label="refined centre (ours)")
    ax[0].axvline(NEAR_M, color="grey", lw=0.8)
    ax[0].set(xlabel="camera to target (m)", ylabel="centre error (cm)", title="target, per view")
    ax[0].legend()
    vis = [v.visible for v in views if v.kind == "around" and v.visible > 0]
    hit = [v.detected for v in views if v.kind == "around" and v.visible > 0]
    bins = np.linspace(0, 1, 11)
    idx = np.clip(np.digitize(vis, bins) - 1, 0, 9)
    rate = [np.mean([h for h, i in zip(hit, idx) if i == b]) if (idx == b).any() else np.nan for b in range(10)]
    ax[1].bar(bins[:-1] + 0.05, rate, width=0.09)
    ax[1].axvline(VISIBLE_FOR_RECALL, color="grey", lw=0.8)
    ax[1].set(xlabel="visible fraction of the target", ylabel="detected", title="detection rate", ylim=(0, 1.05))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    print(f"plot written to {benchlib.shown_path(path)}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(DEFAULT_SEEDS))
    ap.add_argument("--rng-seed", type=int, default=5, help="seed of the view sampling")
    ap.add_argument("--plot", action="store_true", help="write doc/accuracy.png and doc/debug_frame.png")
    args = ap.parse_args(argv)
    debug_png = DOC_DIR / "debug_frame.png" if args.plot else None
    views, fused, debug = run(args.seeds, args.rng_seed, debug_png)
    f = figures(views, fused)
    ok = verdicts(f)
    report(f, ok)
    if args.plot:
        plot(views, DOC_DIR / "accuracy.png")
        if debug is not None:
            import cv2
            size = (debug.shape[1] * DEBUG_FRAME_SCALE, debug.shape[0] * DEBUG_FRAME_SCALE)
            big = cv2.resize(debug, size, interpolation=cv2.INTER_NEAREST)
            cv2.imwrite(str(debug_png), cv2.cvtColor(big, cv2.COLOR_RGB2BGR))
            print(f"annotated frame written to {benchlib.shown_path(debug_png)}")
    path = benchlib.write_results(RESULTS_NAME, {"benchmark": "perception", "seeds": args.seeds,
                                                 "targets": TARGETS, "figures": f, "pass": ok, "fused": fused,
                                                 "machine": benchlib.machine()})
    print(f"results written to {benchlib.shown_path(path)}")
    print(benchlib.summary(ok))
    return 0 if all(ok.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
