"""arm_control_node in the real graph: bridge (physics) + particle filter + perception +
arm control over DDS in lockstep, an in-process test driver that sends requests and records.

The robot spawns at the base pose arm_control's own placement picks for the world's
cylinder (computed here from the truth, as the FSM would have driven there), lift up. One
run, in order (sim s):

- a goal before the localization has a pose (refused no_pose), a NaN goal (goal_nan), a
  goal in frame odom (unknown_frame), an unknown command word and a command that is not
  JSON (unknown_command, bad_command): each refused with its code, the state unchanged;
- a goal 1.5 m beyond the cylinder: failed, unreachable, with the planner's reason;
- until then no trajectory, no gripper command, and the joints stay where they spawned;
- the grasp: the perceived pose 2 cm off (from /perception/target_pose, as the FSM would
  send it); the re-plan at the pre-grasp from the closer view fixes it; a second goal
  while the arm works is refused busy and changes nothing; succeeded.

Judged from ground truth: the cylinder >= 5 cm above its spawn height over the whole hold
(3 s), between the pads, slipping < 1 cm relative to the TCP, no watched joint at its effort
limit; /arm/base_goal for the perceived cylinder within the navigation tolerance of the
spawn pose. A second run of the same world gives the same joint trajectories and gripper
commands, bit for bit.
"""
import json
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from trajectory_msgs.msg import JointTrajectory

from arm_control.core.arm import make_arm
from navgrasp_common.core.pose import Pose2D, wrap_angle, yaw_of_quaternion
from navgrasp_common.launch import NodeProcess
from navgrasp_common.stamps import ns_of, time_of
from navgrasp_eval.harness import DRIVER, Recorder, bridge, ros_node, run_lockstep
from regression import start_filter, start_perception
from sim_bridge.core import robot_model as rm
from sim_bridge.core.sim import Simulation
from sim_bridge.core.world_gen import generate_world

SEED = 3
CARRY = [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]  # lift up, arm folded: as when arriving at the table
MS = 1_000_000
NO_POSE_NS = 20 * MS  # request instants (ns)
NAN_NS = 500 * MS
FRAME_NS = 600 * MS
WORD_NS = 700 * MS
JSON_NS = 800 * MS
FAR_NS = 1_000 * MS
GRASP_NS = 2_000 * MS
BUSY_NS = 3_000 * MS
DURATION_S = 16.0
PERCEPTION_DELAY_NS = 200 * MS  # the driver reads perception this late (deterministic choice)
GOAL_OFFSET = np.array([0.02, 0.0, 0.0])  # m, the perceived pose this far off for the refinement
FAR = 1.5  # m beyond the cylinder, away from the base
LIFT_MIN = 0.05  # m above the spawn height, over the whole hold
HOLD_S = 3.0
SLIP_MAX = 0.01  # m relative to the TCP over the hold
CENTRED = 0.01  # m, cylinder axis from the pads' midplane
JOINTS_STILL = 0.01  # m / rad: measured joints stay this close to the spawn pose while refusing
BASE_GOAL_XY, BASE_GOAL_YAW = 0.05, math.radians(3.0)  # the navigation tolerance


def _pose_msg(stamp_ns, xyz, frame="map"):
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in xyz)
    msg.pose.orientation.w = 1.0
    return msg


def _xyz(msg):
    p = msg.pose.position
    return np.array([p.x, p.y, p.z])


def world_setup(seed):
    """The world, its true cylinder and the base pose arm_control's placement picks for it."""
    spec = generate_world(seed)
    smap = spec.semantic_map()
    truth = np.array([*spec.target_xy, spec.target_z])
    placement = make_arm(rm.build_urdf()).placer.place(truth, smap.table, smap)
    assert placement.ok, placement.reason
    return spec, truth, placement


