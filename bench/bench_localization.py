#!/usr/bin/env python3
"""Benchmark of localization: particle_filter_node against the sim bridge, in lockstep.

For each seeded world the bridge runs in its own process, the particle filter node in
another, and this script drives the robot along a scripted plan (navgrasp_eval.waypoint_drive:
a route past the cubes with turns in place and arcs, a push that moves a cube out of its
mapped place, a route to the table). It compares every /localization/pose with
/ground_truth/odom at the same stamp and prints, per world and over all worlds, position
RMSE, p99 and max error, heading RMSE and max.

In the same run, on the very inputs the node saw (/scan, /joint_states, /imu as
received here), the filter core is also run offline as:
  * replay   - the node's own configuration: must equal the live node to rounding
               (stamp-ordered processing, seeded randomness);
  * unguarded - the node's configuration without free space, stall detection and tilt
               handling (the filter before they were added: what a blocked base did to it);
  * odometry - wheel odometry alone (dead reckoning, yaw rate from the wheels);
  * gyro+odo - wheel speed with the gyro's yaw rate (dead reckoning);
  * seed     - the seed report's model: walls only, Gaussian sigma 0.3 m, no obstacle
               handling, resampling every scan, wheel yaw rate.
The gain is the ratio of their errors to the node's.

Blocked drives (``--blocked-seeds``, each driven once per kind of ``--blocked-kinds``,
pooled apart from the accuracy worlds, same targets): navgrasp_eval.waypoint_drive.blocked_plan
holds the base against a wall, the table or a cube pinned against a wall for several
seconds with the wheels turning, then backs off and drives back to the spawn. Per drive:
the sim seconds the base was stalled (wheels > STALL_WHEEL_SPEED, true speed <
STALL_TRUE_SPEED), how far the estimate went outside the room, and the same errors.

Recovery (``--recovery-worlds``, not pooled with the above): in extra worlds the pose is corrupted through
/initialpose (0.5 m and 20 degrees off, wide covariance) after ``--corrupt-at`` s of
driving; the time until the error is back under 5 cm (and stays there) is reported.

CPU: (1) in the lockstep runs, the node's CPU seconds (from /proc) per sim second while
the sim steps (start-up excluded; this includes acking 100 instants a second); (2) the
target: a realtime run (bridge paced at 1x, node outside lockstep) measures the node's
share of one core and its pose rate against the 20 Hz scan rate.

Exit code 0 when every target is met, 1 otherwise. ``--plot`` writes the trajectory and
error plot of the first world to ros_ws/src/localization/doc/trajectory.png.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import pickle
import signal
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Dict, List, Optional

import benchlib
import numpy as np
from benchlib import cpu_seconds
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
from localization.core.beam_model import BeamModel
from localization.core.localizer import (Localizer, LocalizerConfig, pose_covariance_6x6, scan_arrays,
                                         wheel_velocity)
from localization.core.motion import MotionNoise
from localization.core.world_map import WorldMap
from localization.parameters import PARAMS
from nav_msgs.msg import Odometry
from navgrasp_common.core.pose import quaternion_of_yaw, yaw_of_quaternion
from navgrasp_common.launch import NodeProcess
from navgrasp_common.stamps import NS_PER_S, ns_of, time_of
from navgrasp_eval.harness import RELIABLE, bridge, ros_node, run_lockstep, use_own_domain
from navgrasp_eval.waypoint_drive import BLOCKED_KINDS, WaypointDriver, blocked_plan, drive_duration, plan
from sensor_msgs.msg import Imu, JointState, LaserScan
from navgrasp_common.core.world_gen import generate_world

RESULTS_NAME = "bench_localization"
PLOT_PATH = benchlib.ROOT / "ros_ws" / "src" / "localization" / "doc" / "trajectory.png"
DRIVER = "bench_driver"  # this script's lockstep participant name
TARGETS = {"pos_rmse": 0.02, "pos_p99": 0.05, "pos_max": 0.10, "yaw_rmse_deg": 1.0}  # m, m, m, deg
RECOVERY_TARGET_S = 10.0  # sim s
RECOVERY_TOL = 0.05  # m
RECOVERY_TAIL_S = 5.0  # sim s driven after the recovery window at least
CORRUPTION = (0.5, math.radians(20.0))  # m (along the robot's left), rad
CORRUPT_STD = (0.4, 0.4, math.radians(20.0))  # wide covariance of the corrupted /initialpose
CORRUPT_DELAY_NS = 10_000_000  # the corruption is stamped for the next instant (10 ms later)
CPU_TARGET = 0.15  # of one core, per real-time second
POSE_RATE_TARGET_HZ = 19.0  # realtime poses per second (scan rate 20 Hz)
SCAN_RANGE_MAX = 5.0  # m, the bridge's LiDAR
REPLAY_TOL = 1e-9  # m, rad
LOCKSTEP_RUN_TIMEOUT_S = 600.0  # wall s for one world's drive
LOCKSTEP_TIMEOUT_S = 30.0  # wall s the bridge waits for a participant's ack
PF_STOP_TIMEOUT_S = 20.0  # wall s for the filter node to exit after SIGINT
REALTIME_WARMUP_S = 3.0  # wall s of the realtime run before measuring
REALTIME_COMMAND = (0.2, 0.3)  # m/s, rad/s: a slow circle in the realtime run
REALTIME_PERIOD_S = 0.05  # wall s between its commands
LOG_TAIL = 3000  # characters of a failed node's log shown
DUMP_DIR = os.environ.get("NAVGRASP_BENCH_DUMP", "")  # set: keep each world's inputs (pickle) there
ESTIMATES = ("node", "unguarded", "odometry", "gyro+odo", "seed_model")  # shown per world and pooled
BLOCKED_ESTIMATES = ("node", "unguarded", "gyro+odo")  # shown for the blocked drives
MIN_STALLED_S = 3.0  # sim s: a blocked drive whose base stalled less is no test of it
STALL_WHEEL_SPEED = 0.1  # m/s: the wheels say the base drives ...
STALL_TRUE_SPEED = 0.02  # m/s: ... while it truly moves slower than this: stalled


def node_parameters() -> dict:
    """The particle filter node's parameter defaults (its parameter table)."""
    return PARAMS.defaults()


