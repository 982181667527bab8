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
import json
import os
import resource
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Tuple

from bench_sim_bridge import PARTICIPANTS_MARK, ROOT, BridgeResult, bridge_env, run_bridge
from navgrasp_bag.core.bagfile import read_topics
from sim_bridge.params import load_defaults

RECORDER_EXE = ROOT / "ros_ws" / "install" / "navgrasp_bag" / "lib" / "navgrasp_bag" / "recorder_node"
RESULTS_PATH = ROOT / "results" / "bench_recorder.json"
TARGET_MAX_COST = 0.10  # fraction of the real-time factor
CLK_TCK = os.sysconf("SC_CLK_TCK")
# topic -> rate parameter of the bridge (None: the control rate)
RATE_OF = {"/clock": "control_rate_hz", "/imu": "imu_rate_hz", "/joint_states": "joint_states_rate_hz",
           "/scan": "scan_rate_hz", "/camera/color/image_raw": "camera_rate_hz",
           "/camera/depth/image_raw": "camera_rate_hz", "/camera/color/camera_info": "camera_rate_hz",
           "/camera/depth/camera_info": "camera_rate_hz", "/gripper/touch": "touch_rate_hz",
           "/ground_truth/odom": "ground_truth_rate_hz", "/ground_truth/target_pose": "target_pose_rate_hz",
           "/diagnostics": "diagnostics_rate_hz"}


