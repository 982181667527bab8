"""Grasp runs for tests and benchmarks: the arm_control graph in lockstep, judged from truth.

Evaluation only (reads ground truth). :func:`run_arm_graph` starts the particle filter,
perception and arm_control_node as processes and the sim bridge with the robot spawned at
a given pose, takes part in the lockstep as the test driver (requests scripted per
instant, the perceived pose read ``PERCEPTION_DELAY_NS`` late so that the driver's choice
is deterministic) and records what the judge needs. :func:`judge_grasp` decides from
ground truth whether the grasp of the goal stamped ``goal_ns`` held: the cylinder at least
``LIFT_MIN`` above its spawn height over the whole hold, slipping less than ``SLIP_MAX``
relative to the TCP, centred between the pads; with the effort ratios and table contacts
of the run. The TCP and the contacts come from the robot's own model in a DIRECT pybullet
client (the measured joints, the true base), independently of arm_control's kinematics.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.robot_geometry import DEFAULT_GEOMETRY
from navgrasp_common.core.robot_names import FINGER_JOINTS, TCP_LINK, WHEEL_JOINTS
from navgrasp_common.launch import NodeProcess
from navgrasp_common.stamps import ns_of, time_of
from sensor_msgs.msg import JointState
from sim_bridge.core.sim import Simulation
from std_msgs.msg import Float64, String
from trajectory_msgs.msg import JointTrajectory

from .harness import DRIVER, Recorder, bridge, ros_node, run_lockstep

CARRY = [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]  # lift up, arm folded: as when arriving at the table
#: CARRY with the wrist pitched up: at the grasp distance the folded gripper of CARRY can hide
#: the cylinder from the camera (seed 501: not one red pixel); this one leaves it in view
LOOK = [0.45, 0.0, -1.5, 2.5, -1.0, 0.0]
PERCEPTION_DELAY_NS = 200_000_000  # the driver reads /perception/target_pose this late
LIFT_MIN = 0.05  # m above the spawn height, over the whole hold
HOLD_S = 3.0  # s, the hold before success
SLIP_MAX = 0.01  # m relative to the TCP over the hold
CENTRED = 0.01  # m, cylinder axis from the pads' midplane
HOLD_OPENING = 0.08  # m, the pads on the cylinder
TOPICS = {"/perception/target_pose": PoseStamped, "/arm/base_goal": PoseStamped,
          "/arm_controller/joint_trajectory": JointTrajectory, "/gripper_controller/command": Float64,
          "/ground_truth/target_pose": PoseStamped, "/ground_truth/odom": Odometry, "/joint_states": JointState,
          "/diagnostics": DiagnosticArray}


def pose_msg(stamp_ns: int, xyz, frame: str = "map") -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in xyz)
    msg.pose.orientation.w = 1.0
    return msg


def xyz(msg) -> np.ndarray:
    p = msg.pose.position
    return np.array([p.x, p.y, p.z])


def at(msgs: Sequence, ns: int):
    """The last message stamped at or before ``ns``."""
    return [m for m in msgs if ns_of(m.header.stamp) <= ns][-1]


def world_setup(seed: int, placer):
    """(world spec, true cylinder centre, ``placer.place`` of it): where arm_control's own
    base placement stands the robot for the world (``placer``: an arm_control BasePlacer)."""
    from navgrasp_common.core.world_gen import generate_world
    spec = generate_world(seed)
    smap = spec.semantic_map()
    truth = np.array([*spec.target_xy, spec.target_z])
    return spec, truth, placer.place(truth, smap.table, smap)


@dataclass
class Driver:
    """What a schedule may use each instant: publish requests (or, without arm_control,
    commands to the bridge), the perceived pose, the recorded messages."""
    goal: Callable[[PoseStamped], None]
    command: Callable[[str], None]
    perceived: Callable[[int], Optional[np.ndarray]]  # the estimate usable at an instant, or None
    trajectory: Optional[Callable[[JointTrajectory], None]] = None
    gripper: Optional[Callable[[float], None]] = None
    messages: Optional[Dict[str, list]] = None


def run_arm_graph(seed: int, spawn: Pose2D, duration_s: float, schedule: Callable[[int, Driver], None],
                  world_edits: Optional[dict] = None, arm_params: Optional[dict] = None,
                  initial_arm: Sequence[float] = CARRY, with_arm: bool = True, with_perception: bool = True) -> dict:
    """One lockstep run; ``schedule(stamp_ns, driver)`` each instant. Returns the recorded
    topics (TOPICS), ``statuses`` (/arm/status as dicts), ``log`` and ``arm_rc`` (arm_control's
    log and its exit code after SIGINT).
    ``with_arm`` False: no arm_control; the driver is an actor that commands the arm itself.
    ``with_perception`` False: no perception node (arm_control without target sources)."""
    extra = {"world_edits": json.dumps(world_edits)} if world_edits else {}
    pf = NodeProcess("localization", "particle_filter_node",
                     {"use_sim_time": True, "initial_pose": [spawn.x, spawn.y, spawn.yaw]})
    per = NodeProcess("perception", "perception_node", {"use_sim_time": True}) if with_perception else None
    params = {"use_sim_time": True, "goal_sources": [DRIVER], **({} if with_perception else {"target_sources": []}),
              **(arm_params or {})}
    arm = NodeProcess("arm_control", "arm_control_node", params) if with_arm else None
    seen = ["perception"] if with_perception else []
    participants = ["particle_filter", *seen, DRIVER] + (["arm_control"] if with_arm else [])
    followers = ["particle_filter", *seen] + ([DRIVER] if with_arm else [])
    log, arm_rc = "", None
    try:
        with ros_node() as (node, executor), bridge(
                seed=seed, duration_s=float(duration_s), spawn_x=spawn.x, spawn_y=spawn.y, spawn_yaw=spawn.yaw,
                initial_arm=list(initial_arm), lockstep_participants=participants, lockstep_followers=followers,
                **extra) as proc:
            rec = Recorder(node, TOPICS)
            statuses: List[dict] = []
            status_sub = node.create_subscription(String, "/arm/status",
                                                  lambda m: statuses.append(json.loads(m.data)), 1000)
            goal_pub = node.create_publisher(PoseStamped, "/arm/goal", 10)
            cmd_pub = node.create_publisher(String, "/arm/command", 10)
            traj_pub = grip_pub = None
            if not with_arm:
                traj_pub = node.create_publisher(JointTrajectory, "/arm_controller/joint_trajectory", 10)
                grip_pub = node.create_publisher(Float64, "/gripper_controller/command", 10)

            def perceived(stamp_ns: int) -> Optional[np.ndarray]:
                seen = [m for m in rec.messages["/perception/target_pose"]
                        if ns_of(m.header.stamp) <= stamp_ns - PERCEPTION_DELAY_NS]
                return xyz(seen[-1]) if seen else None

            driver = Driver(goal_pub.publish, lambda text: cmd_pub.publish(String(data=text)), perceived,
                            traj_pub.publish if traj_pub else None,
                            (lambda v: grip_pub.publish(Float64(data=float(v)))) if grip_pub else None,
                            rec.messages)
            run_lockstep(node, executor, proc, lambda ns: schedule(ns, driver),
                         matched=[status_sub] if with_arm else [],
                         upstream={"perception": PERCEPTION_DELAY_NS} if with_perception else None)
            executor.spin_once(timeout_sec=0.2)
            log = arm.log() if arm else ""
    finally:
        for proc_ in (arm, per, pf):
            if proc_ is not None:
                rc = proc_.stop()
                if proc_ is arm:
                    arm_rc = rc
    return dict(statuses=statuses, log=log, arm_rc=arm_rc, **{k: list(v) for k, v in rec.messages.items()})


class RobotModel:
    """The robot and the world in a DIRECT pybullet client, posed from measurements."""

    def __init__(self, spec, spawn: Pose2D) -> None:
        self.sim = Simulation()
        self.sim.build(spec, spawn=spawn)

    def close(self) -> None:
        self.sim.close()

    def pose(self, js, odom) -> None:
        """The robot at the true base pose with the measured joints."""
        sim, p = self.sim, odom.pose.pose
        sim.place_base((p.position.x, p.position.y, p.position.z),
                       (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w))
        for name, q in zip(js.name, js.position):
            if name in sim.joint_index:
                sim.client.resetJointState(sim.robot_id, sim.joint_index[name], q)

    def cylinder_in_tcp(self, js, odom, cylinder) -> np.ndarray:
        """The cylinder centre (a true pose message) in the TCP frame."""
        self.pose(js, odom)
        pos, quat = self.sim.link_pose(TCP_LINK)
        rot = np.array(self.sim.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return rot.T @ (xyz(cylinder) - np.asarray(pos))

    def touches_table(self, js, odom) -> bool:
        self.pose(js, odom)
        return bool(self.sim.client.getClosestPoints(self.sim.robot_id, self.sim.table_id, 0.0))


def pad_opening(js) -> float:
    return DEFAULT_GEOMETRY.finger_open_gap - sum(js.position[js.name.index(n)] for n in FINGER_JOINTS)


def effort_ratios(run: dict) -> List[float]:
    """Every /diagnostics peak effort ratio of the lift, arm and finger joints (not wheels)."""
    return [float(kv.value) for d in run["/diagnostics"] for kv in d.status[0].values
            if kv.key.endswith(".peak_ratio") and kv.key.split(".")[0] not in WHEEL_JOINTS]


def judge_hold(model: RobotModel, run: dict, start_ns: int, end_ns: int) -> Dict[str, object]:
    """From truth, over the hold [start_ns, end_ns]: the cylinder's least height above its
    spawn height, its slip relative to the TCP, its distance from the pads' midplane at the
    end, the pad opening at the end, and the verdict ``held``."""
    gt = run["/ground_truth/target_pose"]
    z0 = xyz(gt[0])[2]
    hold = [m for m in gt if start_ns <= ns_of(m.header.stamp) <= end_ns]
    out: Dict[str, object] = dict(held=False, lift_min=math.nan, slip=math.nan, centred=math.nan, opening=math.nan)
    if len(hold) < 2:
        return out
    rel = [model.cylinder_in_tcp(at(run["/joint_states"], ns), at(run["/ground_truth/odom"], ns), at(gt, ns))
           for ns in (ns_of(hold[0].header.stamp), ns_of(hold[-1].header.stamp))]  # truth at 2 Hz
    out["lift_min"] = min(xyz(m)[2] - z0 for m in hold)
    out["slip"] = float(np.linalg.norm(rel[1] - rel[0]))
    out["centred"] = abs(float(rel[1][1]))
    out["opening"] = pad_opening(at(run["/joint_states"], end_ns))
    out["held"] = bool(out["lift_min"] >= LIFT_MIN and out["slip"] < SLIP_MAX and out["centred"] <= CENTRED
                       and abs(out["opening"] - HOLD_OPENING) <= 0.01)
    return out


def table_contacts(model: RobotModel, run: dict) -> int:
    """/joint_states samples (10 Hz of them) at which the robot model touches the table."""
    return sum(model.touches_table(js, at(run["/ground_truth/odom"], ns_of(js.header.stamp)))
               for js in run["/joint_states"][::5])


def phase_times(statuses: Sequence[dict], goal_ns: int) -> Dict[str, float]:
    """Sim s spent in each phase of the grasp of ``goal_ns`` (from /arm/status: first stamp
    of a phase to the first stamp of the next), in the order entered; a phase entered twice
    (a refinement re-plans) adds up."""
    out: Dict[str, float] = {}
    changes = [(s["stamp"], s["state"]) for i, s in enumerate(statuses)
               if i == 0 or s["state"] != statuses[i - 1]["state"]]
    for (t0, phase), (t1, _) in zip(changes, changes[1:]):
        out[phase] = out.get(phase, 0.0) + (t1 - t0) / 1e9
    if changes:
        out = {"goal": (changes[0][0] - goal_ns) / 1e9, **out}
    return out


#: where a validated solve is judged as executed: the first /arm/status of the next phase
#: (the arm has reached the solve's joints within tolerance and dwelt there)
EXECUTED_AT = {"pregrasp": "descending", "grasp": "lifting", "lift": "succeeded"}


def executed_tcp_errors(model: RobotModel, run: dict, statuses: Sequence[dict]) -> Dict[str, float]:
    """Per waypoint of the plan (pregrasp, grasp, lift): the distance (m) from the TCP the
    validated solve reaches (``tcp_targets`` in /arm/status, base_link) to the TCP as
    executed: this robot model (the simulator's URDF, not arm_control's kinematics) posed
    with the /joint_states of the instant the next phase began, in base_link (the true base
    pose taken out). A refinement's re-plan counts its own targets (the status carries them)."""
    out: Dict[str, float] = {}
    for name, phase in EXECUTED_AT.items():
        s = next((s for s in statuses if s["state"] == phase and name in s.get("tcp_targets", {})), None)
        if s is None:
            continue
        model.pose(at(run["/joint_states"], s["stamp"]), at(run["/ground_truth/odom"], s["stamp"]))
        tcp, _ = model.sim.link_pose(TCP_LINK)
        base, quat = model.sim.link_pose("base_link")
        rot = np.array(model.sim.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        tcp_base = rot.T @ (np.asarray(tcp) - np.asarray(base))
        out[name] = float(np.linalg.norm(tcp_base - np.asarray(s["tcp_targets"][name])))
    return out


def judge_grasp(spec, spawn: Pose2D, run: dict, goal_ns: int, contacts: bool = False) -> Dict[str, object]:
    """Figures of arm_control's grasp of the goal stamped ``goal_ns`` (see the module doc);
    ``held`` is the verdict from truth over the hold before the node's success, ``succeeded``
    the node's own; ``phases_s`` (:func:`phase_times`) and ``tcp_errors``
    (:func:`executed_tcp_errors`)."""
    st = [s for s in run["statuses"] if s.get("goal_stamp") == goal_ns]
    done = next((s for s in st if s["state"] in ("succeeded", "failed")), None)
    lifted = next((s for s in st if s["state"] == "holding"), None)
    succeeded = bool(done and done["state"] == "succeeded")
    out: Dict[str, object] = {"succeeded": succeeded,
                              "state": done["state"] if done else (st[-1]["state"] if st else "none"),
                              "reason": done["reason"] if done else "", "grasp": st[-1]["grasp"] if st else "",
                              "refinements": st[-1]["refinements"] if st else 0,
                              "t_lift_s": (lifted["stamp"] - goal_ns) / 1e9 if lifted else math.nan,
                              "t_verified_s": (done["stamp"] - goal_ns) / 1e9 if succeeded else math.nan}
    out["phases_s"] = phase_times(st, goal_ns)
    ratios = effort_ratios(run)
    out["effort_max"] = max(ratios) if ratios else math.nan
    model = RobotModel(spec, spawn)
    try:
        if contacts:
            out["table_contacts"] = table_contacts(model, run)
        out["tcp_errors"] = executed_tcp_errors(model, run, st)
        if succeeded:
            out.update(judge_hold(model, run, done["stamp"] - int(HOLD_S * 1e9), done["stamp"]))
        else:
            out.update(judge_hold(model, run, 0, -1))
    finally:
        model.close()
    return out
