"""A kinematic model of the skid-steer base for follower tests (not a test module).

The follower's command computed at step n is applied at step n + ``latency_steps``
(the lockstep's actuation latency); the base then reaches the commanded speeds within
its own acceleration limits, turns at ``turn_factor`` times the commanded rate, and,
turning, slides sideways at -``icr_offset`` x omega (it rotates about a point
``icr_offset`` ahead of base_link; 0: an ideal unicycle).
"""
from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field
from typing import List, Tuple

from navgrasp_common.core.pose import Pose2D, wrap_angle

from planner.core.follower import Command, Mode, PathFollower


@dataclass(frozen=True)
class BaseModel:
    dt: float = 0.01  # s, control step
    latency_steps: int = 0  # steps between computing a command and the base applying it
    turn_factor: float = 1.0  # actual / commanded turn rate
    icr_offset: float = 0.0  # m, the turning point ahead of base_link
    max_accel: float = 1.0  # m/s^2, the base's own speed change limit
    max_alpha: float = 6.0  # rad/s^2


@dataclass
class Run:
    poses: List[Pose2D] = field(default_factory=list)
    commands: List[Command] = field(default_factory=list)
    steps: int = 0

    @property
    def final(self) -> Pose2D:
        return self.poses[-1]

    @property
    def done(self) -> bool:
        return bool(self.commands) and self.commands[-1].mode is Mode.DONE


def simulate(follower: PathFollower, start: Pose2D, model: BaseModel, max_time: float = 60.0,
             settle_steps: int = 50) -> Run:
    """Run the follower on the model from ``start`` until done (plus ``settle_steps``
    steps so the last delayed commands act) or ``max_time`` s."""
    pose = start
    v = w = 0.0
    queue: collections.deque = collections.deque([(0.0, 0.0)] * model.latency_steps)
    run = Run(poses=[pose])
    after_done = 0
    n_max = int(round(max_time / model.dt))
    for n in range(n_max):
        t = n * model.dt
        cmd = follower.step(pose, t, velocity=(v, w))
        run.commands.append(cmd)
        queue.append((cmd.v, cmd.omega))
        v_cmd, w_cmd = queue.popleft()
        w_cmd *= model.turn_factor
        v += min(max(v_cmd - v, -model.max_accel * model.dt), model.max_accel * model.dt)
        w += min(max(w_cmd - w, -model.max_alpha * model.dt), model.max_alpha * model.dt)
        pose = step_pose(pose, v, w, model.icr_offset, model.dt)
        run.poses.append(pose)
        run.steps = n + 1
        if cmd.mode is Mode.DONE:
            after_done += 1
            if after_done >= settle_steps:
                break
    return run


def step_pose(pose: Pose2D, v: float, w: float, icr_offset: float, dt: float) -> Pose2D:
    """Pose after dt s at body speeds v forward, -icr_offset * w sideways, w turning
    (midpoint heading)."""
    mid = pose.yaw + 0.5 * w * dt
    vl = -icr_offset * w
    c, s = math.cos(mid), math.sin(mid)
    return Pose2D(pose.x + (c * v - s * vl) * dt, pose.y + (s * v + c * vl) * dt, wrap_angle(pose.yaw + w * dt))


def errors(run: Run, goal: Pose2D) -> Tuple[float, float]:
    """(position error m, heading error rad) at the end of a run."""
    p = run.final
    return math.hypot(p.x - goal.x, p.y - goal.y), abs(wrap_angle(goal.yaw - p.yaw))
