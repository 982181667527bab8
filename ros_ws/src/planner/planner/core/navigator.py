"""One navigation goal's life: plan, follow, replan, recover, finish (ROS-free).

:class:`Navigator` is what ``planner_node`` drives: every input arrives with its stamp
(integer ns), every control instant calls :meth:`Navigator.step`, and everything it does
is a function of those stamped inputs (no clock of its own), so the same inputs give
the same commands.

States (``/navigate/status`` ``state``): :class:`NavState`; a goal goes IDLE -> ACTIVE ->
SUCCEEDED | FAILED | CANCELED, and a new goal from any state starts again at ACTIVE. While
ACTIVE the :class:`Phase` says whether the base follows its path or backs off after
being stuck. :func:`next_state` is the (pure) transition rule.

Units: m, rad, ns for stamps (s for durations in configs); poses in map.
"""
from __future__ import annotations

import bisect
import enum
import math
from dataclasses import dataclass, replace
from typing import List, Optional, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D, wrap_angle
from navgrasp_common.core.semantic_map import SemanticMap

from .config import PlannerConfig
from .costmap import Costmap
from .follower import Command, FollowerState, Mode, PathFollower, predict_pose
from .footprint import poses_clear_mask
from .global_planner import Path, PlanResult, plan_path, route_cost
from .progress import ProgressMonitor, Recovery, backoff_command, plan_recovery, plan_turn_clearance, turn_blocked

NS = 1_000_000_000
TURN_CHECK_MIN = 0.02  # rad, a turn on the spot with less left to turn is not checked for its sweep

# reasons of a FAILED status besides the PlanFailure codes
GOAL_NAN = "goal_nan"  # a goal coordinate or its orientation is NaN or infinite
UNKNOWN_FRAME = "unknown_frame"  # header.frame_id not 'map' (or '')
OUTSIDE_ROOM = "outside_room"  # the goal is outside the room's walls
NO_POSE = "no_pose"  # a goal before any pose estimate
NO_MAP = "no_map"  # a goal before the semantic map
STUCK = "stuck"  # still stuck after max_recoveries
TIMEOUT = "timeout"  # active longer than goal_timeout_s
MISSED_TOLERANCE = "missed_tolerance"  # the follower ran out of retries outside the goal tolerance


class NavState(enum.Enum):
    IDLE = "idle"
    ACTIVE = "active"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELED = "canceled"


class Phase(enum.Enum):
    FOLLOW = "follow"
    BACKOFF = "backoff"
    CLEAR = "clear"  # driving straight to where a turn on the spot is clear, then following on


class Event(enum.Enum):
    GOAL = "goal"  # a valid goal with a path
    REJECT = "reject"  # a goal refused, or a goal that failed
    CANCEL = "cancel"
    REACHED = "reached"


def next_state(state: NavState, event: Event) -> NavState:
    """The status after ``event``: a goal always starts ACTIVE, a rejection or failure is
    FAILED, a cancel of an active goal CANCELED (of anything else: IDLE), REACHED only
    from ACTIVE."""
    if event is Event.GOAL:
        return NavState.ACTIVE
    if event is Event.REJECT:
        return NavState.FAILED
    if event is Event.CANCEL:
        return NavState.CANCELED if state is NavState.ACTIVE else NavState.IDLE
    if event is Event.REACHED and state is NavState.ACTIVE:
        return NavState.SUCCEEDED
    return state


@dataclass(frozen=True)
class NavigatorConfig:
    replan_period_s: float = 1.0  # s between periodic replans while following
    # a periodic replan replaces the path only when it costs this fraction less than the
    # rest of the current one (two near-equal routes would otherwise take turns)
    replan_min_gain: float = 0.05
    goal_timeout_s: float = 180.0  # s a goal may stay active (0: never)
    pose_timeout_s: float = 0.5  # s without a fresh pose: the base is stopped
    predict_pose: bool = True  # carry the pose forward with the commands sent since its stamp
    actuation_latency_s: float = 0.02  # s, a command acts this long after its instant