def arm_run(seed=SEED):
    """One run of the schedule above; what the driver recorded, and the node's log."""
    spec, truth, placement = world_setup(seed)
    spawn = placement.pose
    pf = start_filter(initial_pose=[spawn.x, spawn.y, spawn.yaw])
    per = start_perception()
    arm = NodeProcess("arm_control", "arm_control_node", {"use_sim_time": True, "goal_sources": [DRIVER]})
    try:
        with ros_node() as (node, executor), bridge(
                seed=seed, duration_s=DURATION_S, spawn_x=spawn.x, spawn_y=spawn.y, spawn_yaw=spawn.yaw,
                initial_arm=CARRY,
                lockstep_participants=["arm_control", "particle_filter", "perception", DRIVER],
                lockstep_followers=["particle_filter", "perception", DRIVER]) as proc:
            rec = Recorder(node, {"/perception/target_pose": PoseStamped, "/arm/base_goal": PoseStamped,
                                  "/arm_controller/joint_trajectory": JointTrajectory,
                                  "/gripper_controller/command": Float64, "/ground_truth/target_pose": PoseStamped,
                                  "/ground_truth/odom": Odometry, "/joint_states": JointState,
                                  "/diagnostics": DiagnosticArray})
            statuses = []
            status_sub = node.create_subscription(String, "/arm/status",
                                                  lambda m: statuses.append(json.loads(m.data)), 1000)
            goal_pub = node.create_publisher(PoseStamped, "/arm/goal", 10)
            cmd_pub = node.create_publisher(String, "/arm/command", 10)
            sent = {}

            def perceived(stamp_ns):
                seen = [m for m in rec.messages["/perception/target_pose"]
                        if ns_of(m.header.stamp) <= stamp_ns - PERCEPTION_DELAY_NS]
                return _xyz(seen[-1]) if seen else None

            def send(key, stamp_ns, what):
                if key in sent:
                    return
                if isinstance(what, str):
                    cmd_pub.publish(String(data=what))
                    sent[key] = what
                elif what is not None:
                    goal_pub.publish(what)
                    sent[key] = _xyz(what)

            def on_instant(stamp_ns):
                est = perceived(stamp_ns)
                if stamp_ns >= NO_POSE_NS:
                    send("no_pose", stamp_ns, _pose_msg(NO_POSE_NS, truth))
                if stamp_ns >= NAN_NS:
                    send("nan", stamp_ns, _pose_msg(NAN_NS, [float("nan"), 0.0, 0.7]))
                if stamp_ns >= FRAME_NS:
                    send("frame", stamp_ns, _pose_msg(FRAME_NS, truth, frame="odom"))
                if stamp_ns >= WORD_NS:
                    send("word", stamp_ns, json.dumps({"command": "dance", "stamp": WORD_NS}))
                if stamp_ns >= JSON_NS:
                    send("json", stamp_ns, "grasp please")
                if stamp_ns >= FAR_NS and est is not None:
                    away = np.array([est[0] - spawn.x, est[1] - spawn.y, 0.0])
                    far = est + FAR * away / np.linalg.norm(away)
                    send("far", stamp_ns, _pose_msg(FAR_NS, far))
                if stamp_ns >= GRASP_NS and est is not None:
                    send("grasp", stamp_ns, _pose_msg(GRASP_NS, est + GOAL_OFFSET))
                if stamp_ns >= BUSY_NS and est is not None:
                    send("busy", stamp_ns, _pose_msg(BUSY_NS, est))

            run_lockstep(node, executor, proc, on_instant, matched=[status_sub],
                         upstream={"perception": PERCEPTION_DELAY_NS})
            executor.spin_once(timeout_sec=0.2)
            log = arm.log()
    finally:
        arm.stop()
        per.stop()
        pf.stop()
    return dict(spec=spec, truth=truth, placement=placement, statuses=statuses, sent=sent, log=log,
                **{k: list(v) for k, v in rec.messages.items()})


@pytest.fixture(scope="module")
def first_run():
    return arm_run()


def _status_of(statuses, goal_ns, pred=lambda s: True):
    return next((s for s in statuses if s.get("goal_stamp") == goal_ns and pred(s)), None)


def _refusal(statuses, goal_ns):
    return next((s["refused"] for s in statuses if s["refused"] and s["refused"]["goal_stamp"] == goal_ns), None)


