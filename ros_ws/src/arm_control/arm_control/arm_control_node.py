"""arm_control_node: grasp the cylinder it is shown, from a base pose it chose, and prove it.

A thin edge around :mod:`arm_control.core`: messages become stamped values (integer ns)
in small buffers; each control instant (``on_instant``) takes what its stamp allows,
builds a :class:`~arm_control.core.phases.Observation`, runs the pure phase machine
(:func:`~arm_control.core.phases.step`) and carries out its actions: joint trajectories
and gripper openings to the bridge, grasp plans (computed in the instant, ~40 ms, the
answer in the next step's observation). Requests (/arm/goal, /arm/command) are checked
here first: a bad one is refused with a status and one log line and never reaches the
machine. For each new target estimate while the arm is free, a base goal for the FSM is
computed off the control loop (:mod:`arm_control.placement_worker`) and published at a
fixed instant after the request.

In lockstep (the default) the instants are the bridge's; the filter's poses, the
perception's estimates and the requests of ``goal_sources`` are read a fixed delay late,
after those nodes' acks; /gripper/touch (a Bool without a stamp) belongs to the instant
of the first /clock the bridge published after it (source timestamps, one writer
process): every output is a function of stamped inputs only. Without lockstep a timer on
the node's clock makes the instants and the latest inputs are used.

Topics and JSON shapes: see the package README.
"""
from __future__ import annotations

import json
import math
import time
from collections import deque
from dataclasses import replace
from typing import Deque, Dict, List, Optional, Tuple

import numpy as np
import rclpy
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from navgrasp_common import qos
from navgrasp_common.core.lockstep import PendingInstants
from navgrasp_common.core.pose import Pose2D, quaternion_of_yaw
from navgrasp_common.core.semantic_map import SemanticMapError, parse_semantic_map
from navgrasp_common.core.text_input import load_json
from navgrasp_common.lockstep import LockstepJoin, LockstepParticipant, parse_upstream
from navgrasp_common.node_support import (IDLE_SPIN_S, JOIN_PERIOD_S, NavgraspNode, ThrottledWarnings,
                                          exit_on_help, quiet_publisher, use_fastdds_profile,
                                          warn_incompatible_qos)
from navgrasp_common.pose_msgs import PoseRejected, planar_pose_2d
from navgrasp_common.sim_clock import take_over_sim_clock
from navgrasp_common.stamps import ns_of, time_of
from rclpy.clock import Clock as WallClock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, String
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg, JointTrajectoryPoint

from .core import phases as P
from .core.arm import Arm, make_arm
from .core.frames import base_to_map_point
from .core.grasp import GraspPlan
from .core.kinematics import UrdfError
from .core.placement import BasePlacement, needs_new_base_goal
from .parameters import NODE_NAME, PARAMS
from .placement_worker import PlacementResult, PlacementWorker, compute

HISTORY_NS = 2_000_000_000  # stamped inputs kept (ns)
WAIT_POLL_S = 0.05  # wall s between re-checks of an instant waiting for its joint states
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMAND_WORDS = {"grasp": P.CommandKind.GRASP, "stow": P.CommandKind.STOW, "release": P.CommandKind.RELEASE,
                 "place": P.CommandKind.PLACE, "abort": P.CommandKind.CANCEL, "cancel": P.CommandKind.CANCEL}
#: phases in which the arm is busy: only abort is taken then
BUSY = P.ACTIVE
#: the status "code" of a failure, from the phase machine's reason (first match)
REASON_CODES = (("cancelled", "cancelled"), ("no grasp", "unreachable"), ("missed grasp", "missed"),
                ("slipped", "slipped"), ("effort limit", "effort_limit"), ("touched", "collision"),
                ("no /diagnostics", "not_verified"), ("not verified", "not_verified"),
                ("timed out", "timeout"), ("in time", "timeout"), ("no target", "no_target"),
                ("no /joint_states", "no_joint_states"), ("time went back", "reset"))


def reason_code(reason: str) -> str:
    """A short machine-readable code for a phase-machine reason ("" for none)."""
    if not reason:
        return ""
    for text, code in REASON_CODES:
        if text in reason:
            return code
    return "error"


class Refusal(Exception):
    """A request the node does not take: ``code`` and a one-line reason."""

    def __init__(self, code: str, reason: str) -> None:
        super().__init__(reason)
        self.code = code
        self.reason = reason


def _latest(buffer, until_ns: int):
    """The newest (stamp, value) of a stamp-ordered buffer stamped at or before ``until_ns``."""
    for item in reversed(buffer):
        if item[0] <= until_ns:
            return item
    return None


