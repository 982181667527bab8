"""fsm_node: the mission. Topics become an observation, the pure transition function
(:func:`fsm.core.machine.step`) decides, its actions become goals and commands.

Each input is queued with its stamp; an instant at sim time t uses, from each source, the
latest message stamped at or before t minus that source's delay (after the source's
lockstep ack): every decision is a function of stamped inputs only, so the same world
gives the same states at the same sim times. The knowledge base (SWI-Prolog) is updated
with the pose, the base goal and the target before each step and answers its two gates.
Interfaces: see the package README.
"""
from __future__ import annotations

import json
import math
import os
from collections import deque
from typing import Deque, Dict, List, Optional, Tuple

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from navgrasp_common import qos
from navgrasp_common.core.pose import Pose2D, quaternion_of_yaw
from navgrasp_common.core.semantic_map import SemanticMapError, parse_semantic_map
from navgrasp_common.core.text_input import guarded_parse
from navgrasp_common.lockstep import LockstepJoin, LockstepParticipant
from navgrasp_common.node_support import (NavgraspNode, ThrottledWarnings, quiet_publisher, spin_node,
                                          warn_incompatible_qos)
from navgrasp_common.pose_msgs import MAP_FRAMES, PoseRejected, map_pose_2d
from navgrasp_common.resume import ResumeFile
from navgrasp_common.stamps import ns_of, time_of
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray

import rclpy

from .core.kb import KnowledgeBase, KnowledgeBaseUnavailable
from .core.machine import (ArmCommand, ArmGoal, GoalStatus, Memory, NavCancel, NavGoal, Observation,
                           step)
from .core.resume import memory_doc, memory_of
from .parameters import NODE_NAME, PARAMS

HISTORY_KEEP_NS = 5_000_000_000  # queued inputs kept this long behind the newest
LATCHED_STATUS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)


def state_json(mem: Memory, stamp_ns: int) -> str:
    """The /fsm/state text (fields in the package README)."""
    return json.dumps({
        "stamp": stamp_ns,
        "state": mem.state.value,
        "time_in_state": round(mem.time_in_state_s(stamp_ns), 3),
        "reason": (f"{mem.failure.value}: {mem.reason}" if mem.reason else mem.failure.value) if mem.failure else "",
        "final": mem.terminal,
        "failures": mem.failures,
        "failures_since_progress": mem.failures_since_progress,
        "resets": mem.resets,
        "history": [[s, round(t / 1e9, 3), why] for s, t, why in mem.history],
    }, separators=(",", ":"))


class Stamped:
    """Messages of one source, by stamp: ``latest(until)`` is the newest stamped <= until."""

    def __init__(self) -> None:
        self.items: Deque[Tuple[int, object]] = deque()

    def add(self, stamp_ns: int, value) -> None:
        if self.items and stamp_ns < self.items[-1][0]:
            self.items.clear()  # time went back (a reset)
        self.items.append((stamp_ns, value))
        # drop what no instant can ask for again: keep the newest that is old enough
        while len(self.items) > 1 and self.items[1][0] <= stamp_ns - HISTORY_KEEP_NS:
            self.items.popleft()

    def latest(self, until_ns: int) -> Tuple[Optional[int], Optional[object]]:
        for stamp, value in reversed(self.items):
            if stamp <= until_ns:
                return stamp, value
        return None, None


def _status(text: str) -> Tuple[int, GoalStatus]:
    """(stamp, status) of a /navigate/status or /arm/status JSON text; ValueError (one
    line, navgrasp_common's guarded entry point) if bad."""
    return guarded_parse(text, "status", lambda t: _status_of(json.loads(t)), error=ValueError)


def _status_of(doc) -> Tuple[int, GoalStatus]:
    if not isinstance(doc, dict) or not isinstance(doc.get("state"), str):
        raise ValueError("not an object with a 'state'")
    reason = doc.get("code") or doc.get("reason") or ""
    stamp = int(doc.get("stamp", 0))
    return stamp, GoalStatus(doc["state"], str(reason), int(doc.get("goal_stamp") or 0), stamp)