def test_bad_requests_are_refused_and_the_arm_does_not_move(first_run):
    r = first_run
    st = r["statuses"]
    ctx = f"statuses {st[:12]}\n--- arm_control log ---\n{r['log'][-4000:]}"
    for ns, code in ((NO_POSE_NS, "no_pose"), (NAN_NS, "goal_nan"), (FRAME_NS, "unknown_frame"),
                     (WORD_NS, "unknown_command")):
        ref = _refusal(st, ns)
        assert ref is not None and ref["code"] == code, f"request at {ns / 1e9} s: {ref}\n{ctx}"
    bad_json = next((s["refused"] for s in st if s["refused"] and s["refused"]["code"] == "bad_command"), None)
    assert bad_json is not None and JSON_NS <= bad_json["stamp"] < FAR_NS, ctx
    before_far = [s for s in st if s["stamp"] < FAR_NS]
    assert before_far and all(s["state"] == "idle" for s in before_far), ctx
    # one log line each
    for code in ("no_pose", "goal_nan", "unknown_frame", "unknown_command", "bad_command"):
        assert r["log"].count(f"request refused ({code})") == 1, f"{code}\n{ctx}"


def test_unreachable_goal_fails_with_the_reason_and_no_motion(first_run):
    r = first_run
    st = r["statuses"]
    ctx = f"--- arm_control log ---\n{r['log'][-4000:]}"
    far = _status_of(st, FAR_NS, lambda s: s["state"] == "failed")
    assert far is not None, f"{st[:20]}\n{ctx}"
    assert far["code"] == "unreachable" and "no valid grasp" in far["reason"], far
    assert far["stamp"] - FAR_NS < 200 * MS, far  # decided at once, no motion first
    early = [m for m in r["/arm_controller/joint_trajectory"] if ns_of(m.header.stamp) < GRASP_NS]
    assert not early, f"{len(early)} trajectories before the grasp goal"
    assert len(r["/gripper_controller/command"]) > 0  # the grasp run commands it (recorded at all)
    idx = [r["/joint_states"][0].name.index(n) for n in rm.TRAJECTORY_JOINTS]
    still = [m for m in r["/joint_states"] if ns_of(m.header.stamp) <= GRASP_NS + 40 * MS]
    worst = max(abs(m.position[i] - CARRY[k]) for m in still for k, i in enumerate(idx))
    assert worst < JOINTS_STILL, f"joints moved {worst:.4f} while refusing goals"


