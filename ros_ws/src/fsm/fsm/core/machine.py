"""The mission as a pure transition function: ``step(memory, observation, config)`` ->
``(memory, actions)``.

The node turns topics into an :class:`Observation` once per control instant (sim time,
the pose estimate, the table, the perceived target, the knowledge base's answers, the
planner's and the arm's status) and turns the returned actions into messages. Nothing
here reads a clock or keeps hidden state: the same observations give the same states,
at the same sim times, and every transition is unit-tested without ROS.

States (:class:`State`) and what makes them end:

- IDLE: until the pose and the map are known (then the arm is stowed for driving).
- SEARCH: visits viewpoints (turn to the table where it stands, then the table's sides,
  nearest first, dwelling at each) until the knowledge base finds the goal object on the
  table (``target_found``); none left: FAILURE target_lost.
- NAVIGATE: drives to the base pose arm_control chose for the current estimate (sent
  again when that pose moves), until the planner succeeds; until arm_control has placed
  the base, toward the table edge nearest the target (``head_start_m`` out from it).
- APPROACH: straight on to GRASP where ``can_grasp`` holds (the base within the tolerance
  its pose was validated for); else the base pose again (a refined estimate moved it),
  then waits for ``can_grasp``
  (the arm's reach from where the base stands); the base pose may be sent again
  ``approach_max_adjust`` times as the closer look refines it.
- GRASP: one arm goal (the target's centre) until the arm is lifting or holding.
- LIFT: until the arm reports the hold verified (succeeded).
- PLACE: one place command (the cylinder goes back where it was picked, a spot now free)
  until the arm reports it done.
- SUCCESS, and FAILURE with ``final`` set: the end.

One timeout path: every state but FAILURE has its timeout (``<state>_timeout_s``), checked
before the state's own logic; the mission budget is checked before that. FAILURE counts
every entry (``failures``, and ``failures_since_progress``, cleared only when the mission
gets further than ever before), waits ``recovery_pause_s`` and recovers by category
(:data:`RECOVERY`); after ``max_failures_without_progress`` entries it makes a structured
reset instead: counters and search cleared, arm stowed, back to SEARCH.
"""
from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Tuple, Union

from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Table, Walls

from .config import FsmConfig
from .geometry import head_start, moved, search_viewpoints

NS = 1_000_000_000


class State(enum.Enum):
    IDLE = "idle"
    SEARCH = "search"
    NAVIGATE = "navigate"
    APPROACH = "approach"
    GRASP = "grasp"
    LIFT = "lift"
    PLACE = "place"
    SUCCESS = "success"
    FAILURE = "failure"


class Failure(enum.Enum):
    NAVIGATION = "navigation_failed"  # the planner failed the goal (no path, timeout, ...)
    STUCK = "stuck"  # the planner gave up after its stuck recoveries
    GRASP_MISSED = "grasp_missed"  # the arm closed on nothing or lost the object
    UNREACHABLE = "unreachable"  # at the base pose the grasp is still out of reach
    TARGET_LOST = "target_lost"  # no viewpoint showed it, or the estimate vanished
    PLACE_FAILED = "place_failed"
    TIMEOUT = "timeout"  # a state's own timeout
    MISSION_TIMEOUT = "mission_timeout"  # the mission budget: final


# the state each failure recovers to (after recovery_pause_s)
RECOVERY: Dict[Failure, State] = {
    Failure.NAVIGATION: State.SEARCH,  # the planner already backed off; search again
    Failure.STUCK: State.SEARCH,
    Failure.GRASP_MISSED: State.APPROACH,  # the arm re-opened and backed off; look and retry
    Failure.UNREACHABLE: State.NAVIGATE,  # drive to the (re-)chosen base pose again
    Failure.TARGET_LOST: State.SEARCH,
    Failure.PLACE_FAILED: State.PLACE,
    Failure.TIMEOUT: State.SEARCH,
}

STAGE = {State.IDLE: 0, State.SEARCH: 1, State.NAVIGATE: 2, State.APPROACH: 3, State.GRASP: 4,
         State.LIFT: 5, State.PLACE: 6, State.SUCCESS: 7}