@dataclass(frozen=True)
class Status:
    """What /navigate/status carries (see the package README)."""
    state: NavState = NavState.IDLE
    reason: str = ""
    message: str = ""
    goal_stamp_ns: int = 0
    goal: Optional[Pose2D] = None
    distance: Optional[float] = None  # m, base_link to the goal (at the last step)
    heading_error: Optional[float] = None  # rad
    replans: int = 0
    recoveries: int = 0
    retries: int = 0  # follower retreats at the goal

    def key(self) -> tuple:
        """What counts as a change (published at once): not the distance."""
        return (self.state, self.reason, self.goal_stamp_ns, self.replans, self.recoveries, self.retries)


class CommandHistory:
    """The commands sent (stamp ns, v, omega), to carry an old pose forward to now."""

    def __init__(self, keep_ns: int = 2 * NS) -> None:
        self.keep_ns = keep_ns
        self.items: List[Tuple[int, float, float]] = []

    def add(self, stamp_ns: int, v: float, omega: float) -> None:
        if self.items and stamp_ns < self.items[-1][0]:  # time went back (a reset): start over
            self.items.clear()
        self.items.append((stamp_ns, v, omega))
        cut = stamp_ns - self.keep_ns
        if self.items[0][0] < cut:
            del self.items[:bisect.bisect_left(self.items, cut, key=_stamp)]

    def predict(self, pose: Pose2D, pose_ns: int, target_ns: int, latency_ns: int, icr: float) -> Pose2D:
        """``pose`` (at ``pose_ns``) carried to ``target_ns``: the command stamped s acts from
        s + ``latency_ns`` until the next one does; before the first known command, none."""
        items = self.items
        t = pose_ns
        k = bisect.bisect_right(items, t - latency_ns, key=_stamp)  # the commands acting by t
        while t < target_ns:
            v, w = (items[k - 1][1], items[k - 1][2]) if k else (0.0, 0.0)
            nxt = min(target_ns, items[k][0] + latency_ns) if k < len(items) else target_ns
            pose = predict_pose(pose, v, w, (nxt - t) / NS, icr)
            t = nxt
            while k < len(items) and items[k][0] + latency_ns <= t:
                k += 1
        return pose


def _stamp(item: Tuple[int, float, float]) -> int:
    return item[0]