def unguarded_config(cfg: LocalizerConfig) -> LocalizerConfig:
    """``cfg`` without free space, stall detection and tilt handling: the filter as it was
    before a base held by an obstacle was handled."""
    return dataclasses.replace(cfg, footprint=dataclasses.replace(cfg.footprint, enabled=False),
                               stall=dataclasses.replace(cfg.stall, enabled=False),
                               level_tilted_scans=False, tilt_max=math.pi)


def seed_model_config(p: dict) -> LocalizerConfig:
    """The seed report's Module 5: N(0, 0.1 m / 0.05 rad) start, 5 % / 10 % motion noise
    with floors, walls-only Gaussian sigma 0.3 m on all beams, resampling at every scan,
    yaw rate from the wheels, none of the node's additions (regularisation, tempering,
    skid-steer slip, wheel-slip noise). Every field is given, none is left to the core's
    defaults (those are the node's). ``p``: the node's parameters (for its seed)."""
    motion = MotionNoise(trans_per_m=0.05, trans_per_rad=0.0, lateral_per_m=0.0, lateral_per_rad=0.0,
                         rot_per_rad=0.10, rot_per_m=0.0, trans_floor=0.005, lateral_floor=0.0,
                         rot_floor=0.01, slip_per_m=0.0)
    beams = BeamModel(z_hit=1.0, z_short=0.0, z_max=0.0, z_rand=0.0, sigma_hit=0.3, lambda_short=1.0,
                      range_max=SCAN_RANGE_MAX, beam_exponent=1.0, p_moved=0.0)
    return LocalizerConfig(n_particles=500, seed=int(p["seed"]), initial_pose=(0.0, 0.0, 0.0),
                           initial_std=(0.1, 0.1, 0.05), resample_ess_ratio=1.0, regularization=0.0,
                           min_update_ess_ratio=0.0, motion=motion, beams=beams, use_gyro=False,
                           use_scans=True, gyro_timeout_s=0.1, sensor_offset=(0.0, 0.0),
                           max_input_gap_s=1.0, late_tolerance_s=0.5, icr_offset=0.0, wheel_track=0.45)


