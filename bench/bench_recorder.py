#!/usr/bin/env python3
"""Benchmark of recording: the bridge at default rates, with and without the recorder.

Alternates, in one run, (a) the bridge alone in lockstep and (b) the bridge with the
recorder as a lockstep participant recording every topic, and reports:

* the bridge's real-time factor in both, and the cost of recording as 1 - RTF_b / RTF_a
  (target <= 10 %), with the spread of that cost over the pairs;
* the bridge's own CPU time per sim second in both (start-up included, the same in
  both): what serving one more reader per topic costs the bridge (DDS delivery, acks)
  shows here;
* the recorder's CPU time (user + system, from /proc) per sim second and per wall second;
* messages dropped: each topic's count in the bag against what the bridge publishes at
  its rates for the sim duration (target 0).

Exit code 0 when the targets are met, 1 otherwise.
"""
from __future__ import annotations

import argparse
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import benchlib
import rclpy.serialization
from benchlib import PARTICIPANTS_MARK, BridgeResult, Figure, run_bridge
from navgrasp_bag.core.bagfile import read_messages, read_topics
from navgrasp_bag.recorder_node import message_class
from navgrasp_common.launch import NodeProcess
from sim_bridge.parameters import PARAMS as BRIDGE_PARAMS

RESULTS_NAME = "bench_recorder"
DEFAULT_DURATION_S = 15.0
DEFAULT_SEED = 0
DEFAULT_REPEATS = 6
TARGET_MAX_COST = 0.10  # fraction of the real-time factor
RECORDER_STOP_TIMEOUT_S = 60.0  # wall s for the recorder to close its bag after SIGTERM
GAP_FACTOR = 1.5  # a stamp gap longer than this many periods is a hole in a topic
RECORDER = "recorder"  # the recorder's lockstep participant name
# topic -> rate parameter of the bridge
RATE_OF = {"/clock": "control_rate_hz", "/imu": "imu_rate_hz", "/joint_states": "joint_states_rate_hz",
           "/scan": "scan_rate_hz", "/camera/color/image_raw": "camera_rate_hz",
           "/camera/depth/image_raw": "camera_rate_hz", "/camera/color/camera_info": "camera_rate_hz",
           "/camera/depth/camera_info": "camera_rate_hz", "/gripper/touch": "touch_rate_hz",
           "/ground_truth/odom": "ground_truth_rate_hz", "/ground_truth/target_pose": "target_pose_rate_hz",
           "/diagnostics": "diagnostics_rate_hz"}


def timed_bridge(duration: float, seed: int, params: Optional[Dict[str, object]] = None,
                 start_mark: str = benchlib.START_MARK) -> Tuple[BridgeResult, float]:
    """One bridge run and the CPU seconds it used."""
    cpu0 = benchlib.children_cpu_seconds()
    result = run_bridge(duration, seed, params, start_mark)
    return result, benchlib.children_cpu_seconds() - cpu0


def recorded_run(duration: float, seed: int) -> Dict[str, object]:
    """The bridge with the recorder in lockstep: its result, both CPU figures, the bag's
    per-topic counts, size and path."""
    out = Path(tempfile.mkdtemp(prefix="bench_rec_")) / "bag"
    rec = NodeProcess("navgrasp_bag", "recorder_node",
                      {"output": str(out), "lockstep": True, "use_sim_time": True},
                      env=benchlib.UNBUFFERED, log_path=str(out.parent / "recorder.log"))
    try:
        wall0 = time.perf_counter()
        # timed from the first step (the recorder has joined); joining is start-up, not recording
        bridge, bridge_cpu = timed_bridge(duration, seed, {"lockstep_participants": [RECORDER]},
                                          PARTICIPANTS_MARK)
        cpu = benchlib.cpu_seconds(rec.pid)
        wall = time.perf_counter() - wall0
    finally:
        rec.stop(RECORDER_STOP_TIMEOUT_S, signal.SIGTERM)
    counts = {t.name: t.count for t in read_topics(str(out)).values()}
    return {"bridge": bridge, "bridge_cpu_s": bridge_cpu, "recorder_cpu_s": cpu, "recorder_wall_s": wall,
            "counts": counts, "bag_bytes": sum(f.stat().st_size for f in out.iterdir()), "bag": str(out)}


def where_missing(bag: str, topic: str, rate_hz: float) -> str:
    """Where a topic's recorded header stamps have holes: before the first, between, or
    after the last (to tell a join race from an overflow)."""
    stamps = []
    for m in read_messages(bag, [topic]):
        msg = rclpy.serialization.deserialize_message(m.data, message_class(m.type))
        stamp = getattr(msg, "header", None)
        stamp = stamp.stamp if stamp is not None else msg.clock
        stamps.append(stamp.sec + stamp.nanosec * 1e-9)
    if not stamps:
        return "nothing recorded"
    gaps = [f"{a:.3f}-{b:.3f} s" for a, b in zip(stamps, stamps[1:]) if b - a > GAP_FACTOR / rate_hz]
    return f"first {stamps[0]:.3f} s, last {stamps[-1]:.3f} s, gaps: {', '.join(gaps) or 'none'}"