class FsmNode(NavgraspNode):
    def __init__(self) -> None:
        super().__init__(PARAMS)
        p = self.p
        self.cfg = PARAMS.config(p)
        self.kb = KnowledgeBase(gripper_range=(p["gripper_closed_m"], p["gripper_open_m"]),
                                reach_tolerance=(p["reach_tolerance_m"], p["reach_tolerance_rad"]),
                                on_tolerance=p["on_table_tolerance_m"])
        self._warnings = ThrottledWarnings(self, p["warn_throttle_s"])
        self.mem = Memory()
        self.map = None
        self.inputs: Dict[str, Stamped] = {k: Stamped() for k in ("pose", "target", "width", "nav", "arm", "base")}
        delays_s = {"pose": p["pose_delay_s"], "target": p["target_delay_s"], "width": p["target_delay_s"],
                    "nav": p["status_delay_s"], "arm": p["status_delay_s"], "base": p["status_delay_s"]}
        self.delays = {k: int(round(v * 1e9)) for k, v in delays_s.items()}  # ns, per input
        self._target_stamp: Optional[int] = None
        self._last_step_ns: Optional[int] = None
        self._last_state_ns: Optional[int] = None
        self._last_knowledge_ns: Optional[int] = None
        self._last_ns = 0
        self._written = False

        quiet, warn = quiet_publisher(), warn_incompatible_qos(self)
        self.pub_goal = self.create_publisher(PoseStamped, "/navigate/goal", qos.RELIABLE, event_callbacks=quiet)
        self.pub_cancel = self.create_publisher(Header, "/navigate/cancel", qos.RELIABLE, event_callbacks=quiet)
        self.pub_arm_goal = self.create_publisher(PoseStamped, "/arm/goal", qos.RELIABLE, event_callbacks=quiet)
        self.pub_arm_cmd = self.create_publisher(String, "/arm/command", qos.RELIABLE, event_callbacks=quiet)
        self.pub_state = self.create_publisher(String, "/fsm/state", LATCHED_STATUS, event_callbacks=quiet)
        self.pub_knowledge = self.create_publisher(String, "/fsm/knowledge", qos.RELIABLE, event_callbacks=quiet)

        def sub(msg_type, topic, callback, profile):
            return self.create_subscription(msg_type, topic, callback, profile, event_callbacks=warn)

        self._map_sub = sub(String, "/semantic_map", self._on_map, qos.LATCHED)
        self._pose_sub = sub(PoseWithCovarianceStamped, "/localization/pose", self._on_pose, qos.RELIABLE)
        self._target_sub = sub(PoseStamped, "/perception/target_pose", self._on_target, qos.RELIABLE)
        inputs = [self._map_sub, self._pose_sub, self._target_sub,
                  sub(MarkerArray, "/perception/detections", self._on_detections, qos.RELIABLE),
                  sub(String, "/navigate/status", lambda m: self._on_status("nav", m), LATCHED_STATUS),
                  sub(String, "/arm/status", lambda m: self._on_status("arm", m), LATCHED_STATUS),
                  sub(PoseStamped, "/arm/base_goal", self._on_base_goal, qos.LATCHED)]
        self._resume = ResumeFile(p["resume_path"])
        self._resume_key = None
        self._resume_from_file()
        self._publish_state(self._last_ns)
        if p["lockstep"]:
            upstream = {}
            for source, delay in ((p["pose_source"], p["pose_delay_s"]), (p["target_source"], p["target_delay_s"]),
                                  (p["nav_source"], p["status_delay_s"]), (p["arm_source"], p["status_delay_s"])):
                if source:
                    ns = int(round(delay * 1e9))
                    upstream[source] = min(upstream.get(source, ns), ns)
            self.lockstep_join = LockstepJoin(
                self, lambda: LockstepParticipant(self, self.on_instant, name=NODE_NAME, inputs=inputs,
                                                  upstream=upstream),
                inputs=[self._map_sub, self._pose_sub], settle_s=p["lockstep_join_settle_s"])
        else:
            self.create_timer(p["step_period_s"], self._on_timer)
        self.get_logger().info(f"fsm: lockstep={p['lockstep']}, knowledge base {self.kb.rules}")

    # ------------------------------------------------------------------ crash recovery
    def _resume_from_file(self) -> None:
        """A restarted FSM: the memory and the last target estimate of the run before."""
        try:
            doc = self._resume.read()
            if doc is None:
                return
            mem = memory_of(doc["memory"])
            stamp = int(doc["stamp"])
            target, width = doc.get("target"), doc.get("width")
            if target is not None:
                self.inputs["target"].add(int(target[0]), tuple(float(v) for v in target[1:4]))
            if width is not None:
                self.inputs["width"].add(int(width[0]), (float(width[1]), str(width[2])))
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            self.get_logger().warning(f"resume file ignored, starting the mission over: {str(exc).splitlines()[0]}")
            return
        self.mem, self._last_ns = mem, stamp
        self.get_logger().warning(
            f"resuming from the memory kept at t={stamp / 1e9:.2f} s before a restart: state {mem.state.value} "
            f"(since t={mem.entered_ns / 1e9:.2f} s), {mem.failures} failures ({self.p['resume_path']})")

    def _keep_for_resume(self, stamp_ns: int) -> None:
        """Rewrite the resume file when the memory or the target estimate changed."""
        if not self._resume.enabled:
            return
        target = self.inputs["target"].items[-1] if self.inputs["target"].items else None
        width = self.inputs["width"].items[-1] if self.inputs["width"].items else None
        key = (target and target[0], width and width[0])
        if self._resume_key is not None and self._resume_key[0] is self.mem and self._resume_key[1] == key:
            return  # (the memory is immutable: the same object, the same memory)
        self._resume_key = (self.mem, key)
        self._resume.write({"stamp": stamp_ns, "memory": memory_doc(self.mem),
                            "target": None if target is None else [target[0], *target[1]],
                            "width": None if width is None else [width[0], *width[1]]})

    # ------------------------------------------------------------------ inputs
    def _on_map(self, msg: String) -> None:
        try:
            self.map = parse_semantic_map(msg.data)
        except SemanticMapError as exc:
            self._warnings.warn("map", f"semantic map ignored: {exc}")
            return
        self.kb.load_map(self.map)

    def _pose_of(self, msg, what: str) -> Optional[Pose2D]:
        try:
            return map_pose_2d(msg.header, msg.pose.pose if hasattr(msg.pose, "pose") else msg.pose,
                               self.map.room.walls if self.map is not None else None)
        except PoseRejected as exc:
            self._warnings.warn(what, f"{what} ignored: {exc}")
            return None

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        pose = self._pose_of(msg, "pose")
        if pose is not None:
            self.inputs["pose"].add(ns_of(msg.header.stamp), pose)

    def _on_base_goal(self, msg: PoseStamped) -> None:
        pose = self._pose_of(msg, "base goal")
        if pose is not None:
            self.inputs["base"].add(ns_of(msg.header.stamp), pose)

    def _on_target(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        xyz = (float(p.x), float(p.y), float(p.z))
        if msg.header.frame_id not in MAP_FRAMES or not all(math.isfinite(v) for v in xyz):
            self._warnings.warn("target", f"target pose ignored (frame '{msg.header.frame_id}', {xyz})")
            return
        self.inputs["target"].add(ns_of(msg.header.stamp), xyz)

    def _on_detections(self, msg: MarkerArray) -> None:
        for m in msg.markers:
            if m.ns == "target" and math.isfinite(m.scale.x) and m.scale.x > 0:
                red = m.color.r > 0.5 and m.color.g < 0.3 and m.color.b < 0.3
                self.inputs["width"].add(ns_of(m.header.stamp), (float(m.scale.x), "red" if red else "other"))

    def _on_status(self, which: str, msg: String) -> None:
        try:
            stamp, status = _status(msg.data)
        except (ValueError, TypeError) as exc:
            self._warnings.warn(which, f"/{'navigate' if which == 'nav' else 'arm'}/status ignored: {exc}")
            return
        self.inputs[which].add(stamp, status)

    # ------------------------------------------------------------------ the instant
    def _on_timer(self) -> None:
        now = self.get_clock().now().nanoseconds
        if now > 0 and now != self._last_ns:
            self.on_instant(now)

    def _latest(self, key: str, stamp_ns: int):
        return self.inputs[key].latest(stamp_ns - self.delays[key])

    def observe(self, stamp_ns: int) -> Observation:
        """The observation at ``stamp_ns``, the knowledge base updated first."""
        _, pose = self._latest("pose", stamp_ns)
        _, base = self._latest("base", stamp_ns)
        target_ns, target = self._latest("target", stamp_ns)
        _, seen = self._latest("width", stamp_ns)
        if pose is not None:
            self.kb.update_robot(pose)
        self.kb.update_base_goal(base)
        if target is not None and seen is not None and target_ns != self._target_stamp:
            width, color = seen  # perception's model of what it saw (marker scale and colour)
            self.kb.update_target(*target, width=width, stamp_ns=target_ns, color=color)
            self._target_stamp = target_ns
        _, nav = self._latest("nav", stamp_ns)
        _, arm = self._latest("arm", stamp_ns)
        m = self.map
        return Observation(stamp_ns, pose, m.table if m else None, m.room.walls if m else None, target,
                           self.kb.target_found(), self.kb.can_grasp(), base, nav, arm)

    def on_instant(self, stamp_ns: int) -> int:
        """Handle instant ``stamp_ns``: a step once ``step_period_s`` has passed since the
        last. Returns the stamp the node is done through: nothing is published before the
        next step (the lockstep acks that at once, not each instant)."""
        if stamp_ns < self._last_ns:  # a world reset: start the mission over
            for q in self.inputs.values():
                q.items.clear()
            self.mem, self._target_stamp, self._last_step_ns = Memory(), None, None
            self.kb.forget_target()
        self._last_ns = stamp_ns
        period = int(round(self.p["step_period_s"] * 1e9))
        if self._last_step_ns is not None and stamp_ns - self._last_step_ns < period:
            return self._last_step_ns + period - 1
        self._last_step_ns = stamp_ns
        before = self.mem
        self.mem, actions = step(self.mem, self.observe(stamp_ns), self.cfg)
        for action in actions:
            self._act(action)
        if self.mem.resent > before.resent:
            self.get_logger().warning(f"t={stamp_ns / 1e9:.2f} s: the {'planner' if self.mem.nav_goal is not before.nav_goal else 'arm'} "
                                      f"reports idle, not about our goal (restarted?): goal sent again "
                                      f"({self.mem.resent} so far)")
        if self.mem.state is not before.state:
            why = self.mem.history[-1][2]
            self.get_logger().info(f"t={stamp_ns / 1e9:.2f} s: {before.state.value} -> {self.mem.state.value}"
                                   + (f" ({why})" if why else ""))
            self._publish_state(stamp_ns)
            if self.mem.terminal:
                self.write_run_files()
        elif self._due(self._last_state_ns, stamp_ns, self.p["state_period_s"]):
            self._publish_state(stamp_ns)
        self._keep_for_resume(stamp_ns)
        if self._due(self._last_knowledge_ns, stamp_ns, self.p["knowledge_period_s"]):
            self._last_knowledge_ns = stamp_ns
            self.pub_knowledge.publish(String(data=json.dumps({"stamp": stamp_ns, "facts": self.kb.facts()})))
        return stamp_ns + period - 1

    @staticmethod
    def _due(last: Optional[int], now: int, period_s: float) -> bool:
        return period_s > 0 and (last is None or now - last >= period_s * 1e9)

    # ------------------------------------------------------------------ outputs
    def _pose_msg(self, stamp_ns: int, x: float, y: float, z: float = 0.0, yaw: float = 0.0) -> PoseStamped:
        msg = PoseStamped()
        msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), "map"
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), float(z)
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = quaternion_of_yaw(yaw)
        return msg

    def _act(self, action) -> None:
        if isinstance(action, NavGoal):
            g = action.pose
            self.pub_goal.publish(self._pose_msg(action.stamp_ns, g.x, g.y, yaw=g.yaw))
        elif isinstance(action, NavCancel):
            self.pub_cancel.publish(Header(stamp=time_of(action.stamp_ns), frame_id="map"))
        elif isinstance(action, ArmGoal):
            self.pub_arm_goal.publish(self._pose_msg(action.stamp_ns, *action.target))
        elif isinstance(action, ArmCommand):
            doc = {"command": action.command, "stamp": action.stamp_ns}
            if action.target is not None:
                doc["target"] = [round(v, 4) for v in action.target]
            self.pub_arm_cmd.publish(String(data=json.dumps(doc)))

    def _publish_state(self, stamp_ns: int) -> None:
        self._last_state_ns = stamp_ns
        self.pub_state.publish(String(data=state_json(self.mem, stamp_ns)))

    def write_run_files(self) -> None:
        """The state history and the knowledge base's facts into ``run_dir`` (once)."""
        run_dir = self.p["run_dir"]
        if not run_dir or self._written:
            return
        self._written = True
        os.makedirs(run_dir, exist_ok=True)
        with open(os.path.join(run_dir, "fsm_history.json"), "w", encoding="utf-8") as fh:
            fh.write(state_json(self.mem, self._last_ns) + "\n")
        with open(os.path.join(run_dir, "fsm_knowledge.json"), "w", encoding="utf-8") as fh:
            json.dump(self.kb.facts(), fh, indent=1)

    def destroy_node(self) -> None:
        self.write_run_files()
        super().destroy_node()


def main(args: Optional[List[str]] = None) -> None:
    try:
        spin_node(FsmNode, args, params=PARAMS)
    except KnowledgeBaseUnavailable as exc:  # no silent fallback: refuse to start, say why
        rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start without the knowledge base: {exc}")
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