# ---------------------------------------------------------------------- one world
def run_world(seed: int, corrupt_at: float, params: dict, kind: str = "") -> Dict[str, object]:
    """Drive world ``seed`` in lockstep with the filter node (corrupting its pose through
    /initialpose after ``corrupt_at`` sim s when > 0) and replay its inputs offline.
    ``params``: the node's parameters; ``kind``: a blocked drive (BLOCKED_KINDS) instead
    of the accuracy drive. Returns the figures of every estimate (node, replay,
    baselines), recovery, CPU, and (keys starting with "_") the series for plots."""
    spec = generate_world(seed)
    legs = blocked_plan(spec, kind) if kind else plan(spec)
    duration = drive_duration(spec, legs)
    if corrupt_at > 0:
        duration = max(duration, corrupt_at + RECOVERY_TARGET_S + RECOVERY_TAIL_S)
    pf = NodeProcess("localization", "particle_filter_node", {"use_sim_time": True})
    inputs: List[tuple] = []  # (kind, stamp_ns, payload) as received
    truth: Dict[int, np.ndarray] = {}
    live: List[tuple] = []
    driver = WaypointDriver(legs)
    corrupted: Dict[str, object] = {}
    latest = [None]
    cpu_mark: List[tuple] = []  # (node CPU s, sim ns) at the first instant
    try:
        with ros_node(DRIVER) as (node, executor), bridge(
                seed=seed, duration_s=duration, lockstep_participants=[DRIVER, "particle_filter"],
                camera_rate_hz=1.0, ground_truth_rate_hz=100.0, lockstep_timeout_s=LOCKSTEP_TIMEOUT_S) as proc:
            def on_gt(m: Odometry) -> None:
                q = m.pose.pose.orientation
                pose = np.array([m.pose.pose.position.x, m.pose.pose.position.y,
                                 yaw_of_quaternion(q.x, q.y, q.z, q.w)])
                truth[ns_of(m.header.stamp)] = pose
                latest[0] = pose

            def on_pose(m: PoseWithCovarianceStamped) -> None:
                q = m.pose.pose.orientation
                live.append((ns_of(m.header.stamp), m.pose.pose.position.x, m.pose.pose.position.y,
                             yaw_of_quaternion(q.x, q.y, q.z, q.w)))

            subs = [node.create_subscription(Odometry, "/ground_truth/odom", on_gt, RELIABLE),
                    node.create_subscription(PoseWithCovarianceStamped, "/localization/pose", on_pose, RELIABLE)]
            subs.append(node.create_subscription(LaserScan, "/scan", lambda m: inputs.append(
                ("scan", ns_of(m.header.stamp), (np.asarray(m.ranges, dtype=float), _scan_meta(m)))), RELIABLE))
            subs.append(node.create_subscription(JointState, "/joint_states", lambda m: inputs.append(
                ("joints", ns_of(m.header.stamp), SimpleNamespace(name=list(m.name),
                                                                  velocity=list(m.velocity)))), RELIABLE))
            subs.append(node.create_subscription(Imu, "/imu", lambda m: inputs.append(
                ("imu", ns_of(m.header.stamp), (m.angular_velocity.z, (m.linear_acceleration.x,
                                                                     m.linear_acceleration.y,
                                                                     m.linear_acceleration.z)))), RELIABLE))
            cmd = node.create_publisher(TwistStamped, "/cmd_vel", RELIABLE)
            init = node.create_publisher(PoseWithCovarianceStamped, "/initialpose", RELIABLE)

            def on_instant(stamp_ns: int) -> None:
                if not cpu_mark:
                    cpu_mark.append((cpu_seconds(pf.pid), stamp_ns))  # steady state from here
                if latest[0] is None:
                    return
                x, y, yaw = latest[0]
                if corrupt_at > 0 and not corrupted and stamp_ns >= corrupt_at * NS_PER_S:
                    corrupted.update(_corrupt(init, stamp_ns, latest[0]))
                v, w = driver.command(x, y, yaw, stamp_ns / NS_PER_S)
                msg = TwistStamped()
                msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), "base_link"
                msg.twist.linear.x, msg.twist.angular.z = v, w
                cmd.publish(msg)

            wall0 = time.perf_counter()
            # matched first: every input, the truth and the filter's poses reach us
            run_lockstep(node, executor, proc, on_instant, timeout=LOCKSTEP_RUN_TIMEOUT_S, matched=subs)
            wall = time.perf_counter() - wall0
            executor.spin_once(timeout_sec=0.2)
            cpu = (cpu_seconds(pf.pid) - cpu_mark[0][0]) / max(duration - cpu_mark[0][1] / NS_PER_S, 1e-9)
        _remove(proc.log_path, proc.map_path)
    finally:
        code = pf.stop(PF_STOP_TIMEOUT_S)
    if code not in (0, -signal.SIGINT):
        raise RuntimeError(f"particle_filter_node exited with {code}:\n{pf.log()[-LOG_TAIL:]}")
    _remove(pf.log_path)
    world = WorldMap.from_semantic_map(spec.semantic_map(), scan_height=params["scan_height"])
    node_cfg = PARAMS.config(params)
    runs = {"node": np.array(live)}
    offline = {
        "replay": (node_cfg, world, corrupted),
        "unguarded": (unguarded_config(node_cfg), world, corrupted),
        "odometry": (_dead_reckoning(node_cfg, use_gyro=False), world, {}),
        "gyro+odo": (_dead_reckoning(node_cfg, use_gyro=True), world, {}),
        "seed_model": (seed_model_config(params), world.walls_only(), {}),
    }
    for name, (cfg, wmap, corr) in offline.items():
        runs[name] = _offline(cfg, wmap, inputs, params, corr)
    out: Dict[str, object] = {"seed": seed, "kind": kind, "sim_s": duration, "wall_s": wall, "legs": len(legs),
                              "legs_done": driver.index, "cpu_per_sim_s": cpu}
    if kind:
        out["stalled_s"] = stalled_seconds(inputs, truth, params)
        out["outside_m"] = {name: outside_room(est, world) for name, est in runs.items()}
    for name, est in runs.items():
        out[name] = errors(est, truth, after_ns=corrupted.get("stamp_ns"))
    n = min(len(runs["node"]), len(runs["replay"]))
    diff = runs["node"][:n] - runs["replay"][:n]
    diff[:, 3] = np.arctan2(np.sin(diff[:, 3]), np.cos(diff[:, 3]))
    # the node's yaw goes through a quaternion: equal to rounding (~1e-16), not bit for bit
    out["replay_max_diff"] = float(np.abs(diff).max()) if n else math.inf
    out["replay_count_equal"] = len(runs["node"]) == len(runs["replay"])
    if corrupted:
        out["recovery_s"] = recovery_time(runs["node"], truth, corrupted["stamp_ns"])
        after = runs["node"][runs["node"][:, 0] > corrupted["stamp_ns"] + RECOVERY_TARGET_S * NS_PER_S]
        out["after_recovery"] = errors(after, truth) if len(after) else None
    if DUMP_DIR:
        Path(DUMP_DIR).mkdir(parents=True, exist_ok=True)
        with open(Path(DUMP_DIR) / f"seed_{seed}{'_' + kind if kind else ''}.pkl", "wb") as fh:
            pickle.dump({"inputs": inputs,
                         "truth": truth, "live": runs["node"], "corrupted": corrupted}, fh)
    out["_series"] = runs
    out["_truth"] = truth
    out["_spec"] = spec
    return out


