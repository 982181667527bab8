"""referee: judges the mission from ground truth, independently of the autonomy.

Evaluation only (``ros2 run navgrasp_eval referee``): reads /ground_truth/target_pose and
/ground_truth/gripper_pose (same instants), /ground_truth/contacts, /diagnostics (effort
ratios), /viz/scene (true cube poses) and /fsm/state (only to check the FSM's claim);
the judgement is :class:`~navgrasp_eval.referee_core.Referee`. Publishes /referee/verdict
(latched JSON) on every change, writes it to ``summary_path`` at the end and exits
``end_after_s`` after the FSM's final state (or at ``duration_s``), with code 0 on a
success, 1 otherwise.
"""
from __future__ import annotations

import json
from typing import Dict, List, Optional

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from navgrasp_common import qos
from navgrasp_common.core.text_input import TextInputError, load_json
from navgrasp_common.lockstep import LockstepParticipant
from navgrasp_common.node_support import NavgraspNode, exit_on_help, use_fastdds_profile
from navgrasp_common.sim_clock import take_over_sim_clock
from navgrasp_common.stamps import ns_of
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from .parameters import REFEREE
from .referee_core import Referee

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _xyz(p) -> tuple:
    return (p.position.x, p.position.y, p.position.z)


def _q(p) -> tuple:
    return (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)


class RefereeNode(NavgraspNode):
    def __init__(self) -> None:
        super().__init__(REFEREE)
        self.ref = Referee(REFEREE.config(self.p), ignore_joints=tuple(self.p["ignore_effort_joints"]))
        self._targets: Dict[int, PoseStamped] = {}
        self._tcps: Dict[int, PoseStamped] = {}
        self._last_verdict: Optional[str] = None
        self.end_ns: Optional[int] = None
        self.now_ns = 0
        self.done = False
        self.pub = self.create_publisher(String, "/referee/verdict", LATCHED)
        subs = [self.create_subscription(PoseStamped, "/ground_truth/target_pose",
                                         lambda m: self._pose(self._targets, m), qos.RELIABLE),
                self.create_subscription(PoseStamped, "/ground_truth/gripper_pose",
                                         lambda m: self._pose(self._tcps, m), qos.RELIABLE),
                self.create_subscription(String, "/ground_truth/contacts", self._on_contacts, qos.RELIABLE),
                self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, qos.RELIABLE),
                self.create_subscription(MarkerArray, "/viz/scene", self._on_scene, qos.RELIABLE),
                self.create_subscription(String, "/fsm/state", self._on_fsm, LATCHED)]
        self.create_subscription(Clock, "/clock", self._on_clock, qos.CLOCK)
        take_over_sim_clock(self)  # the referee keeps its sim time from stamps: no TimeSource reader
        self.lockstep = (LockstepParticipant(self, inputs=subs, subscribe_clock=False,
                                             ack_ahead_ns=int(self.p["lockstep_lead_s"] * 1e9))
                         if self.p["lockstep"] else None)

    def _pose(self, store: Dict[int, PoseStamped], msg: PoseStamped) -> None:
        store[ns_of(msg.header.stamp)] = msg
        for t in sorted(set(self._targets) & set(self._tcps)):
            target, tcp = self._targets.pop(t).pose, self._tcps.pop(t).pose
            self.ref.sample(t, _xyz(target), _q(target), _xyz(tcp), _q(tcp))
        self._publish()

    def _json(self, msg: String, topic: str):
        """The JSON object in ``msg``, or None (logged in one line) if it is not one."""
        try:
            doc = load_json(msg.data, topic)
        except TextInputError as exc:
            self.get_logger().warning(f"{topic} ignored: {exc}")
            return None
        if not isinstance(doc, dict):
            self.get_logger().warning(f"{topic} ignored: not a JSON object")
            return None
        return doc

    def _on_contacts(self, msg: String) -> None:
        doc = self._json(msg, "/ground_truth/contacts")
        if doc is None:
            return
        self.ref.contacts(int(doc.get("stamp", 0)), doc.get("table", False), doc.get("walls", False),
                          doc.get("cubes", []))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        ratios = {}
        for status in msg.status:
            for kv in status.values:
                if kv.key.endswith(".peak_ratio"):
                    ratios[kv.key[:-len(".peak_ratio")]] = float(kv.value)
        self.ref.efforts(ns_of(msg.header.stamp), ratios)

    def _on_scene(self, msg: MarkerArray) -> None:
        self.ref.cubes({m.text or str(m.id): (m.pose.position.x, m.pose.position.y)
                        for m in msg.markers if m.ns == "cubes"})

    def _on_fsm(self, msg: String) -> None:
        doc = self._json(msg, "/fsm/state")
        if doc is None:
            return
        self.ref.fsm(doc.get("state", ""), doc.get("final", False))
        if doc.get("final") and self.end_ns is None:
            self.end_ns = int(doc.get("stamp", self.now_ns)) + int(self.p["end_after_s"] * 1e9)
            self.get_logger().info(f"the FSM ended in {doc.get('state')}: watching until "
                                   f"t={self.end_ns / 1e9:.2f} s")

    def _on_clock(self, msg: Clock) -> None:
        self.now_ns = ns_of(msg.clock)
        if self.lockstep is not None:
            self.lockstep.on_clock(self.now_ns)
        d = self.p["duration_s"]
        if (self.end_ns is not None and self.now_ns >= self.end_ns) or (d > 0 and self.now_ns >= d * 1e9):
            self.done = True

    def _publish(self) -> None:
        v = self.ref.verdict()
        key = json.dumps({k: x for k, x in v.items() if k != "stamp"})
        if key != self._last_verdict:
            self._last_verdict = key
            self.pub.publish(String(data=json.dumps(v)))

    def finish(self) -> dict:
        v = self.ref.verdict()
        self.pub.publish(String(data=json.dumps(v)))
        if self.p["summary_path"]:
            with open(self.p["summary_path"], "w", encoding="utf-8") as fh:
                json.dump({"referee": v}, fh, indent=2)
        self.get_logger().info(f"verdict: {'SUCCESS' if v['success'] else 'FAILURE'} "
                               f"{'; '.join(v['reasons'])}".rstrip())
        return v


def main(args: Optional[List[str]] = None) -> None:
    exit_on_help(args, [REFEREE])
    use_fastdds_profile()
    rclpy.init(args=args)
    node = None
    code = 1
    try:
        node = RefereeNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not node.done:
            executor.spin_once(timeout_sec=0.1)
        code = 0 if node.finish()["success"] else 1
    except (KeyboardInterrupt, ExternalShutdownException):
        if node is not None:
            node.finish()
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    raise SystemExit(code)


if __name__ == "__main__":
    main()
