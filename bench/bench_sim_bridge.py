#!/usr/bin/env python3
"""Benchmark of sim_bridge in lockstep mode with no participants (runs as fast as it can).

Measures, for the same sim duration and seed:

* the real executable's real-time factor (sim s / wall s), timed from its "world seed" log
  line to its "finished at" log line as they arrive on the pipe;
* the bare PyBullet loop: the node's schedule (100 Hz control instants, sensors at their
  default rates) driven in-process through ``sim_bridge.core.sim.Simulation``, no ROS;
* the cost split of that loop (physics, camera, lidar, other sensor reads) plus a
  "publishing" share estimated as bridge wall minus bare wall.

Bare and bridge runs alternate (bare, bridge, bare, bridge, ...) so the ratio is measured
under the same machine load; the medians are compared. Exit code 0 when every target is
met, 1 when one is missed, 2 when a run failed.

Both sides send no motion command: the node, hearing no /cmd_vel, brakes the base
(``set_base_velocity(0, 0)``) at every instant, and the bare loop does the same.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Callable, Dict, List, Optional, Tuple

import benchlib
from benchlib import BridgeResult, Figure, run_bridge
from sim_bridge.core import robot_model as rm
from sim_bridge.core.lockstep import control_instant_step, rate_divisor
from sim_bridge.core.sim import Simulation
from navgrasp_common.core.world_gen import generate_world
from sim_bridge.parameters import PARAMS

RESULTS_NAME = "bench_sim_bridge"

DEFAULT_DURATION_S = 20.0
DEFAULT_SEED = 0
DEFAULT_REPEATS = 2

TARGET_MIN_RTF = 3.0  # sim s per wall s of the bridge alone
TARGET_MAX_RATIO = 1.25  # bridge wall / bare-loop wall

NS_PER_S = 1_000_000_000
EXIT_TARGET_MISSED = 1
EXIT_RUN_FAILED = 2

# bare-loop categories, in the order the node reads its sensors
PHYSICS, CAMERA, LIDAR, OTHER = "physics", "camera", "lidar", "other_sensors"
CATEGORIES = (PHYSICS, CAMERA, LIDAR, OTHER)
SENSORS = ("camera", "scan", "imu", "joint_states", "touch", "ground_truth", "target_pose", "diagnostics")


# ---------------------------------------------------------------------- schedule
@dataclass(frozen=True)
class Schedule:
    """Control rate, physics rate and every-n-th-instant divisors of the node's sensors."""

    control_hz: int
    physics_hz: int
    every: Dict[str, int]
    arm_pose: Dict[str, float]

    def due(self, name: str, instant: int) -> bool:
        return instant % self.every[name] == 0

    def now_ns(self, step_count: int) -> int:
        """Sim time as the node computes it from the physics step count."""
        return step_count * NS_PER_S // self.physics_hz


def node_schedule(physics_hz: int) -> Schedule:
    """The schedule of the bridge with its default parameters."""
    p = PARAMS.defaults()
    control_hz = int(p["control_rate_hz"])
    every = {n: rate_divisor(control_hz, p[f"{n}_rate_hz"]) for n in SENSORS}
    arm = dict(zip(rm.TRAJECTORY_JOINTS, (float(v) for v in p["initial_arm"])))  # stowed
    return Schedule(control_hz, physics_hz, every, arm)


# ---------------------------------------------------------------------- bare loop
@dataclass
class BareResult:
    wall_s: float
    sim_s: float
    instants: int
    split_s: Dict[str, float] = field(default_factory=dict)


class Timers:
    """Accumulated wall seconds per category."""

    def __init__(self) -> None:
        self.total = {c: 0.0 for c in CATEGORIES}

    def run(self, category: str, fn: Callable, *args):
        t0 = time.perf_counter()
        out = fn(*args)
        self.total[category] += time.perf_counter() - t0
        return out


def read_sensors(sim: Simulation, sched: Schedule, instant: int, t: Timers) -> None:
    """What the node reads from the core at one instant (same calls, same order)."""
    if sched.due("imu", instant):
        t.run(OTHER, sim.imu)
    if sched.due("joint_states", instant):
        t.run(OTHER, sim.joint_states)
    if sched.due("scan", instant):
        t.run(LIDAR, sim.lidar)
    if sched.due("camera", instant):
        t.run(CAMERA, sim.camera)
    if sched.due("touch", instant):
        t.run(OTHER, sim.touch)
    if sched.due("ground_truth", instant):
        t.run(OTHER, sim.base_pose)
        t.run(OTHER, sim.base_twist)
    if sched.due("target_pose", instant):
        t.run(OTHER, sim.body_pose, sim.target_id)
    if sched.due("diagnostics", instant):
        t.run(OTHER, sim.reset_effort_peaks)