def _remove(*paths: str) -> None:
    """Delete these files where they exist (a finished run's logs and map)."""
    for path in paths:
        if os.path.exists(path):
            os.remove(path)


def _scan_meta(msg):
    """The fields of a LaserScan the offline runs use (picklable)."""
    return SimpleNamespace(range_min=msg.range_min, range_max=msg.range_max, angle_min=msg.angle_min,
                           angle_increment=msg.angle_increment)


def realtime_cpu(seed: int, seconds: float, warmup: float = REALTIME_WARMUP_S) -> Dict[str, float]:
    """The node's CPU share (of one core) in a realtime run: the bridge paced to the wall
    clock, the node outside lockstep handling every scan as it comes, while the base
    drives a slow circle. Measured over ``seconds`` of wall time after ``warmup``.
    Returns {"cpu_share": of one core, "pose_rate_hz": poses per wall second}."""
    pf = NodeProcess("localization", "particle_filter_node", {"use_sim_time": True, "lockstep": False})
    poses: List[int] = []
    try:
        with ros_node(DRIVER) as (node, executor), bridge(seed=seed, mode="realtime",
                                                         camera_rate_hz=1.0) as proc:
            node.create_subscription(PoseWithCovarianceStamped, "/localization/pose",
                                     lambda m: poses.append(ns_of(m.header.stamp)), RELIABLE)
            cmd = node.create_publisher(TwistStamped, "/cmd_vel", RELIABLE)
            start = time.monotonic()
            mark = None
            while time.monotonic() - start < warmup + seconds:
                msg = TwistStamped()
                msg.header.frame_id = "base_link"
                msg.twist.linear.x, msg.twist.angular.z = REALTIME_COMMAND
                cmd.publish(msg)
                end = time.monotonic() + REALTIME_PERIOD_S
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=max(0.0, end - time.monotonic()))
                if mark is None and time.monotonic() - start >= warmup:
                    mark = (cpu_seconds(pf.pid), time.monotonic(), len(poses))
                if not proc.alive():
                    raise RuntimeError(f"bridge exited:\n{proc.log()[-LOG_TAIL:]}")
            cpu, wall = cpu_seconds(pf.pid) - mark[0], time.monotonic() - mark[1]
            rate = (len(poses) - mark[2]) / wall
        _remove(proc.log_path, proc.map_path)
    finally:
        pf.stop(PF_STOP_TIMEOUT_S)
    _remove(pf.log_path)
    return {"cpu_share": cpu / wall, "pose_rate_hz": rate}


