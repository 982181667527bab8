"""The whole mission over seeded random worlds: scripts/run_mission.sh per world (every
node in lockstep, recorded), judged by the referee from ground truth.

    scripts/bench.sh mission [--seeds 100 101 ...] [--worlds N] [--first S] [--budget S] [--jobs N] [--keep-bags]

Per world: the referee's verdict and reasons, sim time to the verified grasp, the FSM's
final state, its failures (by category) and resets, wall time. In total: success rate
(target: at least 49 of 50), median and p90 sim time to a stable grasp (target: median
<= 30 s), failures by category, recoveries used. ``--jobs N`` runs N worlds at once, each
on its own ROS domain (ROS_DOMAIN_ID, then +1, ...); every run is in lockstep, so the sim
figures do not depend on it, only the wall time does. The bags are deleted after each world
(a mission records ~350 MB) unless --keep-bags; the summaries stay in results/.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from typing import Dict, List

import benchlib as bl

ROOT = bl.ROOT
TARGET_RATE = 49 / 50
TARGET_MEDIAN_S = 30.0


def run_world(seed: int, budget: float, domain: int) -> Dict[str, object]:
    """One mission; its referee verdict, FSM outcome and timing."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    start = time.monotonic()
    proc = subprocess.run(["bash", str(ROOT / "scripts" / "run_mission.sh"), "--seed", str(seed),
                           "--budget", str(budget)], cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.monotonic() - start
    run_dir = next((line.split("output in ", 1)[1].strip() for line in proc.stdout.splitlines()
                    if "output in " in line), None)
    out: Dict[str, object] = {"seed": seed, "exit": proc.returncode, "wall_s": round(wall, 1), "run_dir": run_dir}
    if run_dir is None:
        out["error"] = (proc.stdout + proc.stderr)[-2000:]
        return out
    path = ROOT / run_dir
    try:
        out["referee"] = json.loads((path / "summary.json").read_text())["referee"]
    except (OSError, ValueError, KeyError) as exc:
        out["error"] = f"no referee verdict: {exc}"
    try:
        out["fsm"] = json.loads((path / "fsm_history.json").read_text())
    except (OSError, ValueError) as exc:
        out.setdefault("error", f"no FSM history: {exc}")
    out["outcome"] = next((line for line in proc.stdout.splitlines() if "outcome:" in line), "")
    return out


def failure_categories(fsm: Dict[str, object]) -> Counter:
    """FSM failures by category, from its history ('failure' entries carry the category)."""
    cats: Counter = Counter()
    for state, _t, why in fsm.get("history", []):
        if state == "failure" and why:
            cats[why.split(":", 1)[0]] += 1
    return cats


def main() -> None:
    ap = argparse.ArgumentParser(description=bl.description(__doc__))
    ap.add_argument("--seeds", type=int, nargs="+", help="worlds to run (default: --worlds from --first)")
    ap.add_argument("--worlds", type=int, default=50)
    ap.add_argument("--first", type=int, default=100, help="first seed when --seeds is not given")
    ap.add_argument("--budget", type=float, default=150.0, help="mission budget per world, sim s")
    ap.add_argument("--jobs", type=int, default=1, help="worlds run at once (each on its own ROS domain)")
    ap.add_argument("--keep-bags", action="store_true")
    args = ap.parse_args()
    bl.require_positive(ap, args, "worlds", "budget", "jobs")
    seeds: List[int] = args.seeds or list(range(args.first, args.first + args.worlds))
    print(f"mission over {len(seeds)} worlds, seeds {seeds}; {bl.machine_line()}", flush=True)
    base = int(os.environ.get("ROS_DOMAIN_ID", "42"))
    free = list(range(base, base + args.jobs))  # one ROS domain per concurrent world
    lock = threading.Lock()
    done: List[Dict[str, object]] = []

    def one(seed: int) -> Dict[str, object]:
        with lock:
            domain = free.pop()
        try:
            row = run_world(seed, args.budget, domain)
        finally:
            with lock:
                free.append(domain)
        ref, fsm = row.get("referee") or {}, row.get("fsm") or {}
        with lock:
            done.append(row)
            bl.progress(len(done), len(seeds), f"seed {seed}: {'SUCCESS' if ref.get('success') else 'FAILURE'} "
                                               f"{'; '.join(ref.get('reasons', [])) or ''} grasp at "
                                               f"{ref.get('grasp_verified_s')} s, FSM {fsm.get('state')} "
                                               f"({fsm.get('failures')} failures), {row['wall_s']} s wall"
                                               + (f" ERROR {row['error'][:200]}" if "error" in row else ""))
        if not args.keep_bags and row.get("run_dir"):
            shutil.rmtree(ROOT / str(row["run_dir"]), ignore_errors=True)
        return row

    started = time.monotonic()
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(one, seeds))  # in seed order
    wall = time.monotonic() - started

    ok = [r for r in rows if (r.get("referee") or {}).get("success")]
    times = [r["referee"]["grasp_verified_s"] for r in ok]
    cats: Counter = Counter()
    for r in rows:
        cats += failure_categories(r.get("fsm") or {})
    resets = sum(int((r.get("fsm") or {}).get("resets", 0)) for r in rows)
    rate = len(ok) / len(rows)
    figs = [
        bl.Figure("referee-confirmed successes", rate, "", f">= {TARGET_RATE:.0%}", rate >= TARGET_RATE,
                  text=f"{len(ok)}/{len(rows)}"),
        bl.Figure("sim time to a stable grasp, median", bl.percentile(times, 50) if times else float("nan"), "s",
                  f"<= {TARGET_MEDIAN_S:g}", bool(times) and bl.percentile(times, 50) <= TARGET_MEDIAN_S, decimals=1),
        bl.Figure("sim time to a stable grasp, p90", bl.percentile(times, 90) if times else float("nan"), "s",
                  decimals=1),
        bl.Figure("FSM failures (all worlds)", float(sum(cats.values())), "",
                  text=", ".join(f"{c} {n}" for c, n in cats.most_common()) or "none"),
        bl.Figure("structured resets", float(resets), "", decimals=0),
        bl.Figure(f"wall time, {args.jobs} at once", wall / 60.0, "min", decimals=1),
    ]
    bl.print_figures(figs)
    path = bl.write_results("bench_mission", {"seeds": seeds, "budget_s": args.budget, "jobs": args.jobs,
                                              "machine": bl.machine(), "figures": [f.as_dict() for f in figs],
                                              "worlds": rows})
    print(f"\nresults: {bl.shown_path(path)}")
    raise SystemExit(1 if bl.missed(figs) else 0)


if __name__ == "__main__":
    main()
