#!/usr/bin/env python3
"""Benchmark of arm_control: grasps from the perceived pose over seeded worlds, in lockstep.

For each world (seeds printed) arm_control's own base placement picks where the base stands
for the world's cylinder (from the truth, as the FSM would have driven there); the robot
spawns there displaced by a random error inside the navigation tolerance (uniform, up to
5 cm forward and sideways and 3 degrees: the box the placement was checked over), lift up,
arm folded with the wrist pitched up (grasp_eval.LOOK: the carry pose's gripper can hide the
cylinder from the camera at the grasp distance).
The bridge, the particle filter (started at the true spawn), perception and
arm_control_node run in lockstep; at ``--goal-at`` this script sends /arm/goal with the
cylinder pose /perception/target_pose gave (read 0.2 s late). Judged from ground truth
(navgrasp_eval.grasp_eval): the cylinder at least 5 cm above its spawn height over the
whole 3 s hold, slipping less than 1 cm relative to the TCP, centred between the pads.
Per world and in total: success, time from the goal to the lift done and to the verified
grasp (after the hold), the largest effort ratio of the lift, arm and finger joints in
/diagnostics, table contacts (the robot model posed from /joint_states and the true base,
10 Hz).

The same worlds and spawns with the seed report's method (navgrasp_eval.seed_grasp: fixed
orientation, z = detected_z - 0.02 but >= 0.65 m, approach 15 cm above, timed phases, no
validation), driven by this script, judged over the 3 s after its lift.

Executed vs validated IK: each validated solve of ours (pre-grasp, grasp, lift) is judged
where the arm has reached it (the next phase's first /arm/status): the TCP of the
simulator's own robot model posed with that instant's /joint_states, in base_link, against
the TCP the solve was validated for (``tcp_targets`` in /arm/status); a solve more than
5 mm off as executed is counted. ``--plot`` draws one grasp (the first held world of ours):
the arm at the pre-grasp, the grasp and the lift, rendered from the robot model, and the
effort ratios over the run with the phases. Exit code 0 when every target of ours is met,
1 otherwise.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path
from typing import List, Optional, Tuple

import benchlib
import numpy as np
from benchlib import Figure
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.stamps import ns_of, time_of
from navgrasp_eval import seed_grasp
from navgrasp_eval.grasp_eval import (EXECUTED_AT, HOLD_S, LOOK, RobotModel, at, effort_ratios, judge_grasp,
                                      judge_hold, pose_msg, run_arm_graph, table_contacts, world_setup)
from navgrasp_eval.harness import use_own_domain

from arm_control.core.arm import make_arm
from sim_bridge.core import robot_model as rm

FIRST_SEED = 500
POSITION_ERROR, YAW_ERROR = 0.05, math.radians(3.0)  # the navigation tolerance (placement box)
TARGET_T_S = 8.0  # median goal -> verified lift
IK_MISS_M = 0.005  # a validated solve further off than this as executed is a miss
PLOT_PATH = benchlib.ROOT / "ros_ws" / "src" / "arm_control" / "doc" / "grasp.png"
ERROR_SEED = 20261216  # the spawn errors


def parse_args(argv: Optional[List[str]]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=benchlib.description(__doc__))
    ap.add_argument("--worlds", type=int, default=30, help="seeded worlds (default 30)")
    ap.add_argument("--first-seed", type=int, default=FIRST_SEED)
    ap.add_argument("--seeds", type=int, nargs="*", help="explicit seeds (instead of --worlds/--first-seed)")
    ap.add_argument("--goal-at", type=float, default=2.0, help="sim s at which the goal is sent")
    ap.add_argument("--duration", type=float, default=18.0, help="sim s per world")
    ap.add_argument("--methods", nargs="+", choices=("ours", "seed"), default=["ours", "seed"])
    ap.add_argument("--velocity-scale", type=float, default=None,
                    help="arm_control's velocity_scale for this run (default: its parameter default)")
    ap.add_argument("--plot", action="store_true", help=f"write {benchlib.shown_path(PLOT_PATH)}")
    opts = ap.parse_args(argv)
    benchlib.require_positive(ap, opts, "worlds", "duration")
    benchlib.require(ap, 0 < opts.goal_at < opts.duration, "--goal-at must be inside the run")
    return opts


def spawn_error(seed: int) -> Pose2D:
    """(dx, dy m in the base frame, dyaw rad): uniform within the navigation tolerance."""
    rng = np.random.default_rng([ERROR_SEED, seed])
    dx, dy = rng.uniform(-POSITION_ERROR, POSITION_ERROR, 2)
    return Pose2D(float(dx), float(dy), float(rng.uniform(-YAW_ERROR, YAW_ERROR)))


def run_world(seed: int, placer, goal_at_s: float, duration_s: float, method: str,
              arm_params: Optional[dict] = None) -> Tuple[dict, Optional[dict]]:
    """(figures, the recorded run or None)."""
    spec, _, placement = world_setup(seed, placer)
    if not placement.ok:
        return {"seed": seed, "method": method, "succeeded": False, "held": False, "state": "no base pose",
                "reason": placement.reason}, None
    err = spawn_error(seed)
    spawn = placement.pose.compose(err)
    goal_ns = int(round(goal_at_s * 1e9))
    sent = []
    t0 = time.monotonic()
    if method == "ours":
        def schedule(stamp_ns, driver):
            est = driver.perceived(stamp_ns)
            if not sent and stamp_ns >= goal_ns and est is not None:
                driver.goal(pose_msg(goal_ns, est))
                sent.append(est)

        run = run_arm_graph(seed, spawn, duration_s, schedule, initial_arm=LOOK, arm_params=arm_params)
        f = judge_grasp(spec, spawn, run, goal_ns, contacts=True)
    else:
        run, f = seed_run(seed, spec, spawn, goal_ns, duration_s, sent)
    wall = time.monotonic() - t0
    truth = np.array([*spec.target_xy, spec.target_z])
    f.update(seed=seed, method=method, wall_s=wall, spawn_error=[err.x, err.y, math.degrees(err.yaw)],
             goal_error=float(np.linalg.norm(sent[0] - truth)) if sent else math.nan)
    return f, dict(run, spec=spec, spawn=spawn, goal_ns=goal_ns)


def seed_run(seed: int, spec, spawn: Pose2D, goal_ns: int, duration_s: float, sent: list):
    """The seed report's grasp (navgrasp_eval.seed_grasp) driven by this script; judged over
    the 3 s after its lift."""
    ik = seed_grasp.SeedIk(spec)
    done = set()

    def schedule(stamp_ns, driver):
        if not sent:
            est = driver.perceived(stamp_ns)
            if stamp_ns < goal_ns or est is None:
                return
            sent.append(est)
        approach, grasp = seed_grasp.grasp_points(sent[0])
        odom = at(driver.messages["/ground_truth/odom"], stamp_ns)
        t = (stamp_ns - goal_ns) / 1e9
        for key, when, act in (
                ("above", seed_grasp.T_ABOVE, lambda: (driver.gripper(seed_grasp.OPEN),
                                                       driver.trajectory(seed_grasp.trajectory(ik.solve(odom, approach),
                                                                                               time_of(stamp_ns))))),
                ("target", seed_grasp.T_TARGET, lambda: driver.trajectory(
                    seed_grasp.trajectory(ik.solve(odom, grasp), time_of(stamp_ns)))),
                ("close", seed_grasp.T_CLOSE, lambda: driver.gripper(seed_grasp.CLOSED)),
                ("lift", seed_grasp.T_LIFT, lambda: driver.trajectory(
                    seed_grasp.trajectory(ik.solve(odom, approach), time_of(stamp_ns))))):
            if t >= when and key not in done:
                done.add(key)
                act()

    try:
        run = run_arm_graph(seed, spawn, duration_s, schedule, initial_arm=LOOK, with_arm=False)
    finally:
        ik.close()
    lifted_ns = goal_ns + int((seed_grasp.T_LIFT + seed_grasp.MOVE_S) * 1e9)
    model = RobotModel(spec, spawn)
    try:
        f = judge_hold(model, run, lifted_ns, lifted_ns + int(HOLD_S * 1e9))
        f["table_contacts"] = table_contacts(model, run)
    finally:
        model.close()
    ratios = effort_ratios(run)
    f.update(succeeded=f["held"], state="timed", reason="", grasp="fixed (0, pi/2, 0)", refinements=0,
             t_lift_s=(lifted_ns - goal_ns) / 1e9,
             t_verified_s=(lifted_ns - goal_ns) / 1e9 + HOLD_S if f["held"] else math.nan,
             effort_max=max(ratios) if ratios else math.nan)
    return run, f


def line(f: dict) -> str:
    if "spawn_error" not in f:
        return f"{f['method']} seed {f['seed']}: FAIL ({f['state']}: {f['reason']})"
    e = f["spawn_error"]
    verdict = "PASS" if f["held"] else "FAIL"
    text = (f"{f['method']} seed {f['seed']}: {verdict} {f['state']} {f['grasp']}, spawn off ({e[0] * 100:+.1f}, {e[1] * 100:+.1f} cm, "
            f"{e[2]:+.1f} deg), goal {f['goal_error'] * 1000:.1f} mm from truth, {f['refinements']} refinement(s); "
            f"lift done {f['t_lift_s']:.2f} s, verified {f['t_verified_s']:.2f} s; effort {f['effort_max']:.2f}; "
            f"table contacts {f['table_contacts']}")
    if f["held"] or f["succeeded"]:
        text += f"; lift {f['lift_min'] * 100:.1f} cm, slip {f['slip'] * 1000:.1f} mm"
    if f.get("tcp_errors"):
        text += "; executed TCP off " + ", ".join(f"{k} {v * 1000:.1f}" for k, v in f["tcp_errors"].items()) + " mm"
    if f.get("phases_s"):
        text += "; phases " + " ".join(f"{k} {v:.2f}" for k, v in f["phases_s"].items()) + " s"
    if f["reason"]:
        text += f"; {f['reason']}"
    return text + f" [{f['wall_s']:.0f} wall s]"


def main(argv: Optional[List[str]] = None) -> int:
    opts = parse_args(argv)
    use_own_domain()
    seeds = opts.seeds or list(range(opts.first_seed, opts.first_seed + opts.worlds))
    print(f"grasp benchmark: seeds {seeds}; ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')}; "
          f"{benchlib.machine_line()}", flush=True)
    placer = make_arm(rm.build_urdf()).placer
    arm_params = {} if opts.velocity_scale is None else {"velocity_scale": opts.velocity_scale}
    results = {m: [] for m in opts.methods}
    plotted = not opts.plot
    for k, seed in enumerate(seeds):
        for method in opts.methods:
            f, run = run_world(seed, placer, opts.goal_at, opts.duration, method, arm_params)
            results[method].append(f)
            benchlib.progress(k + 1, len(seeds), line(f))
            if not plotted and method == "ours" and f["held"]:
                plot_grasp(run, f, PLOT_PATH)
                plotted = True
                print(f"plot of seed {seed}: {benchlib.shown_path(PLOT_PATH)}", flush=True)
    doc = {"machine": benchlib.machine(), "seeds": seeds, "worlds": results, "figures": {}}
    failed = False
    for method in opts.methods:
        figs = figures(results[method], method)
        print(f"\n{method}:", end="")
        benchlib.print_figures(figs)
        doc["figures"][method] = [f.as_dict() for f in figs]
        failed = failed or (method == "ours" and bool(benchlib.missed(figs)))
    out = benchlib.write_results("bench_grasp", doc)
    print(f"\nresults: {benchlib.shown_path(out)}")
    return 1 if failed else 0


def figures(results: List[dict], method: str) -> List[Figure]:
    """The totals; targets are the issue's (PASS / FAIL shown for the seed method too, only
    ours decides the exit code)."""
    held = [r for r in results if r["held"]]
    t_verified = [r["t_verified_s"] for r in held]
    t_lift = [r["t_lift_s"] for r in held]
    efforts = [r["effort_max"] for r in results if "effort_max" in r and math.isfinite(r["effort_max"])]
    contacts = sum(r.get("table_contacts", 0) for r in results)
    n = len(results)
    median = benchlib.percentile(t_verified, 50)
    executed = [e for r in results for e in r.get("tcp_errors", {}).values()]
    misses = sum(e > IK_MISS_M for e in executed)
    ik = [] if method != "ours" else [
        # printed, not a target of the issue (its targets: held, time, effort, table)
        Figure(f"validated solves executed > {IK_MISS_M * 1000:.0f} mm off", misses, "", text=f"{misses}/{len(executed)}"),
        Figure("largest executed TCP error", 1000 * max(executed) if executed else math.nan, "mm", decimals=1),
        Figure("median executed TCP error", 1000 * benchlib.percentile(executed, 50) if executed else math.nan, "mm",
               decimals=1),
    ]
    return [
        Figure("grasps held (truth)", len(held), "", f"{n} of {n}", len(held) == n, f"{len(held)}/{n}"),
        Figure("median goal -> verified lift (after the 3 s hold)", median, "sim-s", f"<= {TARGET_T_S:.0f}",
               bool(t_verified) and median <= TARGET_T_S, decimals=2),
        Figure("median goal -> lift done", benchlib.percentile(t_lift, 50), "sim-s", decimals=2),
        Figure("largest effort ratio (lift, arm, fingers)", max(efforts) if efforts else math.nan, "", "< 1.0",
               bool(efforts) and max(efforts) < 1.0, decimals=2),
        Figure("table contacts (10 Hz samples)", contacts, "", "0", contacts == 0, str(contacts)),
        *ik,
    ]


def plot_grasp(run: dict, f: dict, path: Path) -> None:
    """One grasp: the robot model (measured joints, true base and cylinder) rendered where
    the pre-grasp, grasp and lift solves were reached, and the effort ratios of the lift,
    arm and finger joints over the run, the phases shaded."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pybullet as pb
    goal_ns = run["goal_ns"]
    st = [s for s in run["statuses"] if s.get("goal_stamp") == goal_ns]
    model = RobotModel(run["spec"], run["spawn"])
    shots = []
    try:
        c = model.sim.client
        for name, phase in EXECUTED_AT.items():
            s = next((s for s in st if s["state"] == phase), None)
            if s is None:
                continue
            model.pose(at(run["/joint_states"], s["stamp"]), at(run["/ground_truth/odom"], s["stamp"]))
            cyl = at(run["/ground_truth/target_pose"], s["stamp"]).pose
            c.resetBasePositionAndOrientation(model.sim.target_id, [cyl.position.x, cyl.position.y, cyl.position.z],
                                              [cyl.orientation.x, cyl.orientation.y, cyl.orientation.z,
                                               cyl.orientation.w])
            base, _ = model.sim.link_pose("base_link")
            tcp, _ = model.sim.link_pose(rm.TCP_LINK)
            ahead = np.asarray(tcp[:2]) - np.asarray(base[:2])
            ahead /= max(float(np.linalg.norm(ahead)), 1e-6)
            side = np.array([-ahead[1], ahead[0]])
            look = np.array([0.35 * base[0] + 0.65 * tcp[0], 0.35 * base[1] + 0.65 * tcp[1], 0.7])
            eye = look + np.array([*(1.25 * side - 0.25 * ahead), 0.35])
            view = c.computeViewMatrix(eye.tolist(), look.tolist(), [0, 0, 1])
            proj = c.computeProjectionMatrixFOV(50, 4 / 3, 0.05, 10.0)
            img = c.getCameraImage(480, 360, view, proj, renderer=pb.ER_TINY_RENDERER)[2]
            shots.append((f"{name} reached ({phase} at {(s['stamp'] - goal_ns) / 1e9:.2f} s)",
                          np.reshape(img, (360, 480, 4))[:, :, :3]))
    finally:
        model.close()
    fig = plt.figure(figsize=(13, 7.5))
    grid = fig.add_gridspec(2, 3, height_ratios=[1.0, 0.8])
    for k, (title, img) in enumerate(shots):
        ax = fig.add_subplot(grid[0, k])
        ax.imshow(img)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    ax = fig.add_subplot(grid[1, :])
    series: dict = {}
    for d in run["/diagnostics"]:
        t = (ns_of(d.header.stamp) - goal_ns) / 1e9
        for kv in d.status[0].values:
            joint = kv.key.split(".")[0]
            if kv.key.endswith(".peak_ratio") and joint not in rm.WHEEL_JOINTS:
                series.setdefault(joint, []).append((t, float(kv.value)))
    for joint, pts in series.items():
        a = np.array(pts)
        ax.plot(a[:, 0], a[:, 1], lw=1.2, label=joint)
    changes = [(s["stamp"], s["state"]) for i, s in enumerate(st) if i == 0 or s["state"] != st[i - 1]["state"]]
    end_s = (changes[-1][0] - goal_ns) / 1e9 + 1.0
    for k, ((t0, phase), (t1, _)) in enumerate(zip(changes, changes[1:] + [(changes[-1][0] + int(1e9), "")])):
        ax.axvspan((t0 - goal_ns) / 1e9, (t1 - goal_ns) / 1e9, color=f"C{k % 10}", alpha=0.08)
        ax.text((t0 - goal_ns) / 1e9 + 0.03, 1.02 + 0.05 * (k % 2), phase, fontsize=7, va="bottom")
    ax.axhline(1.0, color="k", ls="--", lw=0.8)
    ax.set_xlabel("sim s after the goal")
    ax.set_ylabel("peak |effort| / limit\n(each /diagnostics window)")
    ax.set_ylim(0, 1.15)
    ax.set_xlim(-0.5, end_s)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4, loc="lower right")
    fig.suptitle(f"seed {f['seed']}: {f['grasp']} grasp, verified {f['t_verified_s']:.2f} s after the goal; "
                 f"largest effort ratio {f['effort_max']:.2f}", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=72)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