def _corrupt(pub, stamp_ns: int, true_pose: np.ndarray) -> Dict[str, object]:
    """Publish /initialpose 0.5 m to the robot's left and 20 degrees off, stamped for the
    next instant so the node applies it in stamp order. Returns what the offline replay
    applies: {"stamp_ns", "mean" (x, y, yaw), "cov" (3 x 3)}."""
    x, y, yaw = true_pose
    d, a = CORRUPTION
    bad = np.array([x - d * math.sin(yaw), y + d * math.cos(yaw), yaw + a])
    at = stamp_ns + CORRUPT_DELAY_NS
    msg = PoseWithCovarianceStamped()
    msg.header.stamp, msg.header.frame_id = time_of(at), "map"
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(bad[0]), float(bad[1])
    _, _, msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = quaternion_of_yaw(float(bad[2]))
    msg.pose.covariance = pose_covariance_6x6(np.diag(np.square(CORRUPT_STD)))
    pub.publish(msg)
    return {"stamp_ns": at, "mean": bad, "cov": np.diag(np.square(CORRUPT_STD))}


def _dead_reckoning(cfg: LocalizerConfig, use_gyro: bool) -> LocalizerConfig:
    """``cfg`` as dead reckoning: no scans, one particle, no spread, no motion noise at all."""
    no_noise = MotionNoise(**{f.name: 0.0 for f in dataclasses.fields(MotionNoise)})
    return dataclasses.replace(cfg, use_scans=False, use_gyro=use_gyro, n_particles=1,
                               initial_std=(0.0, 0.0, 0.0), motion=no_noise)


def _offline(cfg: LocalizerConfig, world: WorldMap, inputs: List[tuple], p: dict,
             corrupted: Dict[str, object]) -> np.ndarray:
    """The filter core with ``cfg`` on the recorded ``inputs`` in ``world`` (the corruption
    applied as the node got it); ``p``: the node's parameters (wheel joints and geometry).
    Returns rows (stamp ns, x, y, yaw) of every pose it outputs."""
    loc = Localizer(cfg, world)
    if corrupted:
        loc.add_initial_pose(corrupted["stamp_ns"], corrupted["mean"], corrupted["cov"])
    names = None
    for kind, stamp, data in inputs:
        if kind == "imu":
            loc.add_gyro(stamp, data[0])
            if all(math.isfinite(a) for a in data[1]):
                loc.add_accel(stamp, data[1])
        elif kind == "joints":
            if names is None:
                names = [list(data.name).index(n) for n in p["wheel_joints"]]
            v, w = wheel_velocity([data.velocity[i] for i in names], p["wheel_radius"], p["wheel_track"])
            loc.add_wheels(stamp, v, w)
        else:
            ranges, msg = data
            loc.add_scan(stamp, *scan_arrays(ranges, msg.angle_min, msg.angle_increment,
                                             msg.range_min, msg.range_max))
    return np.array([(o.stamp_ns, *o.estimate.mean) for o in loc.process_until(None)])


