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
validation), driven by this script, judged over the 3 s after its lift. Not measured yet:
executed-vs-validated IK error. Exit code 0 when every target of ours is met, 1 otherwise.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from typing import List, Optional

import benchlib
import numpy as np
from benchlib import Figure
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.stamps import time_of
from navgrasp_eval import seed_grasp
from navgrasp_eval.grasp_eval import (HOLD_S, LOOK, RobotModel, at, effort_ratios, judge_grasp, judge_hold,
                                      pose_msg, run_arm_graph, table_contacts, world_setup)
from navgrasp_eval.harness import use_own_domain

from arm_control.core.arm import make_arm
from sim_bridge.core import robot_model as rm

FIRST_SEED = 500
POSITION_ERROR, YAW_ERROR = 0.05, math.radians(3.0)  # the navigation tolerance (placement box)
TARGET_T_S = 8.0  # median goal -> verified lift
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
              arm_params: Optional[dict] = None) -> dict:
    spec, _, placement = world_setup(seed, placer)
    if not placement.ok:
        return {"seed": seed, "method": method, "succeeded": False, "held": False, "state": "no base pose",
                "reason": placement.reason}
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
    return f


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
    for k, seed in enumerate(seeds):
        for method in opts.methods:
            results[method].append(run_world(seed, placer, opts.goal_at, opts.duration, method, arm_params))
            benchlib.progress(k + 1, len(seeds), line(results[method][-1]))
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
    return [
        Figure("grasps held (truth)", len(held), "", f"{n} of {n}", len(held) == n, f"{len(held)}/{n}"),
        Figure("median goal -> verified lift (after the 3 s hold)", median, "sim-s", f"<= {TARGET_T_S:.0f}",
               bool(t_verified) and median <= TARGET_T_S, decimals=2),
        Figure("median goal -> lift done", benchlib.percentile(t_lift, 50), "sim-s", decimals=2),
        Figure("largest effort ratio (lift, arm, fingers)", max(efforts) if efforts else math.nan, "", "< 1.0",
               bool(efforts) and max(efforts) < 1.0, decimals=2),
        Figure("table contacts (10 Hz samples)", contacts, "", "0", contacts == 0, str(contacts)),
    ]


if __name__ == "__main__":
    sys.exit(main())
