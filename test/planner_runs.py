"""One lockstep run of bridge + particle filter + planner over DDS, driven by the test:
goals (and cancels) published at chosen instants or in reaction to the planner's status,
everything the evaluation needs recorded. Used by test_planner.py and
test_planner_scenes.py; the planner only ever sees the filter's poses."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
from navgrasp_common.core.pose import quaternion_of_yaw, wrap_angle, yaw_of_quaternion
from navgrasp_common.launch import NodeProcess
from navgrasp_common.stamps import ns_of, time_of
from regression import QOS, start_filter
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray

from navgrasp_eval.harness import DRIVER, bridge, ros_node, run_lockstep

ARM_RAISED = [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]  # lift up: the stowed forearm clears the table edge
XY_TOLERANCE = 0.03  # m, ground truth at the end vs the goal
YAW_TOLERANCE = math.radians(2.0)


def goal_msg(stamp_ns: int, x: float, y: float, yaw: float, frame: str = "map") -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), frame
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    q = quaternion_of_yaw(yaw) if math.isfinite(yaw) else (0.0, 0.0, 0.0, 1.0)
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = q
    return msg


@dataclass
class Run:
    statuses: List[dict] = field(default_factory=list)
    cmds: List[TwistStamped] = field(default_factory=list)
    truth: List[Odometry] = field(default_factory=list)
    paths: List[Path] = field(default_factory=list)
    scenes: List[MarkerArray] = field(default_factory=list)
    sent: Dict[str, int] = field(default_factory=dict)  # label -> instant (ns) it was published at
    log: str = ""

    def first(self, pred: Callable[[dict], bool]) -> Optional[dict]:
        return next((s for s in self.statuses if pred(s)), None)

    def outcome(self, goal_ns: int) -> Optional[dict]:
        """The first final status (succeeded, failed, canceled) of the goal stamped goal_ns."""
        return self.first(lambda s: s["goal_stamp"] == goal_ns and s["state"] in ("succeeded", "failed", "canceled"))

    def context(self) -> str:
        return f"statuses {self.statuses[-5:]}\n--- planner log ---\n{self.log[-3000:]}"

    def truth_at(self, stamp_ns: int) -> Odometry:
        """The last ground-truth odometry stamped at or before stamp_ns."""
        return [m for m in self.truth if ns_of(m.header.stamp) <= stamp_ns][-1]

    def final_error(self, x: float, y: float, yaw: float):
        """(m, rad) of the last ground truth against (x, y, yaw)."""
        end = self.truth[-1].pose.pose
        q = end.orientation
        return (math.hypot(end.position.x - x, end.position.y - y),
                abs(wrap_angle(yaw_of_quaternion(q.x, q.y, q.z, q.w) - yaw)))

    def cube_positions(self, scene: MarkerArray) -> Dict[int, tuple]:
        return {m.id: (m.pose.position.x, m.pose.position.y) for m in scene.markers if m.ns == "cubes"}


Script = Callable[[int, Run, Callable[[str, object], None]], None]


def planner_run(seed: int, duration_s: float, script: Script, world_edits: str = "",
                planner_params: Optional[dict] = None) -> Run:
    """Run the graph on world ``seed`` for ``duration_s`` sim s. At every instant
    ``script(stamp_ns, run, send)`` may call ``send("goal", PoseStamped)`` or
    ``send("cancel", None)`` (it sees what the run recorded so far)."""
    run = Run()
    pf = start_filter()
    planner = NodeProcess("planner", "planner_node",
                          {"use_sim_time": True, "goal_sources": [DRIVER], **(planner_params or {})})
    try:
        with ros_node() as (node, executor), bridge(
                seed=seed, duration_s=duration_s, camera_rate_hz=1.0, initial_arm=ARM_RAISED,
                world_edits=world_edits, lockstep_participants=["planner", "particle_filter", DRIVER],
                lockstep_followers=["particle_filter", DRIVER]) as proc:
            status_sub = node.create_subscription(String, "/navigate/status",
                                                  lambda m: run.statuses.append(json.loads(m.data)), QOS)
            node.create_subscription(TwistStamped, "/cmd_vel", run.cmds.append, QOS)
            node.create_subscription(Odometry, "/ground_truth/odom", run.truth.append, QOS)
            node.create_subscription(Path, "/planner/path", run.paths.append, QOS)
            node.create_subscription(MarkerArray, "/viz/scene", run.scenes.append, QOS)
            goal_pub = node.create_publisher(PoseStamped, "/navigate/goal", QOS)
            cancel_pub = node.create_publisher(Header, "/navigate/cancel", QOS)

            def on_instant(stamp_ns: int) -> None:
                def send(what: str, msg) -> None:
                    if what == "goal":
                        goal_pub.publish(msg)
                    else:
                        cancel_pub.publish(Header(stamp=time_of(stamp_ns)))
                    run.sent.setdefault(what if what == "cancel" else f"goal@{ns_of(msg.header.stamp)}", stamp_ns)
                script(stamp_ns, run, send)

            run_lockstep(node, executor, proc, on_instant, matched=[status_sub])
            executor.spin_once(timeout_sec=0.2)
            run.log = planner.log()
    finally:
        planner.stop()
        pf.stop()
    return run


def timed_goals(goals: Dict[int, PoseStamped]) -> Script:
    """A script that publishes each goal at the first instant at or after its key (ns)."""
    pending = dict(goals)

    def script(stamp_ns: int, run: Run, send) -> None:
        for at in sorted(pending):
            if stamp_ns >= at:
                send("goal", pending.pop(at))
    return script