# ---------------------------------------------------------------------- figures
def stalled_seconds(inputs: List[tuple], truth: Dict[int, np.ndarray], p: dict) -> float:
    """Sim seconds in which the wheels said the base drives (> STALL_WHEEL_SPEED) while the
    true base moved slower than STALL_TRUE_SPEED (ground truth over 0.1 s)."""
    stamps = np.array(sorted(truth))
    pos = np.array([truth[k][:2] for k in stamps])
    joints = [(stamp, data) for kind, stamp, data in inputs if kind == "joints"]
    if not joints or len(stamps) < 2:
        return 0.0
    idx = [list(joints[0][1].name).index(n) for n in p["wheel_joints"]]
    stalled, last = 0.0, None
    for stamp, data in joints:
        v, _ = wheel_velocity([data.velocity[i] for i in idx], p["wheel_radius"], p["wheel_track"])
        k = int(np.searchsorted(stamps, stamp))
        k0 = int(np.searchsorted(stamps, stamp - NS_PER_S // 10))
        if last is not None and 0 < k < len(stamps) and k0 < k:
            speed = np.linalg.norm(pos[k] - pos[k0]) / ((stamps[k] - stamps[k0]) / NS_PER_S)
            if abs(v) > STALL_WHEEL_SPEED and speed < STALL_TRUE_SPEED:
                stalled += (stamp - last) / NS_PER_S
        last = stamp
    return stalled


def outside_room(est: np.ndarray, world: WorldMap) -> float:
    """Farthest (m) any estimate's position lies outside the room's inner wall faces."""
    if not len(est):
        return 0.0
    dx = np.maximum(np.maximum(world.x_min - est[:, 1], est[:, 1] - world.x_max), 0.0)
    dy = np.maximum(np.maximum(world.y_min - est[:, 2], est[:, 2] - world.y_max), 0.0)
    return float(np.max(np.hypot(dx, dy)))


def error_series(est: np.ndarray, truth: Dict[int, np.ndarray]):
    """Estimates (rows stamp ns, x, y, yaw) against the truth at the same stamps: (sim s,
    position error m, absolute heading error rad) of those with a true pose."""
    rows = [(int(r[0]), r[1:]) for r in est if int(r[0]) in truth]
    t = np.array([s for s, _ in rows]) / NS_PER_S
    e = np.array([p for _, p in rows])
    g = np.array([truth[s] for s, _ in rows])
    pos = np.hypot(e[:, 0] - g[:, 0], e[:, 1] - g[:, 1])
    yaw = np.abs(np.arctan2(np.sin(e[:, 2] - g[:, 2]), np.cos(e[:, 2] - g[:, 2])))
    return t, pos, yaw


def figures(pos: np.ndarray, yaw: np.ndarray) -> Dict[str, float]:
    """Position (m) and heading (rad) errors -> RMSE, p99, max (heading in degrees)."""
    return {"n": int(len(pos)), "pos_rmse": float(np.sqrt(np.mean(pos ** 2))),
            "pos_p99": float(np.percentile(pos, 99)), "pos_max": float(pos.max()),
            "yaw_rmse_deg": math.degrees(float(np.sqrt(np.mean(yaw ** 2)))),
            "yaw_max_deg": math.degrees(float(yaw.max()))}


def errors(est: np.ndarray, truth: Dict[int, np.ndarray], after_ns=None) -> Dict[str, object]:
    """Error figures over the estimates; with a corruption, only the estimates before it
    (the recovery is judged on its own)."""
    if after_ns is not None:
        est = est[est[:, 0] < after_ns]
    _, pos, yaw = error_series(est, truth)
    return {**figures(pos, yaw), "pos_sq_sum": float(np.sum(pos ** 2)), "yaw_sq_sum": float(np.sum(yaw ** 2)),
            "_pos": pos, "_yaw": yaw}


def recovery_time(est: np.ndarray, truth: Dict[int, np.ndarray], at_ns: int) -> float:
    """Sim seconds from the corruption until the error is under RECOVERY_TOL and stays
    there to the end of the RECOVERY_TARGET_S window (inf: still over at its end)."""
    window = (est[:, 0] >= at_ns) & (est[:, 0] <= at_ns + RECOVERY_TARGET_S * NS_PER_S)
    t, pos, _ = error_series(est[window], truth)
    bad = np.nonzero(pos >= RECOVERY_TOL)[0]
    if len(bad) == 0:
        return 0.0
    if bad[-1] == len(pos) - 1:
        return math.inf
    return float(t[bad[-1] + 1] - at_ns / NS_PER_S)


def pooled(results: List[dict], name: str) -> Dict[str, float]:
    """Figures of estimate ``name`` over every world's errors together."""
    return figures(np.concatenate([r[name]["_pos"] for r in results]),
                   np.concatenate([r[name]["_yaw"] for r in results]))


def row(label: str, f: Dict[str, float]) -> str:
    """One report line of figures ``f`` (m and degrees shown as cm and degrees)."""
    return (f"  {label:<9} pos RMSE {100 * f['pos_rmse']:6.2f} cm  p99 {100 * f['pos_p99']:6.2f} cm  "
            f"max {100 * f['pos_max']:6.2f} cm | yaw RMSE {f['yaw_rmse_deg']:5.2f} deg  "
            f"max {f['yaw_max_deg']:6.2f} deg  (n={f['n']})")


def plot(result: dict, path: Path) -> None:
    """Trajectories in the map and position error over time of one world's result."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    spec, truth, series = result["_spec"], result["_truth"], result["_series"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.5))
    for cube in spec.cubes:
        ax.add_patch(plt.Rectangle((cube.pose.x - 0.2, cube.pose.y - 0.2), 0.4, 0.4,
                                   angle=math.degrees(cube.pose.yaw), rotation_point="center",
                                   color="0.7", label="cube (mapped)" if cube is spec.cubes[0] else None))
    t = np.array(sorted(truth))
    g = np.array([truth[k] for k in t])
    tb = spec.table
    ax.add_patch(plt.Rectangle((tb.x - 0.75, tb.y - 0.4), 1.5, 0.8, angle=math.degrees(tb.yaw),
                               rotation_point="center", color="tan", label="table"))
    ax.plot(g[:, 0], g[:, 1], "k-", lw=2.5, label="ground truth")
    styles = {"node": ("tab:blue", "particle filter"), "odometry": ("tab:orange", "wheel odometry"),
              "seed_model": ("tab:red", "seed report model")}
    for name, (color, label) in styles.items():
        s = series[name]
        ax.plot(s[:, 1], s[:, 2], color=color, lw=1.2, label=label)
        tt, pos, _ = error_series(s, truth)
        bx.plot(tt, 100 * pos, color=color, lw=1.0, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"seed {result['seed']}: trajectories in map")
    ax.legend(fontsize=8)
    bx.axhline(100 * TARGETS["pos_max"], color="0.5", ls="--", lw=0.8, label="max target 10 cm")
    bx.set_yscale("log")
    bx.set_xlabel("sim time (s)")
    bx.set_ylabel("position error (cm)")
    bx.set_title("position error over time")
    bx.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)


def parse_args(argv: Optional[List[str]] = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--worlds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=100)
    ap.add_argument("--recovery-worlds", type=int, default=3,
                    help="extra worlds with a corruption (not pooled into the accuracy figures)")
    ap.add_argument("--recovery-seed", type=int, default=200)
    ap.add_argument("--blocked-seeds", type=int, nargs="*", default=[300, 301],
                    help="worlds driven once per blocked kind (not pooled into the accuracy figures)")
    ap.add_argument("--blocked-kinds", nargs="*", default=list(BLOCKED_KINDS), choices=BLOCKED_KINDS)
    ap.add_argument("--corrupt-at", type=float, default=15.0, help="sim s into the drive")
    ap.add_argument("--cpu-seconds", type=float, default=20.0, help="wall s of the realtime CPU run (0: none)")
    ap.add_argument("--plot", action="store_true", help=f"write {benchlib.shown_path(PLOT_PATH)}")
    args = ap.parse_args(argv)
    benchlib.require_at_least(ap, args, 0, "worlds")
    benchlib.require_at_least(ap, args, 0, "recovery_worlds")
    benchlib.require_at_least(ap, args, 0, "cpu_seconds")  # 0: no realtime CPU run
    if args.recovery_worlds:
        benchlib.require_positive(ap, args, "corrupt_at")
    return args


def report_world(r: dict, names) -> None:
    """Print one world's estimates (and its recovery or blocked-drive figures)."""
    for name in names:
        print(row(name, r[name]), flush=True)
    if r.get("after_recovery"):
        print(row("node,after", r["after_recovery"]) + "  <- from the end of the recovery window on", flush=True)
    if r.get("kind"):
        out = ", ".join(f"{name} {100 * r['outside_m'][name]:.1f} cm" for name in names)
        print(f"  base stalled {r['stalled_s']:.1f} s with the wheels turning; farthest outside the room: {out}",
              flush=True)


def main(argv: Optional[List[str]] = None) -> int:
    opts = parse_args(argv)
    use_own_domain()
    print(f"localization benchmark: {opts.worlds} worlds from seed {opts.first_seed}, "
          f"{opts.recovery_worlds} recovery worlds from seed {opts.recovery_seed}, blocked drives "
          f"{'/'.join(opts.blocked_kinds)} in seeds {opts.blocked_seeds}; ROS_DOMAIN_ID="
          f"{os.environ.get('ROS_DOMAIN_ID')}; {benchlib.machine_line()}", flush=True)
    params = node_parameters()
    results, recoveries, blocked = [], [], []
    runs = [(opts.first_seed + k, 0.0, "") for k in range(opts.worlds)]
    runs += [(opts.recovery_seed + k, opts.corrupt_at, "") for k in range(opts.recovery_worlds)]
    runs += [(seed, 0.0, kind) for seed in opts.blocked_seeds for kind in opts.blocked_kinds]
    for k, (seed, corrupt, kind) in enumerate(runs):
        r = run_world(seed, corrupt, params, kind)
        (blocked if kind else recoveries if corrupt else results).append(r)
        extra = f", recovered in {r['recovery_s']:.1f} s" if "recovery_s" in r else ""
        label = f"seed {seed}" + (f" ({kind} press)" if kind else "")
        benchlib.progress(k + 1, len(runs), f"{label}: {r['sim_s']:.0f} sim s in {r['wall_s']:.0f} wall s, "
                          f"legs {r['legs_done']}/{r['legs']}, node CPU {100 * r['cpu_per_sim_s']:.1f} % of a core, "
                          f"replay max diff {r['replay_max_diff']:.1e}{extra}")
        report_world(r, BLOCKED_ESTIMATES if kind else ESTIMATES)
    total: Dict[str, object] = {}
    checks: Dict[str, bool] = {}
    if results:
        print("\nall worlds (every estimate pooled):")
        total.update({name: pooled(results, name) for name in ("node", "replay", *ESTIMATES[1:])})
        for name in ESTIMATES:
            print(row(name, total[name]))
        node = total["node"]
        for name in ("odometry", "seed_model"):
            print(f"  gain over {name}: position RMSE x{total[name]['pos_rmse'] / node['pos_rmse']:.1f}, "
                  f"max x{total[name]['pos_max'] / node['pos_max']:.1f}, "
                  f"heading RMSE x{total[name]['yaw_rmse_deg'] / node['yaw_rmse_deg']:.1f}")
        checks.update({f"{k} <= {v}": node[k] <= v for k, v in TARGETS.items()})
    if blocked:
        print("\nblocked drives (every estimate pooled):")
        total["blocked"] = {name: pooled(blocked, name) for name in BLOCKED_ESTIMATES}
        for name in BLOCKED_ESTIMATES:
            print(row(name, total["blocked"][name]))
        node = total["blocked"]["node"]
        checks.update({f"blocked drives: {k} <= {v}": node[k] <= v for k, v in TARGETS.items()})
        inside = max(r["outside_m"]["node"] for r in blocked)
        checks["blocked drives: the estimate stays inside the room"] = inside == 0.0
        checks[f"blocked drives: the base really stalls (>= {MIN_STALLED_S:g} s in each)"] = \
            min(r["stalled_s"] for r in blocked) >= MIN_STALLED_S
    everything = results + recoveries + blocked
    replay_ok = all(r["replay_count_equal"] and r["replay_max_diff"] <= REPLAY_TOL for r in everything)
    checks[f"offline replay equals the live node (within {REPLAY_TOL:g}: quaternion rounding)"] = replay_ok
    rec = [r["recovery_s"] for r in recoveries]
    if rec:
        checks[f"recovery under {RECOVERY_TOL * 100:.0f} cm within {RECOVERY_TARGET_S:.0f} s"] = \
            max(rec) <= RECOVERY_TARGET_S
        print(f"  recovery after a 0.5 m / 20 deg corruption: {', '.join(f'{s:.1f}' for s in rec)} s")
    cpu = max(r["cpu_per_sim_s"] for r in everything)
    print(f"  node CPU in lockstep (per sim second, 100 acks/s included): max {100 * cpu:.1f} % of one core")
    if opts.cpu_seconds > 0:
        rt = realtime_cpu(opts.first_seed, opts.cpu_seconds)
        print(f"  node CPU in realtime (bridge at 1x, no lockstep): {100 * rt['cpu_share']:.1f} % of one core, "
              f"poses at {rt['pose_rate_hz']:.1f} Hz (scan rate 20 Hz)")
        checks[f"realtime node CPU <= {100 * CPU_TARGET:.0f} % of a core"] = rt["cpu_share"] <= CPU_TARGET
        checks[f"realtime node keeps up with the scan rate (>= {POSE_RATE_TARGET_HZ:g} Hz)"] = \
            rt["pose_rate_hz"] >= POSE_RATE_TARGET_HZ
        total["realtime"] = rt
    benchlib.print_checks(checks)
    if opts.plot and results:
        plot(results[0], PLOT_PATH)
        print(f"plot: {benchlib.shown_path(PLOT_PATH)}")
    path = benchlib.write_results(RESULTS_NAME, {
        "args": vars(opts), "machine": benchlib.machine(), "total": total, "checks": checks,
        "worlds": [{k: (v if not isinstance(v, dict) else {a: b for a, b in v.items() if not a.startswith("_")})
                    for k, v in r.items() if not k.startswith("_")} for r in everything]})
    print(f"results written to {benchlib.shown_path(path)}")
    print(benchlib.summary(checks))
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
