"""Timing of validated IK solves (not a test): median and p95 over a few hundred targets.

    python ros_ws/src/arm_control/test/time_ik.py [--targets 300] [--seed 1]

Two sets: targets from forward kinematics of random valid configurations (floor only),
and grasp poses at a table (side and top-down approaches, table + floor + target as
obstacles). Each solve is the full thing: analytic candidates over the lift samples, FK
check, joint limits, self, table, floor and object clearances, margin ranking.
"""
import argparse
import math
import os
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
SRC = HERE.parents[1]
for pkg in ("arm_control", "navgrasp_common"):
    sys.path.insert(0, str(SRC / pkg))
sys.path.insert(0, str(HERE))

from arm_control.core.arm import make_arm  # noqa: E402
from arm_control.core.collision import make_obstacles  # noqa: E402
from arm_control.core.frames import map_to_base_point  # noqa: E402
from arm_control.core.ik import GripperTarget  # noqa: E402
from arm_fixtures import approach_pose, make_table, target_on  # noqa: E402
from navgrasp_common.core.pose import Pose2D  # noqa: E402


def _stats(name, times, cpu, ok):
    t, c = np.array(times) * 1000.0, np.array(cpu) * 1000.0
    print(f"{name}: {len(t)} solves, {ok} valid ({ok / len(t):.1%}); wall median {np.median(t):.2f} ms, "
          f"p95 {np.percentile(t, 95):.2f} ms, max {t.max():.2f} ms; CPU median {np.median(c):.2f} ms, "
          f"p95 {np.percentile(c, 95):.2f} ms")


def _timed(solve):
    """(result, wall s, this thread's CPU s): CPU time is what a loaded machine does not inflate."""
    w, c = time.perf_counter(), time.thread_time()
    r = solve()
    return r, time.perf_counter() - w, time.thread_time() - c


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=300)
    parser.add_argument("--seed", type=int, default=1)
    opts = parser.parse_args()
    arm = make_arm((HERE / "data" / "robot.urdf").read_text())
    rng = np.random.default_rng(opts.seed)
    floor = make_obstacles(None, None)
    targets = []
    while len(targets) < opts.targets:
        q = rng.uniform(arm.chain.limits.lower, arm.chain.limits.upper)
        if arm.solver.validate(q, None, floor).ok:
            T = arm.chain.tcp_pose(q)
            targets.append(GripperTarget(T[:3, 3], T[:3, 0], T[:3, 1]))
    arm.solver.solve(targets[0], floor)  # warm-up (caches)
    times, cpu, ok = [], [], 0
    for t in targets:
        r, w, c = _timed(lambda: arm.solver.solve(t, floor))
        ok += r.ok
        times.append(w)
        cpu.append(c)
    _stats("free space (FK of random valid configurations)", times, cpu, ok)

    table = make_table(Pose2D(0.5, -0.3, 2.2))
    times, cpu, ok = [], [], 0
    for _ in range(opts.targets):
        dx, dy = rng.uniform(-0.6, 0.6), rng.uniform(-0.3, 0.3)
        base = approach_pose(table, dx, dy)
        centre = map_to_base_point(base, target_on(table, dx, dy))
        obstacles = arm.planner.obstacles(base, table, centre)
        yaw = arm.planner.approach_yaw(centre)
        top = rng.random() < 0.5
        pos = centre + (np.array([0.0, 0.0, 0.03]) if top else -0.01 * np.array([math.cos(yaw), math.sin(yaw), 0]))
        target = GripperTarget.from_angles(pos, yaw, math.pi / 2 if top else 0.0)
        r, w, c = _timed(lambda: arm.solver.solve(target, obstacles))
        ok += r.ok
        times.append(w)
        cpu.append(c)
    _stats("grasp poses at a table (side / top-down)", times, cpu, ok)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