def _tcp_relative(kin, js, odom, cyl):
    """The cylinder centre in the TCP frame, from measured joints, the true base and cylinder."""
    p = odom.pose.pose
    kin.place_base((p.position.x, p.position.y, p.position.z),
                   (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w))
    for name, q in zip(js.name, js.position):
        if name in kin.joint_index:
            kin.client.resetJointState(kin.robot_id, kin.joint_index[name], q)
    pos, quat = kin.link_pose(rm.TCP_LINK)
    rot = np.array(kin.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
    return rot.T @ (_xyz(cyl) - np.asarray(pos))


def _at(msgs, ns):
    """The last message stamped at or before ``ns``."""
    before = [m for m in msgs if ns_of(m.header.stamp) <= ns]
    return before[-1]


def test_grasp_from_a_pose_2cm_off_is_refined_and_succeeds(first_run):
    r = first_run
    st = r["statuses"]
    ctx = f"statuses {[s for s in st if s['goal_stamp'] == GRASP_NS][-6:]}\n--- arm_control log ---\n{r['log'][-5000:]}"
    done = _status_of(st, GRASP_NS, lambda s: s["state"] in ("succeeded", "failed"))
    assert done is not None and done["state"] == "succeeded", ctx
    assert done["refinements"] >= 1, ctx
    t_done = done["stamp"]
    # the busy goal was refused and changed nothing
    busy = _refusal(st, BUSY_NS)
    assert busy is not None and busy["code"] == "busy", ctx
    assert all(s["goal_stamp"] == GRASP_NS for s in st if GRASP_NS < s["stamp"] <= t_done), ctx

    gt = r["/ground_truth/target_pose"]
    z0 = _xyz(gt[0])[2]
    hold = [m for m in gt if t_done - HOLD_S * 1e9 <= ns_of(m.header.stamp) <= t_done]
    assert len(hold) >= 5, len(hold)
    lift = min(_xyz(m)[2] - z0 for m in hold)
    assert lift >= LIFT_MIN, f"cylinder only {lift:.3f} m above its spawn height during the hold\n{ctx}"
    kin = Simulation()
    try:
        kin.build(r["spec"], spawn=r["placement"].pose)
        rel = [_tcp_relative(kin, _at(r["/joint_states"], ns), _at(r["/ground_truth/odom"], ns), _at(gt, ns))
               for ns in (ns_of(hold[0].header.stamp), ns_of(hold[-1].header.stamp))]  # truth at 2 Hz
    finally:
        kin.close()
    slip = float(np.linalg.norm(rel[1] - rel[0]))
    js = _at(r["/joint_states"], t_done)
    opening = rm.DEFAULT_GEOMETRY.finger_open_gap - sum(js.position[js.name.index(n)] for n in rm.FINGER_JOINTS)
    efforts = [float(kv.value) for d in r["/diagnostics"] for kv in d.status[0].values
               if kv.key.endswith(".peak_ratio") and kv.key.split(".")[0] not in rm.WHEEL_JOINTS]
    t_goal = (t_done - GRASP_NS) / 1e9 - HOLD_S
    print(f"seed {SEED}: {done['grasp']}, {done['refinements']} refinement(s), goal to verified lift "
          f"{t_goal:.2f} sim-s (succeeded {(t_done - GRASP_NS) / 1e9:.2f} s after the goal), lift "
          f"{lift * 100:.1f} cm, slip {slip * 1000:.1f} mm, cylinder in the TCP frame {np.round(rel[1], 4)}, "
          f"pads {opening * 1000:.1f} mm, peak effort ratio {max(efforts):.2f}")
    assert slip < SLIP_MAX, f"slipped {slip * 1000:.1f} mm relative to the TCP"
    assert abs(rel[1][1]) <= CENTRED, f"cylinder {rel[1][1] * 1000:.1f} mm off the pads' midplane"
    assert abs(opening - 0.08) <= 0.01, f"pads at {opening:.4f} m"
    assert max(efforts) < 1.0, f"a joint at its effort limit: {max(efforts)}"


def test_base_goal_for_the_perceived_cylinder(first_run):
    r = first_run
    goals = r["/arm/base_goal"]
    assert goals, f"no /arm/base_goal\n{r['log'][-3000:]}"
    g = goals[0].pose
    spawn = r["placement"].pose
    yaw = yaw_of_quaternion(g.orientation.x, g.orientation.y, g.orientation.z, g.orientation.w)
    dxy = math.hypot(g.position.x - spawn.x, g.position.y - spawn.y)
    dyaw = abs(wrap_angle(yaw - spawn.yaw))
    print(f"base goal {Pose2D(g.position.x, g.position.y, yaw)} vs spawn {spawn}: {dxy * 100:.1f} cm, "
          f"{math.degrees(dyaw):.2f} deg; {len(goals)} goal(s), first at {ns_of(goals[0].header.stamp) / 1e9:.2f} s")
    assert goals[0].header.frame_id == "map"
    assert dxy <= BASE_GOAL_XY and dyaw <= BASE_GOAL_YAW


def _commands(r):
    traj = [(m.header.stamp.sec, m.header.stamp.nanosec, tuple(m.joint_names),
             tuple((tuple(p.positions), p.time_from_start.sec, p.time_from_start.nanosec) for p in m.points))
            for m in r["/arm_controller/joint_trajectory"]]
    return traj, [m.data for m in r["/gripper_controller/command"]]


def test_same_world_same_trajectories(first_run):
    again = arm_run()
    a, b = _commands(first_run), _commands(again)
    assert a[0], "no trajectories"
    assert len(a[0]) == len(b[0]), (len(a[0]), len(b[0]))
    diff = next((i for i, (u, v) in enumerate(zip(a[0], b[0])) if u != v), None)
    assert diff is None, f"trajectory {diff} differs: {a[0][diff][:2]} vs {b[0][diff][:2]}"
    assert a[1] == b[1], (a[1], b[1])