def run_bare(duration_s: float, seed: int) -> BareResult:
    """The node's loop without ROS; world build excluded from the timing."""
    sim = Simulation()
    try:
        sched = node_schedule(int(sim.cfg.physics.rate_hz))
        sim.build(generate_world(seed), arm_pose=sched.arm_pose)
        end_ns = int(duration_s * NS_PER_S)
        timers = Timers()
        instant = 0
        t0 = time.perf_counter()
        while sched.now_ns(sim.step_count) < end_ns:
            timers.run(OTHER, sim.set_base_velocity, 0.0, 0.0)  # no command: brake, as the node
            instant += 1
            target = control_instant_step(instant, sched.physics_hz, sched.control_hz)
            timers.run(PHYSICS, sim.step, target - sim.step_count)
            read_sensors(sim, sched, instant, timers)
        wall = time.perf_counter() - t0
        return BareResult(wall, sched.now_ns(sim.step_count) / NS_PER_S, instant, timers.total)
    finally:
        sim.close()


# ---------------------------------------------------------------------- report
def median_bare_split(bares: List[BareResult]) -> BareResult:
    """The bare run whose wall time is the (lower) median, for a consistent split."""
    ordered = sorted(bares, key=lambda b: b.wall_s)
    return ordered[(len(ordered) - 1) // 2]


def figures(bares: List[BareResult], bridges: List[BridgeResult]) -> List[Figure]:
    """Medians of the runs against the targets, and the bridge's wall time split into shares."""
    bare_wall = statistics.median(b.wall_s for b in bares)
    bridge_wall = statistics.median(b.wall_s for b in bridges)
    sim_s = statistics.median(b.sim_s for b in bridges)
    rtf = sim_s / bridge_wall
    ratio = bridge_wall / bare_wall
    out = [Figure("bridge real-time factor", rtf, "x", f">= {TARGET_MIN_RTF}", rtf >= TARGET_MIN_RTF),
           Figure("bridge wall / bare wall", ratio, "x", f"<= {TARGET_MAX_RATIO}",
                  ratio <= TARGET_MAX_RATIO),
           Figure("bridge wall (median)", bridge_wall, "s"),
           Figure("bare loop wall (median)", bare_wall, "s"),
           Figure("bare loop real-time factor", bares[0].sim_s / bare_wall, "x")]
    split = median_bare_split(bares)
    # the split's run is scaled to the median bare wall so that the shares add up
    scale = bare_wall / split.wall_s
    parts = {c: split.split_s[c] * scale for c in CATEGORIES}
    parts["loop_overhead"] = bare_wall - sum(parts.values())
    parts["publishing (bridge - bare)"] = bridge_wall - bare_wall
    for name, secs in parts.items():
        out.append(Figure(f"share {name}", 100.0 * secs / bridge_wall, "% of bridge wall"))
    return out


# ---------------------------------------------------------------------- main
def parse_args(argv: Optional[List[str]] = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--duration", type=float, default=DEFAULT_DURATION_S,
                    help=f"sim seconds per run (default {DEFAULT_DURATION_S})")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help="world seed")
    ap.add_argument("--repeats", type=int, default=DEFAULT_REPEATS,
                    help=f"bare/bridge pairs, alternated (default {DEFAULT_REPEATS})")
    args = ap.parse_args(argv)
    benchlib.require_positive(ap, args, "duration", "repeats")
    return args


def alternate(args: argparse.Namespace) -> Tuple[List[BareResult], List[BridgeResult]]:
    """bare, bridge, bare, bridge, ...; one progress line per run."""
    bares: List[BareResult] = []
    bridges: List[BridgeResult] = []
    total = 2 * args.repeats
    for i in range(args.repeats):
        b = run_bare(args.duration, args.seed)
        bares.append(b)
        benchlib.progress(2 * i + 1, total, f"bare   {b.sim_s:.2f} sim s in {b.wall_s:.2f} wall s "
                          f"(RTF {b.sim_s / b.wall_s:.2f})")
        r = run_bridge(args.duration, args.seed)
        bridges.append(r)
        stamp = f", log stamps {r.wall_logstamp_s:.2f} s" if r.wall_logstamp_s is not None else ""
        benchlib.progress(2 * i + 2, total, f"bridge {r.sim_s:.2f} sim s in {r.wall_s:.2f} wall s "
                          f"(RTF {r.rtf:.2f}{stamp})")
    return bares, bridges


def main(argv: Optional[List[str]] = None) -> int:
    args = parse_args(argv)
    print(f"sim_bridge benchmark: lockstep, no participants, {args.duration} sim s, "
          f"seed {args.seed}, {args.repeats} repeat(s); ROS_DOMAIN_ID="
          f"{os.environ.get('ROS_DOMAIN_ID', '(unset)')}; {benchlib.machine_line()}", flush=True)
    try:
        bares, bridges = alternate(args)
    except RuntimeError as exc:
        print(f"benchmark run failed: {exc}", file=sys.stderr)
        return EXIT_RUN_FAILED
    figs = figures(bares, bridges)
    benchlib.print_figures(figs)
    missed = benchlib.missed(figs)
    path = benchlib.write_results(RESULTS_NAME, {
        "args": vars(args), "machine": benchlib.machine(), "bare_runs": [asdict(b) for b in bares],
        "bridge_runs": [asdict(b) for b in bridges], "figures": [f.as_dict() for f in figs],
        "passed": not missed})
    print(f"\nresults written to {benchlib.shown_path(path)}")
    print("all targets met" if not missed else f"targets missed: {', '.join(missed)}")
    return EXIT_TARGET_MISSED if missed else 0


if __name__ == "__main__":
    sys.exit(main())