def children_cpu_seconds() -> float:
    """CPU (user + system) of the waited-for child processes so far: around one bridge
    run, while the recorder is still running, that is the bridge's."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed_bridge(duration: float, seed: int, *args) -> Tuple[BridgeResult, float]:
    """One bridge run and the CPU seconds it used."""
    cpu0 = children_cpu_seconds()
    result = run_bridge(duration, seed, *args)
    return result, children_cpu_seconds() - cpu0


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK  # utime + stime


def recorded_run(duration: float, seed: int) -> Dict[str, object]:
    out = Path(tempfile.mkdtemp(prefix="bench_rec_")) / "bag"
    rec = subprocess.Popen([str(RECORDER_EXE), "--ros-args", "-p", f"output:={out}", "-p", "lockstep:=true",
                            "-p", "use_sim_time:=true"], env=bridge_env(),
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wall0 = time.perf_counter()
        # timed from the first step (the recorder has joined); joining is start-up, not recording
        bridge, bridge_cpu = timed_bridge(duration, seed, ["lockstep_participants:=[recorder]"],
                                          PARTICIPANTS_MARK)
        cpu = cpu_seconds(rec.pid)
        wall = time.perf_counter() - wall0
    finally:
        rec.send_signal(signal.SIGTERM)
        rec.wait(60)
    counts = {t.name: t.count for t in read_topics(str(out)).values()}
    return {"bridge": bridge, "bridge_cpu_s": bridge_cpu, "recorder_cpu_s": cpu, "recorder_wall_s": wall, "counts": counts,
            "bag_bytes": sum(f.stat().st_size for f in out.iterdir()), "bag": str(out)}


def where_missing(bag: str, topic: str, rate_hz: float) -> str:
    """Where a topic's recorded header stamps have holes: before the first, between, or
    after the last (to tell a join race from an overflow)."""
    import rclpy.serialization
    from navgrasp_bag.core.bagfile import read_messages
    from navgrasp_bag.recorder_node import message_class
    stamps = []
    for m in read_messages(bag, [topic]):
        msg = rclpy.serialization.deserialize_message(m.data, message_class(m.type))
        stamp = getattr(msg, "header", None)
        stamp = stamp.stamp if stamp is not None else msg.clock
        stamps.append(stamp.sec + stamp.nanosec * 1e-9)
    if not stamps:
        return "nothing recorded"
    gaps = [f"{a:.3f}-{b:.3f} s" for a, b in zip(stamps, stamps[1:]) if b - a > 1.5 / rate_hz]
    return f"first {stamps[0]:.3f} s, last {stamps[-1]:.3f} s, gaps: {', '.join(gaps) or 'none'}"


def dropped(counts: Dict[str, int], duration: float) -> Dict[str, int]:
    p = load_defaults("sim_bridge", "sim_bridge.yaml", "sim_bridge")
    missing = {}
    for topic, rate_param in RATE_OF.items():
        want = int(round(duration * p[rate_param]))
        if counts.get(topic, 0) != want:
            missing[topic] = want - counts.get(topic, 0)
    return missing


def main(argv: List[str] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=15.0, help="sim seconds per run")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=6, help="alone/recorded pairs, alternated")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.duration <= 0:
        ap.error("--repeats must be >= 1 and --duration > 0")
    alone, alone_cpu, recorded = [], [], []
    for k in range(args.repeats):
        a, a_cpu = timed_bridge(args.duration, args.seed)
        alone.append(a)
        alone_cpu.append(a_cpu)
        print(f"[{2 * k + 1}/{2 * args.repeats}] bridge alone     RTF {a.rtf:.2f}", flush=True)
        r = recorded_run(args.duration, args.seed)
        recorded.append(r)
        b = r["bridge"]
        print(f"[{2 * k + 2}/{2 * args.repeats}] bridge + recorder RTF {b.rtf:.2f}, "
              f"recorder CPU {r['recorder_cpu_s']:.2f} s, bag {r['bag_bytes'] / 2**20:.1f} MiB", flush=True)
    rtf_a = statistics.median(a.rtf for a in alone)
    rtf_b = statistics.median(r["bridge"].rtf for r in recorded)
    cost = 1.0 - rtf_b / rtf_a
    pair_costs = sorted(1.0 - r["bridge"].rtf / a.rtf
                        for a, r in zip(alone, recorded))
    cpu_a = statistics.median(alone_cpu) / args.duration
    cpu_b = statistics.median(r["bridge_cpu_s"] for r in recorded) / args.duration
    cpu = statistics.median(r["recorder_cpu_s"] for r in recorded)
    drops = [dropped(r["counts"], args.duration) for r in recorded]
    n_dropped = sum(abs(v) for d in drops for v in d.values())
    rows = [("bridge RTF alone", f"{rtf_a:.3f}", "", "info"),
            ("bridge RTF with recorder", f"{rtf_b:.3f}", "", "info"),
            ("recording cost (1 - RTF ratio)", f"{100 * cost:.1f} %", f"<= {100 * TARGET_MAX_COST:.0f} %",
             "PASS" if cost <= TARGET_MAX_COST else "FAIL"),
            ("  per pair: min / median / max", " / ".join(f"{100 * c:.1f}" for c in
                                                       (pair_costs[0], statistics.median(pair_costs),
                                                        pair_costs[-1])) + " %", "", "info"),
            ("bridge CPU per sim s, alone", f"{cpu_a:.3f} s", "", "info"),
            ("bridge CPU per sim s, recorded", f"{cpu_b:.3f} s ({100 * (cpu_b / cpu_a - 1):+.0f} %)", "", "info"),
            ("recorder CPU per sim second", f"{cpu / args.duration:.3f} s", "", "info"),
            ("recorder CPU per wall second", f"{cpu / statistics.median(r['recorder_wall_s'] for r in recorded):.2f} core", "", "info"),
            ("messages dropped", f"{n_dropped}", "0", "PASS" if n_dropped == 0 else "FAIL")]
    print()
    for name, val, target, verdict in rows:
        print(f"{name:<32} {val:>18}  {target:<7} {verdict}")
    if n_dropped:
        print("dropped per run:", drops)
        p = load_defaults("sim_bridge", "sim_bridge.yaml", "sim_bridge")
        for r, d in zip(recorded, drops):
            for topic in d:
                print(f"  {topic} in {r['bag']}: {where_missing(r['bag'], topic, p[RATE_OF[topic]])}")
    RESULTS_PATH.parent.mkdir(parents=True, exist_ok=True)
    RESULTS_PATH.write_text(json.dumps({"args": vars(args), "rows": rows, "drops": drops,
                                        "counts": [r["counts"] for r in recorded]}, indent=2) + "\n")
    print(f"\nresults written to {RESULTS_PATH}")
    return 0 if cost <= TARGET_MAX_COST and n_dropped == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