def dropped(counts: Dict[str, int], duration: float) -> Dict[str, int]:
    """Per topic with a wrong count: messages the bridge published at its default rates
    over ``duration`` sim s minus those in the bag."""
    p = BRIDGE_PARAMS.defaults()
    missing = {}
    for topic, rate_param in RATE_OF.items():
        want = int(round(duration * p[rate_param]))
        if counts.get(topic, 0) != want:
            missing[topic] = want - counts.get(topic, 0)
    return missing


def figures(args: argparse.Namespace, alone: List[BridgeResult], alone_cpu: List[float],
            recorded: List[Dict[str, object]], n_dropped: int) -> List[Figure]:
    """Medians over the pairs (bridge alone, bridge recorded) against the targets."""
    rtf_a = statistics.median(a.rtf for a in alone)
    rtf_b = statistics.median(r["bridge"].rtf for r in recorded)
    cost = 1.0 - rtf_b / rtf_a
    pair_costs = sorted(1.0 - r["bridge"].rtf / a.rtf for a, r in zip(alone, recorded))
    spread = (pair_costs[0], statistics.median(pair_costs), pair_costs[-1])
    cpu_a = statistics.median(alone_cpu) / args.duration
    cpu_b = statistics.median(r["bridge_cpu_s"] for r in recorded) / args.duration
    cpu = statistics.median(r["recorder_cpu_s"] for r in recorded)
    rec_wall = statistics.median(r["recorder_wall_s"] for r in recorded)
    return [
        Figure("bridge RTF alone", rtf_a, "x"),
        Figure("bridge RTF with recorder", rtf_b, "x"),
        Figure("recording cost (1 - RTF ratio)", 100 * cost, "%", f"<= {100 * TARGET_MAX_COST:.0f} %",
               cost <= TARGET_MAX_COST, decimals=1),
        Figure("  per pair: min / median / max", 100 * spread[1], "%",
               text=" / ".join(f"{100 * c:.1f}" for c in spread)),
        Figure("bridge CPU per sim s, alone", cpu_a, "s"),
        Figure("bridge CPU per sim s, recorded", cpu_b, "s",
               text=f"{cpu_b:.3f} ({100 * (cpu_b / cpu_a - 1):+.0f} %)"),
        Figure("recorder CPU per sim second", cpu / args.duration, "s"),
        Figure("recorder CPU per wall second", cpu / rec_wall, "core", decimals=2),
        Figure("messages dropped", n_dropped, "", "0", n_dropped == 0, text=f"{n_dropped}"),
    ]


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, help="sim seconds per run")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED)
    ap.add_argument("--repeats", type=int, default=DEFAULT_REPEATS, help="alone/recorded pairs, alternated")
    args = ap.parse_args(argv)
    benchlib.require_positive(ap, args, "duration", "repeats")
    print(f"recorder benchmark: {args.duration} sim s, seed {args.seed}, {args.repeats} pair(s); "
          f"{benchlib.machine_line()}", flush=True)
    alone, alone_cpu, recorded = [], [], []
    for k in range(args.repeats):
        a, a_cpu = timed_bridge(args.duration, args.seed)
        alone.append(a)
        alone_cpu.append(a_cpu)
        benchlib.progress(2 * k + 1, 2 * args.repeats, f"bridge alone     RTF {a.rtf:.2f}")
        r = recorded_run(args.duration, args.seed)
        recorded.append(r)
        benchlib.progress(2 * k + 2, 2 * args.repeats, f"bridge + recorder RTF {r['bridge'].rtf:.2f}, "
                          f"recorder CPU {r['recorder_cpu_s']:.2f} s, bag {r['bag_bytes'] / 2**20:.1f} MiB")
    drops = [dropped(r["counts"], args.duration) for r in recorded]
    n_dropped = sum(abs(v) for d in drops for v in d.values())
    figs = figures(args, alone, alone_cpu, recorded, n_dropped)
    benchlib.print_figures(figs)
    if n_dropped:
        print("dropped per run:", drops)
        p = BRIDGE_PARAMS.defaults()
        for r, d in zip(recorded, drops):
            for topic in d:
                print(f"  {topic} in {r['bag']}: {where_missing(r['bag'], topic, p[RATE_OF[topic]])}")
    missed = benchlib.missed(figs)
    path = benchlib.write_results(RESULTS_NAME, {
        "args": vars(args), "machine": benchlib.machine(), "figures": [f.as_dict() for f in figs],
        "drops": drops, "counts": [r["counts"] for r in recorded], "passed": not missed})
    print(f"\nresults written to {benchlib.shown_path(path)}")
    print("all targets met" if not missed else f"targets missed: {', '.join(missed)}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