ARM_GRASPING = ("lifting", "holding")  # arm phases after the fingers closed on the object
# planner reasons that leave the base stopped near its goal, only outside the planner's own
# (centimetre) tolerance: the arm's reach (can_grasp) decides, as after a success
NEAR_ENOUGH = ("missed_tolerance",)


# ---------------------------------------------------------------------- observations
@dataclass(frozen=True)
class GoalStatus:
    """The planner's /navigate/status or the arm's /arm/status, reduced to what the FSM
    uses: ``state`` (planner state or arm phase), ``reason``, ``goal_stamp`` (ns)."""
    state: str
    reason: str = ""
    goal_stamp: int = 0
    stamp_ns: int = 0  # the status's own instant


@dataclass(frozen=True)
class Observation:
    t_ns: int  # sim time of this control instant
    pose: Optional[Pose2D] = None  # the pose estimate (map)
    table: Optional[Table] = None  # from /semantic_map
    walls: Optional[Walls] = None
    target: Optional[Tuple[float, float, float]] = None  # latest perceived target centre (map)
    target_found: bool = False  # KB: the goal object is detected on the table
    can_grasp: bool = False  # KB: affordance, gripper opening and reach from the base pose
    base_goal: Optional[Pose2D] = None  # arm_control's base placement for the estimate
    nav: Optional[GoalStatus] = None
    arm: Optional[GoalStatus] = None


# ---------------------------------------------------------------------- actions
@dataclass(frozen=True)
class NavGoal:
    pose: Pose2D
    stamp_ns: int


@dataclass(frozen=True)
class NavCancel:
    stamp_ns: int


@dataclass(frozen=True)
class ArmGoal:
    target: Tuple[float, float, float]
    stamp_ns: int


@dataclass(frozen=True)
class ArmCommand:
    command: str  # stow, place, abort
    stamp_ns: int
    target: Optional[Tuple[float, float, float]] = None  # place: where the object goes


Action = Union[NavGoal, NavCancel, ArmGoal, ArmCommand]


# ---------------------------------------------------------------------- memory
@dataclass(frozen=True)
class Memory:
    state: State = State.IDLE
    entered_ns: int = 0
    start_ns: Optional[int] = None
    failures: int = 0  # every entry into FAILURE
    failures_since_progress: int = 0
    resets: int = 0  # structured resets
    best_stage: int = 0
    failure: Optional[Failure] = None  # the last failure
    reason: str = ""  # its detail
    final: bool = False
    history: Tuple[Tuple[str, int, str], ...] = ()  # (state, entered at ns, reason)
    viewpoints: Tuple[Pose2D, ...] = ()
    viewpoint: int = 0
    nav_goal: Optional[NavGoal] = None  # the goal the planner works on for this state
    head_start: bool = False  # nav_goal is NAVIGATE's head start, not the base goal
    reached_ns: Optional[int] = None  # when that goal succeeded
    adjustments: int = 0
    arm_stamp: Optional[int] = None  # the arm goal/command this state waits for
    picked: Optional[Tuple[float, float, float]] = None  # where the grasp was made
    resent: int = 0  # goals sent again because their node lost them (crash recovery)

    @property
    def terminal(self) -> bool:
        return self.state is State.SUCCESS or (self.state is State.FAILURE and self.final)

    def time_in_state_s(self, t_ns: int) -> float:
        return (t_ns - self.entered_ns) / NS


Result = Tuple[Memory, List[Action]]


def _enter(mem: Memory, state: State, t: int, why: str = "", **changes) -> Memory:
    """``mem`` in ``state`` from ``t`` on (``why`` goes into the history), the per-state
    fields cleared, the progress count cleared when no state this far was reached before."""
    best, since = mem.best_stage, mem.failures_since_progress
    if STAGE.get(state, -1) > best:
        best, since = STAGE[state], 0
    fields = dict(state=state, entered_ns=t, best_stage=best, failures_since_progress=since,
                  history=mem.history + ((state.value, t, why),), nav_goal=None, head_start=False,
                  reached_ns=None, adjustments=0, arm_stamp=None)
    fields.update(changes)
    return dataclasses.replace(mem, **fields)