class Navigator:
    """The goal, its path, the follower, the progress watch and the recovery."""

    def __init__(self, cfg: PlannerConfig, nav: NavigatorConfig) -> None:
        self.cfg = cfg
        self.nav = nav
        self.costmap: Optional[Costmap] = None
        self.follower = PathFollower(cfg.follower)
        self.progress = ProgressMonitor(cfg.progress)
        self.history = CommandHistory()
        self.status = Status()
        self.path: Optional[Path] = None
        self.new_path = False  # a (re)plan since the node last published the path
        self.phase = Phase.FOLLOW
        self.recovery: Optional[Recovery] = None
        self._recovery_until_ns = 0
        self._turn_clearances = 0  # straight drives this goal made to clear a turn on the spot
        self._goal: Optional[Pose2D] = None
        self._goal_start_ns = 0
        self._last_plan_ns = 0
        self._path_revision = -1
        self._last_cmd: Tuple[float, float] = (0.0, 0.0)
        self.warnings: List[Tuple[str, str]] = []  # (key, text) for the node to log

    # ------------------------------------------------------------------ inputs
    def set_map(self, semantic_map: SemanticMap) -> None:
        self.costmap = Costmap(semantic_map, self.cfg.costmap)

    def scan(self, pose: Pose2D, ranges: Sequence[float], angles: Sequence[float], range_max: float,
             range_min: float) -> None:
        if self.costmap is not None:
            self.costmap.update(pose, ranges, angles, range_max, range_min)

    def reject(self, reason: str, message: str, stamp_ns: int, goal: Optional[Pose2D] = None) -> None:
        """A goal refused before it started: failed, the base stops."""
        self._stop_goal()
        self.status = Status(next_state(self.status.state, Event.REJECT), reason, message, stamp_ns, goal)

    def set_goal(self, goal: Pose2D, stamp_ns: int, now_ns: int, pose: Optional[Pose2D]) -> None:
        """Start (or preempt with) ``goal``; ``pose``: the current estimate (None: none yet)."""
        if not goal.is_finite():
            return self.reject(GOAL_NAN, f"goal {goal} is not finite", stamp_ns)
        if self.costmap is None:
            return self.reject(NO_MAP, "no /semantic_map yet", stamp_ns, goal)
        if not self.costmap.in_room(goal.x, goal.y):
            return self.reject(OUTSIDE_ROOM, f"goal ({goal.x:.2f}, {goal.y:.2f}) m is outside the room",
                               stamp_ns, goal)
        if pose is None:
            return self.reject(NO_POSE, "no pose estimate yet", stamp_ns, goal)
        # a goal replacing an active one takes over the base as it moves: the follower's
        # limits go on from the last command sent (as after a replan), not from rest
        moving = self.status.state is NavState.ACTIVE and self.follower.track is not None
        prev_t = self.follower.state.prev_t
        self._stop_goal()
        self.costmap.clear_blocked()
        self._goal, self._goal_start_ns = goal, now_ns
        self.status = Status(next_state(self.status.state, Event.GOAL), "", "", stamp_ns, goal)
        if moving:
            self.follower.state = FollowerState(v=self._last_cmd[0], omega=self._last_cmd[1], prev_t=prev_t)
        result = self._plan(pose, now_ns)
        if not result.ok:
            self._fail(result.failure.value, result.message)

    def cancel(self) -> None:
        was = self.status
        self._stop_goal()
        self.status = Status(next_state(was.state, Event.CANCEL), "", "", was.goal_stamp_ns, was.goal)

    # ------------------------------------------------------------------ control
    def step(self, now_ns: int, pose: Optional[Pose2D], pose_ns: int) -> Tuple[float, float]:
        """The command (v m/s, omega rad/s) for instant ``now_ns``, from the latest usable
        pose estimate (stamped ``pose_ns``)."""
        v, w = self._step(now_ns, pose, pose_ns)
        self.history.add(now_ns, v, w)
        self._last_cmd = (v, w)
        return v, w

    def _step(self, now_ns: int, pose: Optional[Pose2D], pose_ns: int) -> Tuple[float, float]:
        if self.status.state is not NavState.ACTIVE or self.path is None:
            return 0.0, 0.0
        if self.nav.goal_timeout_s > 0 and now_ns - self._goal_start_ns > self.nav.goal_timeout_s * NS:
            self._fail(TIMEOUT, f"goal still active after {self.nav.goal_timeout_s} s")
            return 0.0, 0.0
        if pose is None or now_ns - pose_ns > self.nav.pose_timeout_s * NS:
            self.warnings.append(("pose", f"no pose estimate for {self.nav.pose_timeout_s} s: base stopped"))
            self.progress.reset()
            return 0.0, 0.0
        measured = pose
        latency_ns = int(round(self.nav.actuation_latency_s * NS))
        t_ns = now_ns + latency_ns  # the command acts from then on
        if self.nav.predict_pose:
            pose = self.history.predict(pose, pose_ns, t_ns, latency_ns, self.cfg.follower.icr_offset)
        t = t_ns / NS

        if self.phase is Phase.BACKOFF:
            v, w, done = backoff_command(self.recovery, pose)
            if not (done or now_ns > self._recovery_until_ns):
                return v, w
            self.phase = Phase.FOLLOW
            self.progress.reset()
            result = self._plan(pose, now_ns)
            if not result.ok:
                self._fail(result.failure.value, result.message)
                return 0.0, 0.0

        if self.phase is Phase.CLEAR:
            v, w, done = backoff_command(self.recovery, pose)
            if not (done or now_ns > self._recovery_until_ns):
                return v, w
            self.phase = Phase.FOLLOW  # the path stays: the follower turns here and goes on
            self.recovery = None
            self.progress.reset()
            self.follower.state = replace(self.follower.state, v=0.0, omega=0.0)

        why = self._replan_due(now_ns)
        if why is not None:
            result = self._plan(pose, now_ns, periodic=why == "periodic")
            if not result.ok:
                if self._path_blocked():
                    self._fail(result.failure.value, result.message)
                    return 0.0, 0.0
                self.warnings.append(("replan", f"replan failed ({result.failure.value}: {result.message}); "
                                                "keeping the current path"))

        cost = self.costmap.cost_at(pose.x, pose.y)
        can_retreat = self._room_to_retreat(pose)
        cmd: Command = self.follower.step(pose, t, None, cost, can_retreat)
        self._update_status(cmd)
        if cmd.done:
            if cmd.within_tolerance:
                self.status = self._with(state=next_state(self.status.state, Event.REACHED))
            else:
                why = "out of retries" if can_retreat else "no room to back up for a retry"
                self._fail(MISSED_TOLERANCE, f"{why}: {cmd.distance * 100:.1f} cm and "
                           f"{math.degrees(cmd.heading_error):.2f} deg from the goal")
            self._stop_goal(keep_status=True)
            return 0.0, 0.0

        if cmd.turn_to is not None and self._turn_clearances < self.cfg.progress.turn_clear_max:
            cleared = self._clear_turn(pose, cmd.turn_to, now_ns)
            if cleared is not None:
                return cleared

        if cmd.mode in (Mode.TRACK, Mode.TURN):
            # progress is judged on the estimate itself (a prediction moves with the commands)
            stuck = self.progress.update(pose_ns / NS, measured, cmd.v, cmd.omega)
        else:  # aligning or retreating at a stop is no travel to watch
            self.progress.reset()
            stuck = None
        if stuck is not None:
            return self._recover(pose, cmd, now_ns, stuck.value)
        return cmd.v, cmd.omega

    # ------------------------------------------------------------------ helpers
    def _with(self, **changes) -> Status:
        return replace(self.status, **changes)

    def _update_status(self, cmd: Command) -> None:
        self.status = self._with(distance=cmd.distance, heading_error=cmd.heading_error,
                                 retries=self.follower.state.retries)

    def _fail(self, reason: str, message: str) -> None:
        self.status = self._with(state=next_state(self.status.state, Event.REJECT), reason=reason,
                                 message=message)
        self._stop_goal(keep_status=True)

    def _stop_goal(self, keep_status: bool = False) -> None:
        self.follower.clear()
        self.progress.reset()
        self.path = None
        self.phase = Phase.FOLLOW
        self.recovery = None
        self._turn_clearances = 0
        if not keep_status:
            self._goal = None

    def _plan(self, pose: Pose2D, now_ns: int, periodic: bool = False) -> PlanResult:
        """Plan from ``pose`` and follow the result; a ``periodic`` replan is followed only
        when it is ``replan_min_gain`` cheaper than the rest of the current path."""
        result = plan_path(self.costmap, pose, self._goal, self.cfg.search)
        self._last_plan_ns = now_ns
        self._path_revision = self.costmap.revision
        if result.ok and periodic and self.path is not None and not self._cheaper(result.path, pose):
            return result
        if result.ok:
            if self.path is not None:
                self.status = self._with(replans=self.status.replans + 1)
            self.path = result.path
            self.follower.set_path(result.path)
            self.new_path = True
        return result

    def _cheaper(self, path: Path, pose: Pose2D) -> bool:
        """``path`` costs ``replan_min_gain`` less than the rest of the current path from ``pose``."""
        w = self.cfg.search.cost_weight
        rest = np.vstack([[pose.x, pose.y], np.asarray(self.path.poses)[self._remaining_index():, :2]])
        return route_cost(self.costmap, path.poses[:, :2], w) < (1.0 - self.nav.replan_min_gain) * \
            route_cost(self.costmap, rest, w)

    def _remaining_index(self) -> int:
        track, st = self.follower.track, self.follower.state
        if track is None:
            return 0
        leg = track.legs[min(st.leg, len(track.legs) - 1)]
        return leg.first_index + st.index

    def _on_final_leg(self) -> bool:
        st = self.follower.state
        if st.mode in (Mode.ALIGN, Mode.RETREAT):
            return True
        start = self.path.approach_from
        return start is not None and self._remaining_index() >= start

    def _room_to_retreat(self, pose: Pose2D) -> bool:
        """At the goal, aligned: the footprint stays ``retreat_margin`` clear backing up
        ``retreat_distance`` along the heading (checked only where a retry could start)."""
        if self.follower.state.mode is not Mode.ALIGN:
            return True
        back = self.cfg.follower.retreat_distance
        steps = np.linspace(0.0, back, max(2, int(math.ceil(back / 0.05)) + 1))
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        poses = np.column_stack([pose.x - steps * c, pose.y - steps * s, np.full(len(steps), pose.yaw)])
        return bool(poses_clear_mask(self.costmap, poses, self.cfg.follower.retreat_margin).all())

    def _path_blocked(self) -> bool:
        if self.path is None:
            return False
        poses = np.asarray(self.path.poses)[self._remaining_index():]
        if len(poses) == 0:
            return False
        return not bool(poses_clear_mask(self.costmap, poses, 0.0).all())

    def _replan_due(self, now_ns: int) -> Optional[str]:
        """"blocked" (a costmap change put the rest of the path in collision), "periodic",
        or None."""
        if self.costmap.revision != self._path_revision:
            self._path_revision = self.costmap.revision
            if self._path_blocked():
                return "blocked"
        if self._on_final_leg() or self.follower.state.mode is Mode.TURN:
            return None  # the final approach is driven as planned; a turn on the spot is finished first
        period = self.nav.replan_period_s
        return "periodic" if period > 0 and now_ns - self._last_plan_ns >= period * NS else None

    def _clear_turn(self, pose: Pose2D, turn_to: float, now_ns: int) -> Optional[Tuple[float, float]]:
        """Before (and during) a turn on the spot: where the base will have stopped (at the
        follower's braking from the last command), would the swept footprint touch? Then
        drive straight to the nearest place where it does not (phase CLEAR) and return that
        command; None: turn as the follower says."""
        if abs(wrap_angle(turn_to - pose.yaw)) <= TURN_CHECK_MIN:
            return None
        icr = self.cfg.follower.icr_offset
        v_now = self._last_cmd[0]
        s_stop = v_now * abs(v_now) / (2.0 * self.cfg.follower.max_accel)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        stop = Pose2D(pose.x + s_stop * c, pose.y + s_stop * s, pose.yaw)
        pcfg = self.cfg.progress
        if not turn_blocked(pcfg, self.costmap, stop, turn_to, icr):
            return None
        shift = plan_turn_clearance(pcfg, self.costmap, stop, turn_to, icr)
        if shift is None:
            self.warnings.append(("turn", f"turn on the spot at ({pose.x:.2f}, {pose.y:.2f}) sweeps closer than "
                                          f"{pcfg.turn_clear_margin:.2f} m to an obstacle, and no straight drive "
                                          f"within {pcfg.turn_clear_max_shift:.2f} m clears it: turning there"))
            return None
        total = s_stop + shift
        sign = math.copysign(1.0, total if abs(total) > 1e-6 else shift)
        self.recovery = Recovery(pose, abs(total), sign * pcfg.turn_clear_speed, np.zeros((0, 2)))
        self._recovery_until_ns = now_ns + int((abs(total) / pcfg.turn_clear_speed + pcfg.window_s) * NS)
        self._turn_clearances += 1
        self.phase = Phase.CLEAR
        self.progress.reset()
        # each of these drives (at most turn_clear_max a goal) under its own key: none is throttled away
        self.warnings.append((f"turn_clear_{self._turn_clearances}",
                              f"turn on the spot at ({stop.x:.2f}, {stop.y:.2f}) to {math.degrees(turn_to):.0f} deg "
                              f"would sweep into an obstacle: driving {shift:+.2f} m along the heading first "
                              f"({self._turn_clearances} of {self.cfg.progress.turn_clear_max})"))
        v, w, _ = backoff_command(self.recovery, pose)
        return v, w

    def _recover(self, pose: Pose2D, cmd: Command, now_ns: int, why: str) -> Tuple[float, float]:
        recoveries = self.status.recoveries + 1
        if recoveries > self.cfg.progress.max_recoveries:
            self._fail(STUCK, f"stuck ({why}) after {self.cfg.progress.max_recoveries} recoveries")
            return 0.0, 0.0
        self.status = self._with(recoveries=recoveries)
        forward = cmd.v >= 0.0
        self.recovery = plan_recovery(self.cfg.progress, self.costmap, pose, forward)
        self.costmap.mark_blocked(self.recovery.blocked_points)
        speed = abs(self.recovery.speed)
        duration = self.recovery.distance / speed if speed > 0 else 0.0
        self._recovery_until_ns = now_ns + int((duration + self.cfg.progress.window_s) * NS)
        self.phase = Phase.BACKOFF
        self.progress.reset()
        self.warnings.append(("stuck", f"stuck ({why}) at ({pose.x:.2f}, {pose.y:.2f}): backing off "
                                       f"{self.recovery.distance:.2f} m, recovery {recoveries}"))
        v, w, _ = backoff_command(self.recovery, pose)
        return v, w
