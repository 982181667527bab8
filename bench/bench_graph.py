"""The whole node graph in lockstep: real-time factor, start-up time, CPU and waits per node.

    scripts/bench.sh graph [--seeds 7 11 13] [--duration 20] [--repeats 1]
                           [--nodes particle_filter perception observer recorder ...]
                           (the mission graph: --nodes ... planner arm_control fsm)
                           [--modes alone barrier pipelined]

For each seed and repeat it runs, one after the other (so the ratios hold on a noisy
machine), the bridge alone (rendering the camera at 10 Hz as if someone read it), the
graph under the plain barrier (every participant acks each instant before the next
step: actuation_latency_steps 0, no followers) and the graph under the pipelined rule
(followers may lag lockstep_follower_lead_s, actors the actuation latency). Per run it
prints the real-time factor (sim s / wall s of stepping), the start-up time (launch to
the first instant), and per node its CPU seconds per sim second (start-up excluded) and
the wall time the bridge waited for it. The nodes join by name from :data:`NODES`; new
nodes are added there. Results: results/bench_graph.json.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import tempfile
import threading
import time
from dataclasses import dataclass, field
from typing import Dict, List

from navgrasp_common.launch import NodeProcess

import benchlib

TARGET_RTF = 2.5  # the graph's real-time factor in pipelined mode (median over the runs)
TARGET_RTF_MISSION = 2.0  # the same with the whole mission graph (issue 15)
TARGET_STARTUP_S = 2.0  # launch to the first instant, where discovery allows
SAMPLE_S = 0.1  # wall s between CPU samples of the node processes
MODES = ("alone", "barrier", "pipelined")


@dataclass(frozen=True)
class NodeSpec:
    """How the benchmark starts a node: ``package``/``executable``, parameters, extra
    arguments (``{duration}`` and ``{out}`` are filled in), and its lockstep role."""
    package: str
    executable: str
    params: Dict[str, object] = field(default_factory=dict)
    args: tuple = ()
    follower: bool = True  # False: an actor (commands the simulation)
    with_fsm: Dict[str, object] = field(default_factory=dict)  # parameters when the FSM runs too


NODES: Dict[str, NodeSpec] = {
    "particle_filter": NodeSpec("localization", "particle_filter_node", {"use_sim_time": True}),
    "perception": NodeSpec("perception", "perception_node", {"use_sim_time": True}),
    "observer": NodeSpec("navgrasp_eval", "observer", args=("--duration", "{duration}")),
    "recorder": NodeSpec("navgrasp_bag", "recorder_node",
                         {"output": "{out}", "lockstep": True, "use_sim_time": True}),
    "planner": NodeSpec("planner", "planner_node", {"use_sim_time": True}, follower=False,
                        with_fsm={"goal_sources": ["fsm"]}),
    "arm_control": NodeSpec("arm_control", "arm_control_node", {"use_sim_time": True}, follower=False,
                            with_fsm={"goal_sources": ["fsm"]}),
    "fsm": NodeSpec("fsm", "fsm_node", {"use_sim_time": True, "mission_budget_s": "{duration}"},
                    follower=False),
}
# the whole mission graph of issue 15 (as scripts/run_mission.sh starts it, less the referee)
MISSION_NODES = (*("particle_filter", "perception", "observer", "recorder"), "planner", "arm_control", "fsm")
DEFAULT_NODES = ("particle_filter", "perception", "observer", "recorder")


class CpuSampler:
    """Samples the CPU seconds of processes every SAMPLE_S until stopped: the figure at
    any wall time is then the last sample before it."""

    def __init__(self, pids: Dict[str, int]) -> None:
        self.pids = pids
        self.samples: List[tuple] = []  # (unix time, {name: cpu s})
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            # each node with the processes it started (arm_control's placement worker)
            now, cpu = time.time(), benchlib.tree_cpu_seconds(self.pids)
            self.samples.append((now, cpu))
            self._stop.wait(SAMPLE_S)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()

    def at(self, unix: float, name: str) -> float:
        best = 0.0
        for t, cpu in self.samples:
            if t > unix:
                break
            best = cpu.get(name, best)
        return best

    def last(self, name: str) -> float:
        return max((cpu.get(name, 0.0) for _, cpu in self.samples), default=0.0)


def run_once(mode: str, seed: int, duration: float, nodes: List[str], tmp: str) -> Dict[str, object]:
    """One run; its figures."""
    stats_path = os.path.join(tmp, f"stats_{mode}_{seed}.json")
    out = os.path.join(tmp, f"bag_{mode}_{seed}_{time.time_ns()}")
    launched = time.time()
    procs: Dict[str, NodeProcess] = {}
    names = [] if mode == "alone" else nodes
    for name in names:
        spec = NODES[name]
        fill = {"duration": f"{duration}", "out": out}
        given = {**spec.params, **(spec.with_fsm if "fsm" in names else {})}
        params = {k: (v.format(**fill) if isinstance(v, str) else v) for k, v in given.items()}
        if name == "fsm":
            params["mission_budget_s"] = float(params["mission_budget_s"])
        procs[name] = NodeProcess(spec.package, spec.executable, params,
                                  args=[a.format(**fill) for a in spec.args])
    followers = [n for n in names if NODES[n].follower] if mode == "pipelined" else []
    bridge_params = {"seed": seed, "duration_s": duration, "lockstep_participants": names,
                     "lockstep_followers": followers, "stats_path": stats_path,
                     "initial_map_path": os.path.join(tmp, "initial_map.json"),
                     "camera_render_unsubscribed": mode == "alone"}
    if mode == "barrier":
        bridge_params["actuation_latency_steps"] = 0
    procs["sim_bridge"] = NodeProcess("sim_bridge", "sim_bridge_node", bridge_params)
    sampler = CpuSampler({n: p.pid for n, p in procs.items()})
    bridge = procs["sim_bridge"]
    deadline = time.monotonic() + 60.0 + 20.0 * duration
    while bridge.alive() and time.monotonic() < deadline:
        time.sleep(0.2)
    if bridge.alive():
        sampler.stop()
        for p in procs.values():
            p.stop(5.0, signal.SIGKILL)
        raise RuntimeError(f"{mode} run of seed {seed} did not finish:\n{bridge.log()[-2000:]}")
    code = bridge.stop()
    for name, p in procs.items():
        if name != "sim_bridge":
            p.stop(20.0, signal.SIGTERM if name == "recorder" else signal.SIGINT)
    sampler.stop()
    if code != 0 or not os.path.exists(stats_path):
        raise RuntimeError(f"{mode} run of seed {seed}: bridge exit {code}\n{bridge.log()[-2000:]}")
    stats = json.load(open(stats_path))
    first = stats["first_instant_unix"]
    cpu = {n: (sampler.last(n) - sampler.at(first, n)) / stats["sim_s"] for n in procs}
    return {"mode": mode, "seed": seed, "rtf": stats["sim_s"] / stats["wall_s"],
            "startup_s": first - launched, "cpu_per_sim_s": cpu,
            "cpu_total_per_sim_s": sum(cpu.values()), "waited_s": stats["waited_s"],
            "wait_total_s": stats["wait_total_s"], "late_commands": stats["late_commands"],
            "wall_s": stats["wall_s"], "sim_s": stats["sim_s"]}


def print_run(r: Dict[str, object]) -> None:
    cpu = ", ".join(f"{n} {c:.3f}" for n, c in sorted(r["cpu_per_sim_s"].items()))
    waits = ", ".join(f"{n} {w:.2f}" for n, w in sorted(r["waited_s"].items()) if w >= 0.005) or "none"
    print(f"      {r['mode']:9s} RTF {r['rtf']:5.2f}  start-up {r['startup_s']:4.1f} s  "
          f"CPU/sim-s {r['cpu_total_per_sim_s']:.2f} ({cpu})  bridge waited {r['wait_total_s']:.2f} s "
          f"({waits})", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 11, 13])
    ap.add_argument("--duration", type=float, default=20.0, help="sim s per run")
    ap.add_argument("--repeats", type=int, default=1, help="runs of each mode per seed")
    ap.add_argument("--nodes", nargs="+", default=list(DEFAULT_NODES), choices=sorted(NODES),
                    help=f"default: {' '.join(DEFAULT_NODES)}; the mission graph: {' '.join(MISSION_NODES)}")
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    args = ap.parse_args()
    benchlib.require_positive(ap, args, "duration", "repeats")
    print(f"graph benchmark: nodes {args.nodes}, {args.duration:g} sim s, seeds {args.seeds}, "
          f"{args.repeats} repeat(s); {benchlib.machine_line()}", flush=True)
    runs: List[Dict[str, object]] = []
    total = len(args.seeds) * args.repeats
    k = 0
    with tempfile.TemporaryDirectory(prefix="bench_graph_") as tmp:
        for seed in args.seeds:
            for _ in range(args.repeats):
                k += 1
                benchlib.progress(k, total, f"seed {seed}")
                for mode in args.modes:
                    r = run_once(mode, seed, args.duration, args.nodes, tmp)
                    print_run(r)
                    runs.append(r)
    target_rtf = TARGET_RTF_MISSION if set(MISSION_NODES) <= set(args.nodes) else TARGET_RTF
    by_mode = {m: [r for r in runs if r["mode"] == m] for m in args.modes}
    med = {m: statistics.median(r["rtf"] for r in rs) for m, rs in by_mode.items() if rs}
    figs: List[benchlib.Figure] = []
    for m, rs in by_mode.items():
        if not rs:
            continue
        figs.append(benchlib.Figure(f"real-time factor, {m} (median)", med[m], "x",
                                    target=f">= {target_rtf}" if m == "pipelined" else "-",
                                    passed=(med[m] >= target_rtf) if m == "pipelined" else None, decimals=2))
        if m != "alone":
            figs.append(benchlib.Figure(f"start-up to first instant, {m} (median)",
                                        statistics.median(r["startup_s"] for r in rs), "s",
                                        target=f"<= {TARGET_STARTUP_S}" if m == "pipelined" else "-",
                                        passed=(statistics.median(r["startup_s"] for r in rs) <= TARGET_STARTUP_S)
                                        if m == "pipelined" else None, decimals=2))
            figs.append(benchlib.Figure(f"CPU per sim second, {m} (median, all processes)",
                                        statistics.median(r["cpu_total_per_sim_s"] for r in rs), "s", decimals=3))
    if "alone" in med:
        for m in ("barrier", "pipelined"):
            if m in med:
                figs.append(benchlib.Figure(f"{m} / bridge alone", med[m] / med["alone"], "", decimals=2))
    benchlib.print_figures(figs)
    path = benchlib.write_results("bench_graph", {
        "machine": benchlib.machine(), "nodes": args.nodes, "duration_s": args.duration, "runs": runs,
        "figures": [f.as_dict() for f in figs]})
    print(f"\nresults: {benchlib.shown_path(path)}")
    missed = benchlib.missed(figs)
    print("ALL PASS" if not missed else "FAIL: " + ", ".join(missed))
    return 0 if not missed else 1


if __name__ == "__main__":
    raise SystemExit(main())