def _fail(mem: Memory, t: int, failure: Failure, reason: str = "", final: bool = False) -> Result:
    actions: List[Action] = []
    if mem.nav_goal is not None:
        actions.append(NavCancel(t))
    if mem.state in (State.GRASP, State.LIFT, State.PLACE) and failure is Failure.TIMEOUT:
        actions.append(ArmCommand("abort", t))
    text = f"{failure.value}: {reason}" if reason else failure.value
    new = _enter(mem, State.FAILURE, t, text, failures=mem.failures + 1,
                 failures_since_progress=mem.failures_since_progress + 1, failure=failure,
                 reason=reason, final=final)
    return new, actions


def _status_of(status: Optional[GoalStatus], stamp: Optional[int]) -> Optional[GoalStatus]:
    """``status`` if it refers to the goal stamped ``stamp`` (never a stale one)."""
    return status if status is not None and stamp is not None and status.goal_stamp == stamp else None


def _send_nav(mem: Memory, pose: Pose2D, t: int, head: bool = False) -> Result:
    goal = NavGoal(pose, t)
    return dataclasses.replace(mem, nav_goal=goal, head_start=head, reached_ns=None), [goal]


def _nav_failure(status: GoalStatus) -> Failure:
    return Failure.STUCK if status.reason == "stuck" else Failure.NAVIGATION