def _push(buffer: deque, stamp_ns: int, *value) -> None:
    """Append (stamp, *value) to a stamp-ordered buffer: time going back (a reset) clears
    it; entries older than HISTORY_NS before the newest are dropped."""
    if buffer and stamp_ns < buffer[-1][0]:
        buffer.clear()
    buffer.append((stamp_ns, *value))
    while len(buffer) > 1 and buffer[0][0] < stamp_ns - HISTORY_NS:
        buffer.popleft()


class ArmControlNode(NavgraspNode):
    def __init__(self) -> None:
        super().__init__(PARAMS)
        p = self.p
        self._warnings = ThrottledWarnings(self, p["warn_throttle_s"])
        self._walls = None  # the room's walls, once the semantic map came: poses outside are refused
        self._config = PARAMS.config(p)
        self._lockstep = bool(p["lockstep"])
        self._period_ns = int(round(1e9 / p["control_rate_hz"]))
        if self._lockstep:
            self._pose_sources = parse_upstream(list(p["pose_sources"]), p["pose_delay_s"])
            self._target_sources = parse_upstream(list(p["target_sources"]), p["target_delay_s"])
            self._goal_sources = parse_upstream(list(p["goal_sources"]), p["goal_delay_s"])
        else:
            self._pose_sources, self._target_sources, self._goal_sources = {}, {}, {}
        self._pose_delay_ns = max(self._pose_sources.values(), default=0)
        self._target_delay_ns = max(self._target_sources.values(), default=0)
        self._goal_delay_ns = max(self._goal_sources.values(), default=0)
        self._placement_delay_ns = int(round(p["placement_delay_s"] * 1e9))

        self.arm: Optional[Arm] = None
        self._urdf = ""
        self._smap = None
        self._smap_json = ""
        self._joints: Deque[Tuple[int, np.ndarray, Tuple[float, float]]] = deque()
        self._touch_unstamped: List[Tuple[int, bool]] = []  # (source timestamp, value)
        self._touch: Deque[Tuple[int, bool]] = deque()
        self._clocks: Deque[Tuple[int, int]] = deque()  # (source timestamp, instant) of /clock
        self._diags: Deque[Tuple[int, Dict[str, float]]] = deque()
        self._targets: Deque[Tuple[int, np.ndarray]] = deque()
        self._poses: Deque[Tuple[int, Pose2D]] = deque()
        self._requests: List[Tuple[int, int, str, object]] = []  # (stamp, arrival, kind, payload)
        self._arrivals = 0

        self.state = P.GraspState()
        self._plan_answer: Optional[GraspPlan] = None
        self._last_ns = 0
        self._last_step_ns: Optional[int] = None
        self._goal_stamp_ns: Optional[int] = None
        self._refused: Optional[dict] = None
        self._last_status_key = None
        self._last_status_ns: Optional[int] = None
        self._last_obs: Optional[P.Observation] = None

        self._worker: Optional[PlacementWorker] = None
        self._placement: Optional[PlacementResult] = None  # the last one finished
        # (request, due ns, target, the base goal it may keep)
        self._placement_pending: Optional[Tuple[int, int, np.ndarray, Optional[Tuple[float, float, float]]]] = None
        self._placement_requests = 0
        # lockstep instants, each handled once the joint states and touch it uses are in
        self._pending = PendingInstants(self._samples_in, self.on_instant, p["sample_wait_s"], self._samples_late,
                                        time.monotonic)
        self._sample_ns = int(round(p["joint_states_period_s"] * 1e9))
        self._grips_sent = 0  # gripper commands published (they carry no stamp)
        self._base_goal: Optional[Tuple[float, float, float]] = None
        self._inline: Optional[PlacementResult] = None  # placement_worker false: computed at the request

        quiet, warn = quiet_publisher(), warn_incompatible_qos(self)
        self.pub_traj = self.create_publisher(JointTrajectoryMsg, p["trajectory_topic"], qos.COMMAND,
                                              event_callbacks=quiet)
        self.pub_grip = self.create_publisher(Float64, p["gripper_topic"], qos.COMMAND, event_callbacks=quiet)
        self.pub_status = self.create_publisher(String, p["status_topic"], LATCHED, event_callbacks=quiet)
        self.pub_base_goal = self.create_publisher(PoseStamped, p["base_goal_topic"], LATCHED,
                                                   event_callbacks=quiet)
        sensor_qos = qos.SENSOR if p["reliable_inputs"] else qos.SENSOR_DATA

        def sub(msg_type, topic, callback, profile):
            return self.create_subscription(msg_type, topic, callback, profile, event_callbacks=warn)

        self._urdf_sub = sub(String, "/robot_description", self._on_description, qos.LATCHED)
        self._map_sub = sub(String, "/semantic_map", self._on_map, qos.LATCHED)
        self._joint_sub = sub(JointState, "/joint_states", self._on_joints, sensor_qos)
        self._touch_sub = sub(Bool, "/gripper/touch", self._on_touch, sensor_qos)
        self._diag_sub = sub(DiagnosticArray, "/diagnostics", self._on_diagnostics, sensor_qos)
        self._pose_sub = sub(PoseWithCovarianceStamped, p["pose_topic"], self._on_pose, qos.RELIABLE)
        self._target_sub = sub(PoseStamped, p["target_topic"], self._on_target, qos.RELIABLE)
        self._goal_sub = sub(PoseStamped, p["goal_topic"], self._on_goal, qos.RELIABLE)
        self._command_sub = sub(String, p["command_topic"], self._on_command, qos.RELIABLE)
        inputs = [self._urdf_sub, self._map_sub, self._joint_sub, self._touch_sub, self._diag_sub,
                  self._pose_sub, self._target_sub, self._goal_sub, self._command_sub]
        self._publish_status(force=True)
        if self._lockstep:
            upstream = {**self._pose_sources, **self._target_sources, **self._goal_sources}
            # our own /clock reader: its source timestamps place the unstamped touch samples,
            # and it sets the node's clock (the TimeSource's reader is removed)
            self._set_clock = take_over_sim_clock(self)
            self.create_subscription(Clock, "/clock", self._on_clock, qos.CLOCK)
            matched = [self._urdf_sub, self._map_sub, self._joint_sub, self._touch_sub, self._diag_sub]
            if self._pose_sources:
                matched.append(self._pose_sub)

            def ready():  # the arm and the table must be known before the first instant
                counts = tuple(s.get_publisher_count() for s in matched)
                if self.arm is None or self._smap is None or min(counts) == 0:
                    return None
                return counts

            self.lockstep_join = LockstepJoin(
                self, lambda: LockstepParticipant(self, self._on_lockstep_instant, name=NODE_NAME, inputs=inputs,
                                                  upstream=upstream, subscribe_clock=False),
                ready=ready, settle_s=p["lockstep_join_settle_s"])
            # re-checks an instant waiting for its inputs (wall time: sim time stands still then)
            self.create_timer(WAIT_POLL_S, self._drain, clock=WallClock(clock_type=ClockType.STEADY_TIME))
        else:
            self.create_timer(0.5 * self._period_ns / 1e9, self._on_timer)
        self.get_logger().info(
            f"arm_control: lockstep={self._lockstep}, control {p['control_rate_hz']:.0f} Hz, input delays "
            f"pose {self._pose_delay_ns / 1e6:.0f} ms, target {self._target_delay_ns / 1e6:.0f} ms, "
            f"goals {self._goal_delay_ns / 1e6:.0f} ms from {sorted(self._goal_sources) or 'anyone'}; "
            f"base goals {p['placement_delay_s']:.1f} s after the estimate "
            f"({'worker process' if p['placement_worker'] else 'in the instant'})")

    # ------------------------------------------------------------------ inputs
    def _on_description(self, msg: String) -> None:
        if msg.data == self._urdf:
            return
        try:
            arm = make_arm(msg.data, self._config)
        except (UrdfError, ValueError) as exc:
            self._warnings.warn("urdf", f"/robot_description unusable, arm not built: {exc}")
            return
        self.arm, self._urdf = arm, msg.data
        if self._worker is not None:
            self._worker.close()
            self._worker = None
        if self.p["placement_worker"]:
            self._worker = PlacementWorker(msg.data, self._config)
        self._placement, self._placement_pending = None, None
        self.get_logger().info(f"arm built from /robot_description: joints {list(arm.chain.joint_names)}, "
                               f"fingers {list(arm.chain.finger_joints)}")

    def _on_map(self, msg: String) -> None:
        try:
            smap = parse_semantic_map(msg.data)
        except SemanticMapError as exc:
            self._warnings.warn("map", f"semantic map ignored: {exc}")
            return
        self._smap, self._smap_json = smap, msg.data
        self._walls = smap.room.walls
        self._placement, self._placement_pending = None, None
        self.get_logger().info(f"semantic map: table at ({smap.table.pose.x:.2f}, {smap.table.pose.y:.2f}), "
                               f"{len(smap.obstacles)} cubes")

    def _on_clock(self, msg: Clock, info) -> None:
        ns = ns_of(msg.clock)
        self._set_clock(ns)
        self._clocks.append((info["source_timestamp"], ns))
        while len(self._clocks) > 400:
            self._clocks.popleft()
        join = self.lockstep_join
        if join is not None and join.participant is not None:
            join.participant.on_clock(ns)

    def _on_joints(self, msg: JointState) -> None:
        if self.arm is None:
            return
        pos = dict(zip(msg.name, msg.position))
        chain = self.arm.chain
        missing = [n for n in chain.joint_names + chain.finger_joints if n not in pos]
        if missing:
            self._warnings.warn("joints", f"/joint_states without {missing}: ignored")
            return
        q = np.array([pos[n] for n in chain.joint_names], dtype=float)
        fingers = tuple(float(pos[n]) for n in chain.finger_joints)
        if not (np.all(np.isfinite(q)) and all(math.isfinite(f) for f in fingers)):
            self._warnings.warn("joints", "/joint_states with a non-finite position: ignored")
            return
        _push(self._joints, ns_of(msg.header.stamp), q, fingers)
        if self._pending:
            self._drain()

    def _on_touch(self, msg: Bool, info) -> None:
        if self._lockstep:
            self._touch_unstamped.append((info["source_timestamp"], bool(msg.data)))
            if self._pending:
                self._drain()
        else:
            _push(self._touch, self.get_clock().now().nanoseconds, bool(msg.data))

    def _stamp_touches(self) -> None:
        """Give each touch sample the instant of the first /clock published after it."""
        keep = []
        for src, value in self._touch_unstamped:
            instant = next((ns for clock_src, ns in self._clocks if clock_src > src), None)
            if instant is None:
                keep.append((src, value))
                continue
            _push(self._touch, instant, value)
        self._touch_unstamped = keep

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        suffix = self.p["effort_key_suffix"]
        ratios: Dict[str, float] = {}
        for status in msg.status:
            for kv in status.values:
                if kv.key.endswith(suffix):
                    try:
                        ratios[kv.key[:-len(suffix)]] = float(kv.value)
                    except ValueError:
                        self._warnings.warn("diag", f"/diagnostics {kv.key}={kv.value!r} is not a number")
        if not ratios:
            return
        _push(self._diags, ns_of(msg.header.stamp), ratios)

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        if msg.header.frame_id not in (self.p["map_frame"], ""):
            self._warnings.warn("pose", f"pose in frame '{msg.header.frame_id}' ignored: only "
                                        f"'{self.p['map_frame']}'")
            return
        try:
            pose = planar_pose_2d(msg.pose.pose, self._walls)
        except PoseRejected as exc:
            self._warnings.warn("pose", f"pose ignored: {exc}")
            return
        _push(self._poses, ns_of(msg.header.stamp), pose)

    def _on_target(self, msg: PoseStamped) -> None:
        if msg.header.frame_id != self.p["map_frame"]:
            self._warnings.warn("target", f"target in frame '{msg.header.frame_id}' ignored: only "
                                          f"'{self.p['map_frame']}'")
            return
        pos = msg.pose.position
        xyz = np.array([pos.x, pos.y, pos.z], dtype=float)
        if not np.all(np.isfinite(xyz)):
            self._warnings.warn("target", "non-finite target estimate ignored")
            return
        _push(self._targets, ns_of(msg.header.stamp), xyz)

    def _on_goal(self, msg: PoseStamped) -> None:
        self._arrivals += 1
        self._requests.append((ns_of(msg.header.stamp), self._arrivals, "goal", msg))

    def _on_command(self, msg: String) -> None:
        self._arrivals += 1
        stamp = 0
        try:
            doc = load_json(msg.data, "command", error=ValueError)
        except ValueError as exc:
            doc = Refusal("bad_command", f"command is not JSON ({exc}): {msg.data[:80]!r}")
        if isinstance(doc, dict):
            raw = doc.get("stamp", 0)
            if isinstance(raw, int) and not isinstance(raw, bool) and raw >= 0:
                stamp = raw
            else:
                doc = Refusal("bad_command", f"command stamp {raw!r} is not a non-negative integer (ns)")
        elif not isinstance(doc, Refusal):
            doc = Refusal("bad_command", f"command must be a JSON object, got {msg.data[:80]!r}")
        self._requests.append((stamp, self._arrivals, "command", doc))

    # ------------------------------------------------------------------ lockstep: wait for the samples
    def _on_lockstep_instant(self, stamp_ns: int) -> int:
        """The lockstep's instant, handled once the /joint_states and /gripper/touch samples
        its control step uses are in (returns the stamp done up to; less while it waits).
        The bridge publishes them before the instant's /clock, but DDS orders samples per
        writer, not across a node's topics: a sample lost and repaired may arrive after the
        /clock, and stepping on the older one would make two runs differ. Once nothing
        waits, it is done through the last stamp before it may publish again."""
        grips = self._grips_sent
        self._pending.add(stamp_ns)
        self._drain()
        if self._pending or self.arm is None:  # waiting, or outputs may start at any instant
            return self._pending.done_until
        if self._grips_sent != grips:
            # the bridge gives an unstamped gripper command the stamp of our next ack: this one
            return self._pending.done_until
        return self._quiet_until(stamp_ns)

    def _quiet_until(self, stamp_ns: int) -> int:
        """The last stamp before the next instant at which the node may publish, after
        handling ``stamp_ns``: it publishes only at a control step (trajectory, gripper,
        a status change), when a base goal falls due, and when the periodic status is due."""
        until = (stamp_ns // self._period_ns + 1) * self._period_ns - 1  # before the next step
        if self._placement_pending is not None:
            until = min(until, self._placement_pending[1] - 1)
        status_due = self._status_due_ns()
        if status_due is not None:
            until = min(until, status_due - 1)
        return max(until, stamp_ns)

    def _samples_in(self, stamp_ns: int) -> bool:
        """True when the instant needs no step, or its step's samples have arrived: each
        stream's newest sample within 0.6 sample periods before it (the bridge's instants
        sit on physics steps, a few ms off the 10 ms grid)."""
        steps = self._last_step_ns is None or stamp_ns // self._period_ns > self._last_step_ns // self._period_ns
        if not steps or stamp_ns - self._pending.first < self._sample_ns or self.arm is None:
            return True
        self._stamp_touches()
        need = stamp_ns - int(0.6 * self._sample_ns)
        return bool(self._joints and self._joints[-1][0] >= need and self._touch and self._touch[-1][0] >= need)

    def _samples_late(self, stamp_ns: int) -> None:
        self._warnings.warn("sample_wait", f"no /joint_states or /gripper/touch for {stamp_ns / 1e9:.3f} s after "
                            f"{self.p['sample_wait_s']:g} s: the instant goes on without them")

    def _drain(self) -> None:
        """Handle the waiting instants whose samples are in (or that waited sample_wait_s)."""
        join = self.lockstep_join
        if self._pending.drain() and join is not None and join.participant is not None:
            join.participant.report_done(self._pending.done_until)

    # ------------------------------------------------------------------ the instant
    def _on_timer(self) -> None:
        now = self.get_clock().now().nanoseconds
        if now > 0 and now != self._last_ns:  # 0: no /clock yet
            self.on_instant(now)

    def on_instant(self, stamp_ns: int) -> None:
        """Handle instant ``stamp_ns``: the inputs its stamp allows, a phase step at the
        control rate, the base goal due."""
        if stamp_ns < self._last_ns:  # a world reset: forget the old world
            self._reset(stamp_ns)
        self._last_ns = stamp_ns
        if self._lockstep:
            self._stamp_touches()
        if self.arm is None:
            return
        if self._last_step_ns is None or stamp_ns // self._period_ns > self._last_step_ns // self._period_ns:
            self._last_step_ns = stamp_ns
            self._control_step(stamp_ns)
        self._placement_step(stamp_ns)
        self._publish_status(stamp_ns)

    def _reset(self, stamp_ns: int) -> None:
        for buf in (self._joints, self._touch, self._diags, self._targets, self._poses):
            buf.clear()
        self._touch_unstamped.clear()
        self._requests = [r for r in self._requests if r[0] <= stamp_ns]
        self._last_step_ns = None
        self._plan_answer = None
        self._placement, self._placement_pending = None, None

    def _usable_pose(self, stamp_ns: int) -> Optional[Pose2D]:
        got = _latest(self._poses, stamp_ns - self._pose_delay_ns)
        return None if got is None else got[1]

    def _observation(self, stamp_ns: int) -> P.Observation:
        joints = _latest(self._joints, stamp_ns)
        touch = _latest(self._touch, stamp_ns)
        diag = _latest(self._diags, stamp_ns)
        target = _latest(self._targets, stamp_ns - self._target_delay_ns)
        if target is not None and stamp_ns - target[0] > self.p["target_max_age_s"] * 1e9:
            target = None
        return P.Observation(
            time=stamp_ns / 1e9,
            joints=None if joints is None else joints[1],
            fingers=None if joints is None else joints[2],
            touch=None if touch is None else touch[1],
            effort_ratios={} if diag is None else diag[1],
            effort_stamp=-math.inf if diag is None else diag[0] / 1e9,
            target=None if target is None else P.TargetEstimate(target[1], target[0] / 1e9))

    def _control_step(self, stamp_ns: int) -> None:
        obs = self._observation(stamp_ns)
        plan, self._plan_answer = self._plan_answer, None
        self._step(replace(obs, plan=plan) if plan is not None else obs, stamp_ns)
        due = [r for r in self._requests if r[0] <= stamp_ns - self._goal_delay_ns]
        if due:
            self._requests = [r for r in self._requests if r[0] > stamp_ns - self._goal_delay_ns]
            for stamp, _, kind, payload in sorted(due, key=lambda r: (r[0], r[1])):
                req_stamp = stamp if stamp > 0 else stamp_ns
                try:
                    command = self._request(kind, payload, req_stamp, obs, stamp_ns)
                except Refusal as refusal:
                    self._refuse(refusal, req_stamp, stamp_ns)
                    continue
                if command is None:
                    continue
                self._goal_stamp_ns = req_stamp
                self._refused = None
                self._step(replace(obs, command=command), stamp_ns)
        self._last_obs = obs

    def _step(self, obs: P.Observation, stamp_ns: int) -> None:
        before = self.state
        self.state, actions = P.step(self.state, obs, self.arm.context)
        for action in actions:
            if isinstance(action, P.SendTrajectory):
                self._send_trajectory(action.trajectory, stamp_ns)
            elif isinstance(action, P.SetGripper):
                self.pub_grip.publish(Float64(data=float(action.opening)))
                self._grips_sent += 1
            elif isinstance(action, P.RequestPlan):
                self._plan_answer = self._plan(action, stamp_ns)
        if self.state.phase is not before.phase:
            st = self.state
            why = f" ({st.reason})" if st.reason and st.phase in (P.Phase.FAILED, P.Phase.RETREATING) else ""
            extra = f" [{st.plan.candidate}, margin {st.plan.margin * 1000:.1f} mm]" if (
                st.phase is P.Phase.PRE_GRASP and st.plan is not None) else ""
            self.get_logger().info(f"t={stamp_ns / 1e9:.2f} s: {before.phase.value} -> {st.phase.value}{why}{extra}")

    def _plan(self, request: P.RequestPlan, stamp_ns: int) -> GraspPlan:
        base = self._usable_pose(stamp_ns)
        table = self._smap.table if self._smap is not None else None
        if base is None:
            nan = Pose2D(math.nan, math.nan, math.nan)
            return GraspPlan(False, "no base pose from the localization", "", nan, np.asarray(request.target),
                             np.full(3, math.nan))
        plan = self.arm.planner.plan(request.target, base, table, start=request.start)
        what = "re-plan from the closer view" if request.refine else "plan"
        if plan.ok:
            self.get_logger().info(f"{what}: {plan.candidate}, margin {plan.margin * 1000:.1f} mm, target "
                                   f"({request.target[0]:.3f}, {request.target[1]:.3f}, {request.target[2]:.3f})")
        return plan

    # ------------------------------------------------------------------ requests
    def _request(self, kind: str, payload, req_stamp: int, obs: P.Observation,
                 stamp_ns: int) -> Optional[P.Command]:
        """The machine's command for a request, None for nothing to do; Refusal if refused."""
        busy = self.state.phase in BUSY
        if kind == "goal":
            return self._goal_command(payload, req_stamp, obs, stamp_ns, busy)
        if isinstance(payload, Refusal):
            raise payload
        word = payload.get("command")
        if word not in COMMAND_WORDS:
            raise Refusal("unknown_command", f"unknown command {word!r}: one of {sorted(COMMAND_WORDS)}")
        cmd_kind = COMMAND_WORDS[word]
        if cmd_kind is P.CommandKind.CANCEL:
            if not busy:
                self.get_logger().info(f"{word}: nothing to abort (arm {self.state.phase.value})")
                return None
            return P.Command(cmd_kind, req_stamp / 1e9)
        if busy:
            raise Refusal("busy", f"{word} refused: the arm is {self.state.phase.value} "
                                  f"(send abort first)")
        if obs.joints is None:
            raise Refusal("no_joint_states", f"{word} refused: no /joint_states yet")
        if cmd_kind is P.CommandKind.GRASP:
            if obs.target is None:
                raise Refusal("no_target", "grasp refused: no recent target estimate on "
                                           f"{self.p['target_topic']}")
            if self._usable_pose(stamp_ns) is None:
                raise Refusal("no_pose", "grasp refused: no base pose from the localization yet")
            return P.Command(cmd_kind, req_stamp / 1e9, np.asarray(obs.target.position))
        return P.Command(cmd_kind, req_stamp / 1e9)

    def _goal_command(self, msg: PoseStamped, req_stamp: int, obs: P.Observation, stamp_ns: int,
                      busy: bool) -> P.Command:
        pos = msg.pose.position
        xyz = np.array([pos.x, pos.y, pos.z], dtype=float)
        if not np.all(np.isfinite(xyz)):
            raise Refusal("goal_nan", f"goal with a non-finite position {xyz.tolist()}")
        frame = msg.header.frame_id
        if frame not in (self.p["map_frame"], self.p["base_frame"]):
            raise Refusal("unknown_frame", f"goal in frame '{frame}': only '{self.p['map_frame']}' or "
                                           f"'{self.p['base_frame']}'")
        if busy:
            raise Refusal("busy", f"goal refused: the arm is {self.state.phase.value} (send abort first)")
        base = self._usable_pose(stamp_ns)
        if base is None:
            raise Refusal("no_pose", "goal refused: no base pose from the localization yet")
        if obs.joints is None:
            raise Refusal("no_joint_states", "goal refused: no /joint_states yet")
        if frame == self.p["base_frame"]:
            xyz = base_to_map_point(base, xyz)
        self.get_logger().info(f"grasp goal: cylinder at ({xyz[0]:.3f}, {xyz[1]:.3f}, {xyz[2]:.3f}) in map")
        return P.Command(P.CommandKind.GRASP, req_stamp / 1e9, xyz)

    def _refuse(self, refusal: Refusal, req_stamp: int, stamp_ns: int) -> None:
        self._refused = {"goal_stamp": req_stamp, "code": refusal.code, "reason": refusal.reason,
                         "stamp": stamp_ns}
        self.get_logger().warning(f"request refused ({refusal.code}): {refusal.reason}")

    # ------------------------------------------------------------------ base goals
    def _placement_step(self, stamp_ns: int) -> None:
        if not self.p["publish_base_goal"] or self._smap is None:
            return
        if self._placement_pending is not None:
            request, due_ns, target, keep = self._placement_pending
            if stamp_ns < due_ns:
                return
            done, result = self._placement_result(request, target, keep)
            if not done:
                return  # without lockstep: published once it is there
            self._placement_pending = None
            if result is not None:
                self._placement = result
                self._publish_base_goal(result, stamp_ns)
            return
        if self.state.phase not in (P.Phase.IDLE, P.Phase.FAILED, P.Phase.STOWING):
            return  # the base stays where it is while the arm works on the object
        got = _latest(self._targets, stamp_ns - self._target_delay_ns)
        if got is None or stamp_ns - got[0] > self.p["target_max_age_s"] * 1e9:
            return
        target = got[1]
        last = self._placement
        if last is not None:
            # a goal that is still good, or a failure for (nearly) the same estimate: nothing new
            done = BasePlacement(True, "", None, np.asarray(last.target))
            if not needs_new_base_goal(done, target, self.arm.config.placement):
                return
        self._placement_requests += 1
        request = self._placement_requests
        keep = last.pose if last is not None and last.ok else None
        self._placement_pending = (request, stamp_ns + self._placement_delay_ns, target, keep)
        if self._worker is not None:
            self._worker.submit(request, target, self._smap_json, keep)
        else:
            self._inline = compute(self.arm, request, target, self._smap_json, keep)

    def _placement_result(self, request: int, target: np.ndarray,
                          keep: Optional[Tuple[float, float, float]]) -> Tuple[bool, Optional[PlacementResult]]:
        """(done, the answer to ``request``): from the worker (in lockstep waiting for it
        up to placement_timeout_s; without lockstep not done while it is not there), or the
        one computed in the instant of the request."""
        if self._worker is None:
            inline, self._inline = self._inline, None
            if inline is not None and inline.request == request:
                return True, inline
            return True, compute(self.arm, request, target, self._smap_json, keep)
        timeout = self.p["placement_timeout_s"] if self._lockstep else 0.0
        try:
            while True:
                result = self._worker.poll(timeout)
                if result is None:
                    if not self._lockstep:
                        return False, None
                    self.get_logger().error(f"base placement {request} not done within {timeout:.0f} s: given up")
                    return True, None
                if result.request == request:  # older answers (a new map or URDF since) are dropped
                    return True, result
        except RuntimeError as exc:
            self.get_logger().error(f"{exc}: base goals computed in the instant from now on")
            self._worker = None
            return True, compute(self.arm, request, target, self._smap_json, keep)

    def _publish_base_goal(self, result: PlacementResult, stamp_ns: int) -> None:
        t = result.target
        if not result.ok:
            self.get_logger().warning(f"no base goal for the target at ({t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}): "
                                      f"{result.reason}")
            return
        x, y, yaw = result.pose
        msg = PoseStamped()
        msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), self.p["map_frame"]
        msg.pose.position.x, msg.pose.position.y = x, y
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = quaternion_of_yaw(yaw)
        self.pub_base_goal.publish(msg)
        self._base_goal = (x, y, yaw)
        self.get_logger().info(
            f"base goal ({x:.3f}, {y:.3f}, {math.degrees(yaw):.1f} deg) for the target at ({t[0]:.3f}, "
            f"{t[1]:.3f}, {t[2]:.3f}): edge {result.edge}, front gap {result.front_gap:.2f} m, {result.grasp}, "
            f"worst margin over the tolerance box {result.worst_margin * 1000:.1f} mm ({result.cpu_s:.2f} s CPU)")

    # ------------------------------------------------------------------ outputs
    def _send_trajectory(self, traj, stamp_ns: int) -> None:
        msg = JointTrajectoryMsg()
        msg.header.stamp = time_of(stamp_ns)
        msg.joint_names = list(traj.joint_names)
        points = []
        for pt in traj.points:
            ns = int(round(pt.time_from_start * 1e9))
            points.append(JointTrajectoryPoint(positions=[float(v) for v in pt.positions],
                                               time_from_start=Duration(sec=ns // 1_000_000_000,
                                                                        nanosec=ns % 1_000_000_000)))
        msg.points = points
        self.pub_traj.publish(msg)

    def status_doc(self, stamp_ns: int) -> dict:
        """The /arm/status object (fields in the package README)."""
        obs = self._last_obs
        ctx = self.arm.context if self.arm is not None else None
        doc = P.status_of(self.state, obs if ctx is not None else None, ctx)
        doc["code"] = reason_code(doc["reason"])
        doc["goal_stamp"] = self._goal_stamp_ns
        target = self.state.target
        doc["target"] = None if target is None else [round(float(v), 4) for v in target]
        doc["refused"] = self._refused
        doc["base_goal"] = None if self._base_goal is None else [round(v, 4) for v in self._base_goal]
        doc.setdefault("holding", False)
        return {"stamp": stamp_ns, **doc}

    def _status_due_ns(self) -> Optional[int]:
        """The first stamp at which the periodic status is due (0: at once; None: never)."""
        period_ns = self.p["status_period_s"] * 1e9
        if period_ns <= 0:
            return None
        return 0 if self._last_status_ns is None else int(math.ceil(self._last_status_ns + period_ns))

    def _publish_status(self, stamp_ns: Optional[int] = None, force: bool = False) -> None:
        doc = self.status_doc(self._last_ns if stamp_ns is None else stamp_ns)
        key = json.dumps({k: v for k, v in doc.items() if k != "stamp"}, sort_keys=True)
        status_due = self._status_due_ns()
        due = stamp_ns is not None and status_due is not None and stamp_ns >= status_due
        if force or key != self._last_status_key or due:
            self._last_status_key = key
            if stamp_ns is not None:
                self._last_status_ns = stamp_ns
            self.pub_status.publish(String(data=json.dumps(doc, separators=(",", ":"))))

    def destroy_node(self) -> None:
        if self._worker is not None:
            self._worker.close()
            self._worker = None
        super().destroy_node()


def main(args: Optional[List[str]] = None) -> None:
    """Spin until SIGINT. Not spin_node's EventsExecutor: it cannot pass message info, and
    the /clock and /gripper/touch callbacks need the source timestamps (the node's message
    rates are low: the single-threaded executor's cost per message does not matter here)."""
    exit_on_help(args, [PARAMS])
    use_fastdds_profile()
    rclpy.init(args=args)
    node = None
    try:
        node = ArmControlNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        join = node.lockstep_join
        while rclpy.ok():
            joining = join is not None and not join.joined
            executor.spin_once(timeout_sec=JOIN_PERIOD_S if joining else IDLE_SPIN_S)
            if joining:
                join.poll()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        if rclpy.ok():  # a message being taken as SIGINT shuts the context down: a clean exit
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
