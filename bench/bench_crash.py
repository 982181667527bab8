"""Crash recovery: the mission with one autonomy node killed (SIGKILL) mid-run, restarted by
the mission script's supervisor, judged by the referee.

    scripts/bench.sh crash [--seeds 3 101] [--kills particle_filter@12 perception@8 ...] [--keep-bags]

Per run (one node killed once): the referee's verdict, the FSM's final state and failures,
the supervisor's restarts, whether the bridge paused for the node and resumed, and the
particle filter's error against ground truth after the kill (the worst over the 10 sim
seconds after it, and over the rest of the run). Bags are deleted unless --keep-bags.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import time
from pathlib import Path
from typing import Dict, List, Optional

import benchlib as bl
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from navgrasp_bag.core.bagfile import read_messages
from rclpy.serialization import deserialize_message

ROOT = bl.ROOT
DEFAULT_KILLS = ["particle_filter@12", "perception@8", "planner@10", "arm_control@15", "fsm@14"]
AFTER_S = 10.0  # sim s after the kill over which the filter's error is reported separately


def filter_errors(run_dir: str, kill_s: float) -> Dict[str, Optional[float]]:
    """Worst distance (m) of /localization/pose from /ground_truth/odom at the same stamps:
    over [kill, kill + AFTER_S] and after that."""
    truth: Dict[int, tuple] = {}
    poses: List[tuple] = []
    for m in read_messages(run_dir, ["/ground_truth/odom", "/localization/pose"]):
        if m.topic == "/ground_truth/odom":
            msg = deserialize_message(m.data, Odometry)
            s = msg.header.stamp
            truth[s.sec * 10**9 + s.nanosec] = (msg.pose.pose.position.x, msg.pose.pose.position.y)
        else:
            msg = deserialize_message(m.data, PoseWithCovarianceStamped)
            s = msg.header.stamp
            poses.append((s.sec * 10**9 + s.nanosec, msg.pose.pose.position.x, msg.pose.pose.position.y))
    near, later = [], []
    for t, x, y in poses:
        if t in truth and t >= kill_s * 1e9:
            e = math.hypot(x - truth[t][0], y - truth[t][1])
            (near if t <= (kill_s + AFTER_S) * 1e9 else later).append(e)
    return {"error_after_kill_m": round(max(near), 4) if near else None,
            "error_later_m": round(max(later), 4) if later else None, "poses_compared": len(near) + len(later)}


def run_one(seed: int, kill: str, domain: int, keep: bool) -> Dict[str, object]:
    node, _, at = kill.partition("@")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    start = time.monotonic()
    proc = subprocess.run(["bash", str(ROOT / "scripts" / "run_mission.sh"), "--seed", str(seed), "--kill", kill],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    out: Dict[str, object] = {"seed": seed, "node": node, "kill_at_s": float(at), "exit": proc.returncode,
                              "wall_s": round(time.monotonic() - start, 1),
                              "supervisor": [line for line in proc.stdout.splitlines() if line.startswith("[supervise]")]}
    run_dir = next((line.split("output in ", 1)[1].strip() for line in proc.stdout.splitlines()
                    if "output in " in line), None)
    if run_dir is None:
        out["error"] = (proc.stdout + proc.stderr)[-2000:]
        return out
    full = str(ROOT / run_dir)
    try:
        verdict = json.load(open(os.path.join(full, "summary.json")))["referee"]
        out.update(success=verdict["success"], reasons=verdict["reasons"], grasp_s=verdict.get("grasp_verified_s"))
    except (OSError, ValueError, KeyError) as exc:
        out.update(success=False, reasons=[f"no verdict: {exc}"])
    try:
        fsm = json.load(open(os.path.join(full, "fsm_history.json")))
        out.update(fsm_state=fsm["state"], fsm_failures=fsm["failures"],
                   fsm_history=[[s, t] for s, t, _ in fsm["history"]],
                   state_at_kill=[s for s, t, _ in fsm["history"] if t <= float(at)][-1])
    except (OSError, ValueError, KeyError):
        pass
    bridge_log = open(os.path.join(full, "sim_bridge.log")).read()
    out["bridge"] = [line.split("]: ", 1)[-1] for line in bridge_log.splitlines()
                     if "lockstep" in line and ("participant '" in line or "resumed" in line)]
    out.update(filter_errors(full, float(at)))
    if not keep:
        shutil.rmtree(full, ignore_errors=True)
    else:
        out["run_dir"] = run_dir
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=bl.description(__doc__))
    ap.add_argument("--seeds", type=int, nargs="+", default=[3, 101])
    ap.add_argument("--kills", nargs="+", default=DEFAULT_KILLS, help="NODE@SIM_S, one run each per seed")
    ap.add_argument("--keep-bags", action="store_true")
    ap.add_argument("--results", default=None, help="JSON file to write (default results/bench_crash.json)")
    args = ap.parse_args()
    domain = int(os.environ.get("ROS_DOMAIN_ID", "143"))
    runs = []
    todo = [(s, k) for k in args.kills for s in args.seeds]
    for i, (seed, kill) in enumerate(todo):
        bl.progress(i + 1, len(todo), f"seed {seed}, kill -9 {kill}")
        r = run_one(seed, kill, domain, args.keep_bags)
        runs.append(r)
        print(f"  killed in {r.get('state_at_kill')}: {'SUCCESS' if r.get('success') else 'FAILURE'} "
              f"{r.get('reasons', '')}; FSM {r.get('fsm_state')} "
              f"({r.get('fsm_failures')} failures); filter error after the kill "
              f"{r.get('error_after_kill_m')} m, later {r.get('error_later_m')} m; {r['wall_s']} s wall",
              flush=True)
        for line in r["supervisor"] + r.get("bridge", []):
            print(f"    {line}", flush=True)
    ok = sum(1 for r in runs if r.get("success"))
    print(f"referee-confirmed successes: {ok} of {len(runs)}; {bl.machine_line()}")
    path = bl.write_results("bench_crash", {"machine": bl.machine(), "runs": runs, "successes": ok},
                            args.results and Path(args.results))
    print(f"results: {bl.shown_path(path)}")
    raise SystemExit(0 if ok == len(runs) else 1)  # every run must end in a referee-confirmed success


if __name__ == "__main__":
    main()