# ---------------------------------------------------------------------- the states
def _idle(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    if obs.pose is None or obs.table is None or obs.walls is None:
        return mem, []
    return _search_entry(mem, obs, cfg, [ArmCommand("stow", obs.t_ns)])


def _search_entry(mem: Memory, obs: Observation, cfg: FsmConfig, actions: List[Action],
                  reason: str = "") -> Result:
    new = _enter(mem, State.SEARCH, obs.t_ns, reason, viewpoint=0, viewpoints=tuple(
        search_viewpoints(obs.table, obs.walls, obs.pose, cfg.search_distance_m, cfg.room_margin_m)))
    return new, actions


def _search(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    t = obs.t_ns
    if obs.target_found:
        actions: List[Action] = [NavCancel(t)] if mem.nav_goal is not None else []
        return _enter(mem, State.NAVIGATE, t, "target found"), actions
    if mem.nav_goal is None:
        return _send_nav(mem, mem.viewpoints[mem.viewpoint], t)
    status = _status_of(obs.nav, mem.nav_goal.stamp_ns)
    done = status is not None and status.state in ("failed", "canceled")
    if status is not None and status.state == "succeeded":
        if mem.reached_ns is None:
            return dataclasses.replace(mem, reached_ns=t), []
        done = (t - mem.reached_ns) / NS >= cfg.search_dwell_s
    if not done:
        return mem, []
    if mem.viewpoint + 1 >= len(mem.viewpoints):
        return _fail(dataclasses.replace(mem, nav_goal=None), t, Failure.TARGET_LOST,
                     f"not seen from {len(mem.viewpoints)} viewpoints")
    nxt = dataclasses.replace(mem, viewpoint=mem.viewpoint + 1)
    return _send_nav(nxt, nxt.viewpoints[nxt.viewpoint], t)


def _navigate(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    t = obs.t_ns
    if obs.base_goal is None:  # arm_control has not placed the base yet (the timeout bounds this)
        return _head_start(mem, obs, cfg)
    goal = obs.base_goal
    if mem.nav_goal is None or mem.head_start or moved(goal, mem.nav_goal.pose, cfg.goal_resend_m,
                                                       cfg.goal_resend_rad):
        return _send_nav(mem, goal, t)
    status = _status_of(obs.nav, mem.nav_goal.stamp_ns)
    if status is None or status.state == "active":
        return mem, []
    if status.state == "succeeded" or status.reason in NEAR_ENOUGH:
        return _enter(mem, State.APPROACH, t), []
    return _fail(mem, t, _nav_failure(status), status.reason)


def _head_start(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    """Before the base goal: one goal toward the table edge nearest the target, so the base
    is on its way while arm_control places it; whatever the planner says of it, NAVIGATE
    waits for the base goal."""
    if mem.nav_goal is not None or obs.target is None or cfg.head_start_m <= 0.0:
        return mem, []
    pose = head_start(obs.table, obs.target, cfg.head_start_m)
    if not obs.walls.contains(pose.x, pose.y, cfg.room_margin_m):
        return mem, []
    return _send_nav(mem, pose, obs.t_ns, head=True)


def _approach(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    t = obs.t_ns
    if obs.target is None or obs.base_goal is None:
        return _fail(mem, t, Failure.TARGET_LOST, "no target estimate")
    if mem.nav_goal is None:
        if obs.can_grasp:  # already within the tolerance the base pose was validated for
            return _enter(mem, State.GRASP, t, arm_stamp=t, picked=obs.target), [ArmGoal(obs.target, t)]
        return _send_nav(mem, obs.base_goal, t)
    status = _status_of(obs.nav, mem.nav_goal.stamp_ns)
    if status is not None and status.state not in ("active", "succeeded") and status.reason not in NEAR_ENOUGH:
        return _fail(mem, t, _nav_failure(status), status.reason)
    reached = status is not None and (status.state == "succeeded" or status.reason in NEAR_ENOUGH)
    if reached and obs.can_grasp:
        goal = ArmGoal(obs.target, t)
        return _enter(mem, State.GRASP, t, arm_stamp=t, picked=obs.target), [goal]
    if moved(obs.base_goal, mem.nav_goal.pose, cfg.goal_resend_m, cfg.goal_resend_rad) \
            and mem.adjustments < cfg.approach_max_adjust:
        new, actions = _send_nav(mem, obs.base_goal, t)
        return dataclasses.replace(new, adjustments=mem.adjustments + 1), actions
    if not reached:
        return mem, []
    if mem.reached_ns is None:
        return dataclasses.replace(mem, reached_ns=t), []
    if (t - mem.reached_ns) / NS >= cfg.approach_look_s:
        return _fail(mem, t, Failure.UNREACHABLE, "can_grasp does not hold at the base pose")
    return mem, []


def _arm_wait(mem: Memory, obs: Observation, passed: Callable[[GoalStatus], bool], on_pass: Callable[[], Result],
              failure: Failure) -> Result:
    status = _status_of(obs.arm, mem.arm_stamp)
    if status is None:
        return mem, []
    if status.state == "failed":
        return _fail(mem, obs.t_ns, failure, status.reason)
    return on_pass() if passed(status) else (mem, [])


def _grasp(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    if mem.arm_stamp is None:  # entered by a recovery: send the goal now
        if obs.target is None:
            return _fail(mem, obs.t_ns, Failure.TARGET_LOST, "no target estimate")
        return dataclasses.replace(mem, arm_stamp=obs.t_ns, picked=obs.target), [ArmGoal(obs.target, obs.t_ns)]
    stamp = mem.arm_stamp
    return _arm_wait(mem, obs, lambda s: s.state in ARM_GRASPING + ("succeeded",),
                     lambda: (_enter(mem, State.LIFT, obs.t_ns, arm_stamp=stamp), []), Failure.GRASP_MISSED)


def _place_command(mem: Memory, obs: Observation, cfg: FsmConfig) -> ArmCommand:
    """Put the cylinder back where it was picked (that spot on the table is free now)."""
    return ArmCommand("place", obs.t_ns, mem.picked)


def _lift(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    def place() -> Result:
        cmd = _place_command(mem, obs, cfg)
        return _enter(mem, State.PLACE, obs.t_ns, arm_stamp=cmd.stamp_ns), [cmd]
    return _arm_wait(mem, obs, lambda s: s.state == "succeeded", place, Failure.GRASP_MISSED)


def _place(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    if mem.arm_stamp is None:  # entered by a recovery
        cmd = _place_command(mem, obs, cfg)
        return dataclasses.replace(mem, arm_stamp=cmd.stamp_ns), [cmd]
    return _arm_wait(mem, obs, lambda s: s.state == "succeeded",
                     lambda: (_enter(mem, State.SUCCESS, obs.t_ns), []), Failure.PLACE_FAILED)


def _failure(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    t = obs.t_ns
    if mem.time_in_state_s(t) < cfg.recovery_pause_s:
        return mem, []
    if mem.failures_since_progress >= cfg.max_failures_without_progress:
        reset = dataclasses.replace(mem, failures_since_progress=0, best_stage=STAGE[State.SEARCH],
                                    resets=mem.resets + 1, picked=None)
        return _search_entry(reset, obs, cfg, [NavCancel(t), ArmCommand("stow", t)],
                             f"structured reset after {cfg.max_failures_without_progress} failures")
    target = RECOVERY[mem.failure]
    if target is State.SEARCH:
        return _search_entry(mem, obs, cfg, [], f"recovery from {mem.failure.value}")
    if target is State.PLACE and mem.picked is None:
        return _search_entry(mem, obs, cfg, [], f"recovery from {mem.failure.value}")
    return _enter(mem, target, t, f"recovery from {mem.failure.value}"), []


HANDLERS = {State.IDLE: _idle, State.SEARCH: _search, State.NAVIGATE: _navigate, State.APPROACH: _approach,
            State.GRASP: _grasp, State.LIFT: _lift, State.PLACE: _place, State.FAILURE: _failure}


def timeout_of(state: State, cfg: FsmConfig) -> Optional[float]:
    """The state's timeout (s), None for FAILURE (its pause ends it) and the end states."""
    return {State.IDLE: cfg.idle_timeout_s, State.SEARCH: cfg.search_timeout_s,
            State.NAVIGATE: cfg.navigate_timeout_s, State.APPROACH: cfg.approach_timeout_s,
            State.GRASP: cfg.grasp_timeout_s, State.LIFT: cfg.lift_timeout_s,
            State.PLACE: cfg.place_timeout_s}.get(state)


def _lost(status: Optional[GoalStatus], goal_stamp: int, cfg: FsmConfig) -> bool:
    """The node's status says 'idle' about no goal of ours, ``goal_lost_s`` after our goal
    was sent: it lost the goal (a restarted node starts idle)."""
    return (status is not None and status.state == "idle" and status.goal_stamp != goal_stamp
            and status.stamp_ns - goal_stamp > cfg.goal_lost_s * NS)


def _resend_lost(mem: Memory, obs: Observation, cfg: FsmConfig) -> Optional[Result]:
    """Crash recovery: the planner's or the arm's goal again, from the current state,
    when the node lost it; None when nothing was lost."""
    t = obs.t_ns
    if mem.nav_goal is not None and _lost(obs.nav, mem.nav_goal.stamp_ns, cfg):
        again = dataclasses.replace(mem, resent=mem.resent + 1)
        return _send_nav(again, mem.nav_goal.pose, t)  # a fresh plan from where the base stands
    if mem.arm_stamp is None or not _lost(obs.arm, mem.arm_stamp, cfg):
        return None
    mem = dataclasses.replace(mem, resent=mem.resent + 1)
    if mem.state is State.GRASP and obs.target is not None:
        return dataclasses.replace(mem, arm_stamp=t, picked=obs.target), [ArmGoal(obs.target, t)]
    if mem.state is State.PLACE:
        cmd = _place_command(mem, obs, cfg)
        return dataclasses.replace(mem, arm_stamp=cmd.stamp_ns), [cmd]
    if mem.state is State.LIFT:  # a new arm knows of no hold: grasp again through the recovery
        return _fail(mem, t, Failure.GRASP_MISSED, "the arm lost its goal (restarted)")
    return None


def step(mem: Memory, obs: Observation, cfg: FsmConfig) -> Result:
    """One control instant: the next memory and the actions to carry out now."""
    if mem.terminal:
        return mem, []
    t = obs.t_ns
    if mem.start_ns is None:
        mem = dataclasses.replace(mem, start_ns=t, entered_ns=t, history=((mem.state.value, t, ""),))
    if (t - mem.start_ns) / NS > cfg.mission_budget_s:
        new, actions = _fail(mem, t, Failure.MISSION_TIMEOUT, f"budget {cfg.mission_budget_s:g} s", final=True)
        return new, actions + ([ArmCommand("abort", t)] if mem.state in (State.GRASP, State.LIFT, State.PLACE) else [])
    limit = timeout_of(mem.state, cfg)
    if limit is not None and mem.time_in_state_s(t) > limit:
        return _fail(mem, t, Failure.TIMEOUT, f"{mem.state.value} took more than {limit:g} s")
    resent = _resend_lost(mem, obs, cfg)
    if resent is not None:
        return resent
    return HANDLERS[mem.state](mem, obs, cfg)
