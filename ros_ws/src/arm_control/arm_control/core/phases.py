"""The grasp sequence as a state machine driven by what the robot reports, not by time.

Pure Python + numpy. :func:`step` is a pure transition function:
``(GraspState, Observation, PhaseContext) -> (GraspState, actions)``. The node builds an
:class:`Observation` from its latest messages (sim time, /joint_states, /gripper/touch,
/diagnostics effort ratios, the perceived target, a new command, the planner's answer),
calls :func:`step`, and carries out the actions (:class:`SendTrajectory`,
:class:`SetGripper`, :class:`RequestPlan`: run the grasp planner and put its answer in
the next observation). No phase ends on a timer: each ends when /joint_states shows the
joints at the commanded pose within tolerance (or the fingers where they should be), and
fails when that has not happened by a deadline in sim time (the motion's duration plus
slack).

Phases (:class:`Phase`)::

    idle --grasp--> planning --plan ok--> pre_grasp --at pose, fingers open--> descending
      (at pre_grasp a newer target estimate that moved > refine_threshold: planning again)
    descending --at grasp pose--> closing --touch and pads stopped at the width--> lifting
    lifting --at lift pose--> holding --hold_time, still held, efforts ok--> succeeded
    closing --pads closed (~0.03 m) with no touch: missed--> retreating --at pre-grasp, open--> failed
    lifting / holding --pads off the width or touch lost: slipped--> retreating (open, in place)
    any motion --effort ratio >= effort_limit--> failed (the arm holds where it is)
    any command stow --> stowing --at the carry pose--> idle;  release --> releasing --open--> idle
    cancel --> idle (the arm holds where it is)

``failed`` keeps the reason; a new grasp command starts over (the mission FSM retries).
Units: m, rad, s (sim time).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from typing import Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .grasp import GraspPlan
from .trajectory import JointTrajectory, TrajectoryConfig, reached, time_parameterize

CARRY_POSE = (0.45, 0.0, -1.5, 2.5, 0.0, 0.0)  # lift m, arm rad: above the cubes and the LiDAR plane


class Phase(str, enum.Enum):
    IDLE = "idle"
    PLANNING = "planning"
    PRE_GRASP = "pre_grasp"
    DESCENDING = "descending"
    CLOSING = "closing"
    LIFTING = "lifting"
    HOLDING = "holding"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    RETREATING = "retreating"  # re-opened, backing off to the pre-grasp after a failed grasp
    STOWING = "stowing"
    RELEASING = "releasing"
    PLACING = "placing"  # holding: down the lift path to where the object was grasped
    OPENING = "opening"  # the pads open on the table
    LEAVING = "leaving"  # up the approach path, clear of the placed object


ACTIVE = frozenset({Phase.PLANNING, Phase.PRE_GRASP, Phase.DESCENDING, Phase.CLOSING, Phase.LIFTING,
                    Phase.HOLDING, Phase.RETREATING, Phase.STOWING, Phase.RELEASING,
                    Phase.PLACING, Phase.OPENING, Phase.LEAVING})


class CommandKind(str, enum.Enum):
    GRASP = "grasp"
    STOW = "stow"
    RELEASE = "release"
    PLACE = "place"  # put the held object back where it was grasped, open, leave
    CANCEL = "cancel"


@dataclass(frozen=True)
class Command:
    """A request from the mission FSM (/arm/goal or a command word)."""
    kind: CommandKind
    stamp: float  # s, the goal's stamp: echoed as goal_stamp in the status
    target: Optional[np.ndarray] = None  # (3,) map, GRASP: the cylinder centre (None: latest estimate)


@dataclass(frozen=True)
class TargetEstimate:
    position: np.ndarray  # (3,) m, cylinder centre in map
    stamp: float  # s


@dataclass(frozen=True)
class Observation:
    """What the node knows at ``time``; None where nothing has arrived yet."""
    time: float  # s, sim time
    joints: Optional[np.ndarray] = None  # (n,) measured lift + arm, chain order (m, rad)
    fingers: Optional[Tuple[float, float]] = None  # m, finger joint positions (each closing inward)
    touch: Optional[bool] = None
    effort_ratios: Mapping[str, float] = field(default_factory=dict)  # joint -> peak |effort| / limit
    effort_stamp: float = -math.inf  # s, stamp of the /diagnostics those come from
    target: Optional[TargetEstimate] = None  # the latest perceived target
    command: Optional[Command] = None  # a new command, this step only
    plan: Optional[GraspPlan] = None  # the planner's answer to the last RequestPlan


@dataclass(frozen=True)
class SendTrajectory:
    trajectory: JointTrajectory


@dataclass(frozen=True)
class SetGripper:
    opening: float  # m, pad-to-pad


@dataclass(frozen=True)
class RequestPlan:
    """Plan a grasp of ``target`` (map) with the arm starting at ``start``."""
    target: np.ndarray  # (3,) m, map
    start: np.ndarray  # (n,) joints
    refine: bool  # a re-plan at the pre-grasp from a closer view


Action = Union[SendTrajectory, SetGripper, RequestPlan]


@dataclass(frozen=True)
class PhaseConfig:
    """Tolerances, deadlines and thresholds of the sequence. Units: m, rad, s."""
    joint_tolerance: Tuple[float, ...] = (0.01, 0.03, 0.03, 0.03, 0.03, 0.05)  # m / rad, per chain joint
    motion_slack: float = 3.0  # s, a motion's deadline after its trajectory's duration
    planning_timeout: float = 2.0  # s, for the planner's answer
    closing_timeout: float = 3.0  # s
    release_timeout: float = 3.0  # s
    settle_time: float = 0.3  # s, a finger condition must hold this long to count
    hold_time: float = 3.0  # s, held at the lift pose before the verdict
    verify_timeout: float = 2.0  # s after hold_time to get /diagnostics covering the hold
    opening_tolerance: float = 0.01  # m, pads within this of the cylinder's width when holding
    open_tolerance: float = 0.01  # m, pads within this of fully open
    missed_opening: float = 0.04  # m, pads closed below this with no touch: a missed grasp
    effort_limit: float = 0.99  # effort ratio (|effort| / limit) that counts as at the limit
    effort_joints: Tuple[str, ...] = ("lift_joint", "arm_base_joint", "shoulder_joint", "elbow_joint",
                                      "wrist_pitch_joint", "wrist_roll_joint", "left_finger_joint",
                                      "right_finger_joint")
    refine_threshold: float = 0.01  # m, a newer estimate this far from the plan's target: re-plan
    refine_wait: float = 1.0  # s at the pre-grasp waiting for an estimate newer than the arrival
    max_refinements: int = 2
    touch_aborts_approach: bool = True  # touch before the grasp pose: retreat (the pads hit something)
    carry_pose: Tuple[float, ...] = CARRY_POSE


@dataclass(frozen=True)
class PhaseContext:
    """What the machine needs of the robot, fixed for a run."""
    joint_names: Tuple[str, ...]  # chain order
    velocity_limits: np.ndarray  # (n,) rad/s or m/s
    finger_open_gap: float  # m, pad opening with the finger joints at 0
    lower: Optional[np.ndarray] = None  # (n,) joint limits: held poses are clipped into them
    upper: Optional[np.ndarray] = None
    open_opening: float = 0.11  # m
    close_opening: float = 0.03  # m
    hold_opening: float = 0.08  # m, where the pads stop on the cylinder
    config: PhaseConfig = field(default_factory=PhaseConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)

    def clip(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if self.lower is not None and self.upper is not None:
            q = np.clip(q, self.lower, self.upper)
        return q

    def opening(self, fingers: Optional[Tuple[float, float]]) -> Optional[float]:
        return None if fingers is None else self.finger_open_gap - float(sum(fingers))


@dataclass(frozen=True)
class GraspState:
    phase: Phase = Phase.IDLE
    since: float = 0.0  # s, when this phase began
    deadline: float = math.inf  # s, the phase fails after this
    goal_stamp: float = math.nan  # s, stamp of the command being served
    target: Optional[np.ndarray] = None  # (3,) map, the estimate the plan is for
    target_stamp: float = -math.inf  # s
    plan: Optional[GraspPlan] = None
    commanded: Optional[np.ndarray] = None  # the last trajectory's final joints
    reason: str = ""  # why the last grasp failed (or was cancelled)
    refinements: int = 0
    condition: str = ""  # the finger condition being timed ("held", "missed", "lost", "open")
    condition_since: float = math.nan  # s
    arrived: float = math.nan  # s, arrival at the pre-grasp


Result = Tuple[GraspState, Tuple[Action, ...]]


# ---------------------------------------------------------------- helpers
def _enter(state: GraspState, phase: Phase, now: float, deadline: float = math.inf, **changes) -> GraspState:
    return replace(state, phase=phase, since=now, deadline=deadline, condition="", condition_since=math.nan,
                   **changes)


def _start(state: GraspState, obs: Observation) -> Optional[np.ndarray]:
    """Where the next trajectory starts: the last command (the controller's target), else
    the measured joints."""
    if state.commanded is not None:
        return state.commanded
    return None if obs.joints is None else np.asarray(obs.joints, dtype=float)


def _move(state: GraspState, obs: Observation, ctx: PhaseContext, waypoints: Sequence[np.ndarray],
          phase: Phase, **changes) -> Result:
    """Enter ``phase`` moving through ``waypoints`` (from the current start)."""
    start = _start(state, obs)
    if start is None:
        return _fail(state, obs, "no /joint_states yet: cannot move the arm")
    traj = time_parameterize([ctx.clip(start)] + [ctx.clip(w) for w in waypoints], ctx.velocity_limits,
                             ctx.joint_names, ctx.trajectory)
    deadline = obs.time + traj.duration + ctx.config.motion_slack
    new = _enter(state, phase, obs.time, deadline, commanded=traj.final, **changes)
    return new, (SendTrajectory(traj),)


def _hold_here(state: GraspState, obs: Observation, ctx: PhaseContext) -> Tuple[Action, ...]:
    """Stop the arm where /joint_states says it is."""
    if obs.joints is None:
        return ()
    q = ctx.clip(obs.joints)  # measured joints are noisy: a hold inside the limits
    traj = time_parameterize([q], ctx.velocity_limits, ctx.joint_names, ctx.trajectory)
    return (SendTrajectory(traj),)


def _fail(state: GraspState, obs: Observation, reason: str, ctx: Optional[PhaseContext] = None,
          stop: bool = False) -> Result:
    actions = _hold_here(state, obs, ctx) if (stop and ctx is not None) else ()
    commanded = np.asarray(obs.joints, dtype=float) if (stop and obs.joints is not None) else state.commanded
    return _enter(state, Phase.FAILED, obs.time, reason=reason, commanded=commanded), actions


def _retreat(state: GraspState, obs: Observation, ctx: PhaseContext, reason: str, back_off: bool = True) -> Result:
    """Open the pads and back off to the pre-grasp (the approach path reversed); with
    ``back_off`` False (the grasp slipped above the table) only open, where the arm is."""
    plan = state.plan
    if plan is None or plan.pregrasp is None:
        return _fail(state, obs, reason, ctx, stop=True)
    measured = obs.joints if obs.joints is not None else state.commanded
    if measured is None:
        return _fail(state, obs, reason)
    here = ctx.clip(measured)
    if back_off:
        path = [np.asarray(q) for q in reversed(plan.approach_path)] if plan.approach_path else [plan.pregrasp.joints]
    else:
        path = [here]
    # start from where the arm is, not from where it was sent
    new, actions = _move(replace(state, commanded=here), obs, ctx, path, Phase.RETREATING, reason=reason)
    return new, (SetGripper(ctx.open_opening),) + actions


def _at(obs: Observation, target: Optional[np.ndarray], ctx: PhaseContext) -> bool:
    return (obs.joints is not None and target is not None
            and reached(obs.joints, target, ctx.config.joint_tolerance))


def _effort_violation(state: GraspState, obs: Observation, ctx: PhaseContext) -> str:
    """A watched joint at its effort limit in /diagnostics stamped in this phase ("" if none)."""
    if obs.effort_stamp < state.since:
        return ""
    over = {n: r for n, r in obs.effort_ratios.items()
            if n in ctx.config.effort_joints and r >= ctx.config.effort_limit}
    if not over:
        return ""
    name = max(over, key=over.get)
    return f"effort limit: {name} at {over[name]:.0%} of its limit"


def _dwell(state: GraspState, name: str, holds: bool, now: float) -> Tuple[GraspState, float]:
    """Track how long condition ``name`` has held: (state, seconds it has held)."""
    if not holds:
        if state.condition == name:
            return replace(state, condition="", condition_since=math.nan), 0.0
        return state, 0.0
    if state.condition != name:
        return replace(state, condition=name, condition_since=now), 0.0
    return state, now - state.condition_since


def _holding(obs: Observation, ctx: PhaseContext) -> Optional[bool]:
    """True when touch is on and the pads sit at the cylinder's width (None: no data)."""
    opening = ctx.opening(obs.fingers)
    if opening is None or obs.touch is None:
        return None
    return bool(obs.touch) and abs(opening - ctx.hold_opening) <= ctx.config.opening_tolerance


# ---------------------------------------------------------------- the transition function
def step(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    """One transition: the next state and the actions to carry out now."""
    if obs.time < state.since:  # time went back: a sim reset or a bag loop
        return GraspState(since=obs.time, reason="sim time went back: reset"), ()
    cmd = obs.command
    if cmd is not None:
        return _on_command(state, obs, ctx, cmd)
    handler = _HANDLERS.get(state.phase)
    return handler(state, obs, ctx) if handler else (state, ())


def _on_command(state: GraspState, obs: Observation, ctx: PhaseContext, cmd: Command) -> Result:
    state = replace(state, goal_stamp=cmd.stamp)
    if cmd.kind is CommandKind.CANCEL:
        commanded = np.asarray(obs.joints, dtype=float) if obs.joints is not None else state.commanded
        return (_enter(state, Phase.IDLE, obs.time, reason="cancelled", commanded=commanded),
                _hold_here(state, obs, ctx))
    if cmd.kind is CommandKind.STOW:
        start = _start(state, obs)
        if start is None:
            return _fail(state, obs, "no /joint_states yet: cannot stow")
        carry = np.asarray(ctx.config.carry_pose, dtype=float)
        up = np.array(start, dtype=float)
        up[0] = max(up[0], carry[0])  # raise the lift first: the gripper leaves straight up
        return _move(state, obs, ctx, [up, carry], Phase.STOWING, reason="")
    if cmd.kind is CommandKind.PLACE:
        if state.phase is not Phase.SUCCEEDED or state.plan is None or not state.plan.lift_path:
            return _fail(state, obs, f"place: nothing held (arm {state.phase.value})")
        path = [np.asarray(q) for q in reversed(state.plan.lift_path)][1:] or [state.plan.grasp.joints]
        return _move(state, obs, ctx, path, Phase.PLACING, reason="")
    if cmd.kind is CommandKind.RELEASE:
        return (_enter(state, Phase.RELEASING, obs.time, obs.time + ctx.config.release_timeout, reason=""),
                (SetGripper(ctx.open_opening),))
    # grasp
    target = cmd.target
    stamp = cmd.stamp
    if target is None and obs.target is not None:
        target, stamp = obs.target.position, obs.target.stamp
    if target is None:
        return _fail(state, obs, "no target estimate to grasp")
    state = replace(state, target=np.asarray(target, dtype=float), target_stamp=stamp, plan=None,
                    refinements=0, reason="")
    return _request_plan(state, obs, ctx, refine=False)


def _request_plan(state: GraspState, obs: Observation, ctx: PhaseContext, refine: bool) -> Result:
    start = _start(state, obs)
    new = _enter(state, Phase.PLANNING, obs.time, obs.time + ctx.config.planning_timeout)
    if start is None:
        return replace(new, condition="no_joints"), ()  # asked once /joint_states arrives
    return new, (RequestPlan(state.target, np.array(start), refine),)


def _planning(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    if obs.plan is None:
        if obs.time > state.deadline:
            return _fail(state, obs, "planning timed out")
        if state.condition == "no_joints" and obs.joints is not None:
            return (replace(state, condition=""),
                    (RequestPlan(state.target, np.array(obs.joints, dtype=float), state.refinements > 0),))
        return state, ()
    plan = obs.plan
    if not plan.ok:
        return _fail(replace(state, plan=None), obs, f"no grasp: {plan.reason}")
    path = [np.asarray(q) for q in plan.transit_path[1:]] if plan.transit_path else [plan.pregrasp.joints]
    new, actions = _move(replace(state, plan=plan), obs, ctx, path, Phase.PRE_GRASP, arrived=math.nan)
    return new, (SetGripper(ctx.open_opening),) + actions


def _pre_grasp(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    cfg = ctx.config
    plan = state.plan
    if cfg.touch_aborts_approach and obs.touch:
        return _fail(state, obs, "touched something on the way to the pre-grasp", ctx, stop=True)
    opening = ctx.opening(obs.fingers)
    is_open = opening is not None and opening >= ctx.open_opening - cfg.open_tolerance
    if not (_at(obs, plan.pregrasp.joints, ctx) and is_open):
        if obs.time > state.deadline:
            return _fail(state, obs, "pre_grasp: the arm did not reach the pre-grasp pose in time", ctx, stop=True)
        return state, ()
    if math.isnan(state.arrived):
        state = replace(state, arrived=obs.time)
    est = obs.target
    newer = est is not None and est.stamp > state.target_stamp
    if newer and state.refinements < cfg.max_refinements:
        moved = float(np.linalg.norm(np.asarray(est.position) - state.target))
        if moved > cfg.refine_threshold:
            refined = replace(state, target=np.asarray(est.position, dtype=float), target_stamp=est.stamp,
                              refinements=state.refinements + 1)
            return _request_plan(refined, obs, ctx, refine=True)
    fresh = est is not None and est.stamp >= state.arrived
    if not fresh and obs.time - state.arrived < cfg.refine_wait:
        return state, ()  # wait a little for a view from here
    path = [np.asarray(q) for q in plan.approach_path[1:]] or [plan.grasp.joints]
    return _move(state, obs, ctx, path, Phase.DESCENDING)


def _descending(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    if ctx.config.touch_aborts_approach and obs.touch:
        return _retreat(state, obs, ctx, "touched the target while descending")
    if _at(obs, state.plan.grasp.joints, ctx):
        return (_enter(state, Phase.CLOSING, obs.time, obs.time + ctx.config.closing_timeout),
                (SetGripper(ctx.close_opening),))
    if obs.time > state.deadline:
        return _retreat(state, obs, ctx, "descending: the arm did not reach the grasp pose in time")
    return state, ()


def _closing(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    cfg = ctx.config
    opening = ctx.opening(obs.fingers)
    held = _holding(obs, ctx)
    missed = opening is not None and obs.touch is False and opening <= cfg.missed_opening
    if held:
        state, held_for = _dwell(state, "held", True, obs.time)
        if held_for >= cfg.settle_time:
            path = [np.asarray(q) for q in state.plan.lift_path[1:]] or [state.plan.lift.joints]
            return _move(state, obs, ctx, path, Phase.LIFTING)
        return state, ()
    if missed:
        state, missed_for = _dwell(state, "missed", True, obs.time)
        if missed_for >= cfg.settle_time:
            return _retreat(state, obs, ctx, f"missed grasp: pads closed to {opening:.3f} m with no touch")
        return state, ()
    state, _ = _dwell(state, state.condition, False, obs.time)
    if obs.time > state.deadline:
        shown = "unknown" if opening is None else f"{opening:.3f} m"
        return _retreat(state, obs, ctx, f"closing timed out: pads at {shown}, touch {obs.touch}")
    return state, ()


def _lost(state: GraspState, obs: Observation, ctx: PhaseContext) -> Tuple[GraspState, str]:
    """Tracks a slip: (state, reason) with reason "" while the grasp holds."""
    held = _holding(obs, ctx)
    state, lost_for = _dwell(state, "lost", held is False, obs.time)
    if lost_for >= ctx.config.settle_time:
        opening = ctx.opening(obs.fingers)
        return state, f"pads at {opening:.3f} m, touch {obs.touch}"
    return state, ""


def _lifting(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    effort = _effort_violation(state, obs, ctx)
    if effort:
        return _fail(state, obs, f"lifting: {effort}", ctx, stop=True)
    state, lost = _lost(state, obs, ctx)
    if lost:
        return _retreat(state, obs, ctx, f"slipped while lifting: {lost}", back_off=False)
    if _at(obs, state.plan.lift.joints, ctx):
        return _enter(state, Phase.HOLDING, obs.time, obs.time + ctx.config.hold_time + ctx.config.verify_timeout), ()
    if obs.time > state.deadline:
        return _fail(state, obs, "lifting: the arm did not reach the lift pose in time", ctx, stop=True)
    return state, ()


def _holding_phase(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    effort = _effort_violation(state, obs, ctx)
    if effort:
        return _fail(state, obs, f"holding: {effort}", ctx, stop=True)
    state, lost = _lost(state, obs, ctx)
    if lost:
        return _retreat(state, obs, ctx, f"slipped while holding: {lost}", back_off=False)
    if obs.time - state.since < ctx.config.hold_time:
        return state, ()
    # verdict: still held, and diagnostics from the hold show no joint at its limit
    if _holding(obs, ctx) and obs.effort_stamp >= state.since:
        return _enter(state, Phase.SUCCEEDED, obs.time, reason=""), ()
    if obs.time > state.deadline:
        why = "no /diagnostics during the hold" if obs.effort_stamp < state.since else "grasp not verified"
        return _fail(state, obs, f"holding: {why}")
    return state, ()


def _retreating(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    opening = ctx.opening(obs.fingers)
    is_open = opening is not None and opening >= ctx.open_opening - ctx.config.open_tolerance
    if _at(obs, state.commanded, ctx) and is_open:
        return _enter(state, Phase.FAILED, obs.time), ()
    if obs.time > state.deadline:
        return _fail(state, obs, f"{state.reason} (the retreat timed out)", ctx, stop=True)
    return state, ()


def _stowing(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    if _at(obs, state.commanded, ctx):
        return _enter(state, Phase.IDLE, obs.time), ()
    if obs.time > state.deadline:
        return _fail(state, obs, "stowing: the arm did not reach the carry pose in time", ctx, stop=True)
    return state, ()


def _releasing(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    opening = ctx.opening(obs.fingers)
    if opening is not None and opening >= ctx.open_opening - ctx.config.open_tolerance:
        return _enter(state, Phase.IDLE, obs.time), ()
    if obs.time > state.deadline:
        return _fail(state, obs, "releasing: the pads did not open in time")
    return state, ()


def _placing(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    if _at(obs, state.commanded, ctx):
        return (_enter(state, Phase.OPENING, obs.time, obs.time + ctx.config.release_timeout),
                (SetGripper(ctx.open_opening),))
    if obs.time > state.deadline:
        return _fail(state, obs, "placing: the arm did not reach the place pose in time", ctx, stop=True)
    return state, ()


def _opening(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    opening = ctx.opening(obs.fingers)
    if opening is not None and opening >= ctx.open_opening - ctx.config.open_tolerance:
        path = [np.asarray(q) for q in reversed(state.plan.approach_path)][1:] or [state.plan.pregrasp.joints]
        return _move(state, obs, ctx, path, Phase.LEAVING)
    if obs.time > state.deadline:
        return _fail(state, obs, "placing: the pads did not open in time")
    return state, ()


def _leaving(state: GraspState, obs: Observation, ctx: PhaseContext) -> Result:
    if _at(obs, state.commanded, ctx):
        return _enter(state, Phase.SUCCEEDED, obs.time, reason=""), ()
    if obs.time > state.deadline:
        return _fail(state, obs, "placing: the arm did not leave the object in time", ctx, stop=True)
    return state, ()


_HANDLERS = {
    Phase.PLANNING: _planning,
    Phase.PRE_GRASP: _pre_grasp,
    Phase.DESCENDING: _descending,
    Phase.CLOSING: _closing,
    Phase.LIFTING: _lifting,
    Phase.HOLDING: _holding_phase,
    Phase.RETREATING: _retreating,
    Phase.STOWING: _stowing,
    Phase.RELEASING: _releasing,
    Phase.PLACING: _placing,
    Phase.OPENING: _opening,
    Phase.LEAVING: _leaving,
}


def status_of(state: GraspState, obs: Optional[Observation] = None, ctx: Optional[PhaseContext] = None) -> dict:
    """The /arm/status JSON object: state, reason, goal_stamp and what the plan chose."""
    out = {"state": state.phase.value, "reason": state.reason if state.phase in (Phase.FAILED, Phase.IDLE,
                                                                                  Phase.RETREATING) else "",
           "goal_stamp": None if math.isnan(state.goal_stamp) else state.goal_stamp,
           "grasp": state.plan.candidate if state.plan is not None else "",
           "refinements": state.refinements}
    if state.plan is not None and state.plan.ok:
        out["margin_m"] = round(state.plan.margin, 4)
        # the TCP positions (base_link) the validated solves reach: what execution is judged by
        out["tcp_targets"] = {wp.name: [round(float(v), 4) for v in wp.target.position]
                              for wp in (state.plan.pregrasp, state.plan.grasp, state.plan.lift) if wp is not None}
    if obs is not None and ctx is not None:
        held = _holding(obs, ctx)
        out["holding"] = bool(held) if held is not None else False
    return out
