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
commands, bit for bit. A third run (the bridge's test-only ``world_edits``) moves the
cylinder 25 cm along the table while the arm descends onto it: the pads close on nothing
(no touch), re-open, the arm backs off to the pre-grasp, failed ``missed``, and a new base
goal follows for where the cylinder is now (the same pose: it still passes every check for
the moved cylinder, so the base is not sent on). The runs, the judge and the pybullet model of the
robot are in ``navgrasp_eval.grasp_eval`` (the grasp benchmark uses them too).
"""
import json
import math
import re

import numpy as np
import pytest

from arm_control.core.arm import make_arm
from navgrasp_common.core.pose import Pose2D, wrap_angle, yaw_of_quaternion
from navgrasp_common.stamps import ns_of
from navgrasp_eval.grasp_eval import (CARRY, CENTRED, HOLD_OPENING, HOLD_S, LIFT_MIN, SLIP_MAX, judge_grasp,
                                      pad_opening, pose_msg, run_arm_graph, world_setup, xyz)
from sim_bridge.core import robot_model as rm

SEED = 3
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
GOAL_OFFSET = np.array([0.02, 0.0, 0.0])  # m, the perceived pose this far off for the refinement
FAR = 1.5  # m beyond the cylinder, away from the base
JOINTS_STILL = 0.01  # m / rad: measured joints stay this close to the spawn pose while refusing
BASE_GOAL_XY, BASE_GOAL_YAW = 0.05, math.radians(3.0)  # the navigation tolerance
MISS_MOVE = 0.25  # m the cylinder is moved along the table during the descent
MISS_MOVE_S = 5.0  # sim s: while the arm descends onto it, 4.4-5.5 s (the test checks the phase)
MISS_DURATION_S = 16.0
PREGRASP_RISE = 0.095  # m the lift rises backing off (pregrasp_height 0.1, top-down / side from above)


def target_move(spec, distance=MISS_MOVE):
    """(dx, dy) in map: the cylinder moved ``distance`` along the table's long axis, towards
    the table's middle (it stays on the table, away from the gripper)."""
    t = spec.table
    local_x = math.cos(t.yaw) * (spec.target_xy[0] - t.x) + math.sin(t.yaw) * (spec.target_xy[1] - t.y)
    sign = -1.0 if local_x > 0 else 1.0
    return sign * distance * math.cos(t.yaw), sign * distance * math.sin(t.yaw)


def arm_run(seed=SEED, missed=False, perception=True):
    """One run of the schedule above (``missed``: only the grasp goal, exactly the perceived
    pose, and the cylinder moved away during the descent; ``perception`` False: no perception
    node, the driver's "perceived" pose is the truth); what the driver recorded, and the
    node's log."""
    spec, truth, placement = world_setup(seed, make_arm(rm.build_urdf()).placer)
    assert placement.ok, placement.reason
    spawn = placement.pose
    sent = {}

    def send(key, driver, what):
        if key in sent or what is None:
            return
        if isinstance(what, str):
            driver.command(what)
        else:
            driver.goal(what)
        sent[key] = what

    def schedule(stamp_ns, driver):
        est = driver.perceived(stamp_ns) if perception else truth
        if missed:
            if stamp_ns >= GRASP_NS and est is not None:
                send("grasp", driver, pose_msg(GRASP_NS, est))
            return
        requests = [(NO_POSE_NS, "no_pose", lambda: pose_msg(NO_POSE_NS, truth)),
                    (NAN_NS, "nan", lambda: pose_msg(NAN_NS, [float("nan"), 0.0, 0.7])),
                    (FRAME_NS, "frame", lambda: pose_msg(FRAME_NS, truth, frame="odom")),
                    (WORD_NS, "word", lambda: json.dumps({"command": "dance", "stamp": WORD_NS})),
                    (JSON_NS, "json", lambda: "grasp please")]
        if est is not None:
            away = np.array([est[0] - spawn.x, est[1] - spawn.y, 0.0])
            requests += [(FAR_NS, "far", lambda: pose_msg(FAR_NS, est + FAR * away / np.linalg.norm(away))),
                         (GRASP_NS, "grasp", lambda: pose_msg(GRASP_NS, est + (GOAL_OFFSET if perception else 0.0))),
                         (BUSY_NS, "busy", lambda: pose_msg(BUSY_NS, est))]
        for when, key, make in requests:
            if stamp_ns >= when and key not in sent:
                send(key, driver, make())

    edits = {"target_moves": [[MISS_MOVE_S, *target_move(spec)]]} if missed else None
    run = run_arm_graph(seed, spawn, MISS_DURATION_S if missed else DURATION_S, schedule, world_edits=edits,
                        with_perception=perception)
    return dict(spec=spec, truth=truth, placement=placement, sent=sent, **run)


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
    # one log line each; the node kept running (the grasp test) and stopped cleanly on SIGINT
    for code in ("no_pose", "goal_nan", "unknown_frame", "unknown_command", "bad_command"):
        assert r["log"].count(f"request refused ({code})") == 1, f"{code}\n{ctx}"
    assert r["arm_rc"] == 0 and "Traceback" not in r["log"], f"exit code {r['arm_rc']}\n{ctx}"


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


def test_grasp_from_a_pose_2cm_off_is_refined_and_succeeds(first_run):
    r = first_run
    st = r["statuses"]
    ctx = f"statuses {[s for s in st if s['goal_stamp'] == GRASP_NS][-6:]}\n--- arm_control log ---\n{r['log'][-5000:]}"
    done = _status_of(st, GRASP_NS, lambda s: s["state"] in ("succeeded", "failed"))
    assert done is not None and done["state"] == "succeeded", ctx
    assert done["refinements"] >= 1, ctx
    # the busy goal was refused and changed nothing
    busy = _refusal(st, BUSY_NS)
    assert busy is not None and busy["code"] == "busy", ctx
    assert all(s["goal_stamp"] == GRASP_NS for s in st if GRASP_NS < s["stamp"] <= done["stamp"]), ctx
    f = judge_grasp(r["spec"], r["placement"].pose, r, GRASP_NS)
    print(f"seed {SEED}: {f['grasp']}, {f['refinements']} refinement(s), goal to lift done {f['t_lift_s']:.2f} "
          f"sim-s, verified (after the {HOLD_S:.0f} s hold) {f['t_verified_s']:.2f} s; lift {f['lift_min'] * 100:.1f} "
          f"cm, slip {f['slip'] * 1000:.1f} mm, {f['centred'] * 1000:.1f} mm off the pads' midplane, pads "
          f"{f['opening'] * 1000:.1f} mm, peak effort ratio {f['effort_max']:.2f}")
    assert f["lift_min"] >= LIFT_MIN, f"cylinder only {f['lift_min']:.3f} m above its spawn height during the hold"
    assert f["slip"] < SLIP_MAX, f"slipped {f['slip'] * 1000:.1f} mm relative to the TCP"
    assert f["centred"] <= CENTRED, f"cylinder {f['centred'] * 1000:.1f} mm off the pads' midplane"
    assert abs(f["opening"] - HOLD_OPENING) <= 0.01, f"pads at {f['opening']:.4f} m"
    assert f["held"]
    assert f["effort_max"] < 1.0, f"a joint at its effort limit: {f['effort_max']}"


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


def test_same_world_same_trajectories():
    """Two runs of the schedule without perception (the goals from the truth): perception's
    estimates can reach a reader after perception's ack when DDS repairs an image sample
    (perception README), and with perception in the loop 2 of 8 pairs of runs at load 10-14
    differed by one estimate, in the goal or in the refinement's re-plan."""
    runs = [arm_run(perception=False) for _ in range(2)]
    a, b = _commands(runs[0]), _commands(runs[1])
    assert a[0], "no trajectories"
    assert len(a[0]) == len(b[0]), (len(a[0]), len(b[0]))
    diff = next((i for i, (u, v) in enumerate(zip(a[0], b[0])) if u != v), None)
    assert diff is None, f"trajectory {diff} differs: {a[0][diff]}\nvs {b[0][diff]}"
    assert a[1] == b[1], (a[1], b[1])
    done = [_status_of(r["statuses"], GRASP_NS, lambda s: s["state"] in ("succeeded", "failed")) for r in runs]
    assert done[0] is not None and done[0]["state"] == "succeeded", runs[0]["log"][-3000:]
    assert done[0] == done[1]
    print(f"same world twice (no perception): {len(a[0])} trajectories, {len(a[1])} gripper commands, identical")


@pytest.fixture(scope="module")
def missed_run():
    return arm_run(missed=True)


def test_missed_grasp_reopens_backs_off_and_fails(missed_run):
    r = missed_run
    st = [s for s in r["statuses"] if s["goal_stamp"] == GRASP_NS]
    ctx = f"statuses {[(s['stamp'] / 1e9, s['state']) for s in st]}\n--- arm_control log ---\n{r['log'][-5000:]}"
    moved_in = [s for s in st if s["stamp"] <= MISS_MOVE_S * 1e9]
    assert moved_in and moved_in[-1]["state"] == "descending", f"not descending when the cylinder moved\n{ctx}"
    done = next((s for s in st if s["state"] in ("succeeded", "failed")), None)
    assert done is not None and done["state"] == "failed" and done["code"] == "missed", ctx
    assert "missed grasp" in done["reason"] and "no touch" in done["reason"], done
    order = [s["state"] for s in st]
    assert order.index("closing") < order.index("retreating") < order.index("failed"), order
    closing = next(s for s in st if s["state"] == "closing")["stamp"]
    # the pads closed on nothing, then re-opened; the arm went back up to the pre-grasp
    grips = r["/gripper_controller/command"]
    assert [g.data for g in grips][-2:] == [0.03, 0.11], [g.data for g in grips]
    js = r["/joint_states"]
    lift_i = js[0].name.index(rm.TRAJECTORY_JOINTS[0])
    opening = pad_opening
    closed = min(opening(m) for m in js if closing <= ns_of(m.header.stamp) <= done["stamp"])
    assert closed <= 0.04, f"pads closed only to {closed:.4f} m"
    retreat = next(s for s in st if s["state"] == "retreating")["stamp"]
    # lift joint (median: measured with noise) while closing at the grasp pose, and at the end of
    # the run, settled where the retreat sent it: the pre-grasp, pregrasp_height above
    at_grasp = float(np.median([m.position[lift_i] for m in js if closing <= ns_of(m.header.stamp) <= retreat]))
    settled = [m for m in js if ns_of(m.header.stamp) >= (MISS_DURATION_S - 1.0) * 1e9]
    at_end = float(np.median([m.position[lift_i] for m in settled]))
    assert at_end - at_grasp >= PREGRASP_RISE, (at_grasp, at_end)
    assert opening(settled[-1]) >= 0.10, opening(settled[-1])
    gt = r["/ground_truth/target_pose"]
    z = [xyz(m)[2] for m in gt]
    assert max(z) - z[0] < 0.005, "the cylinder was lifted"
    print(f"missed grasp: descending at the move ({MISS_MOVE_S} s), closing at {closing / 1e9:.2f} s, pads "
          f"closed to {closed * 1000:.1f} mm, failed at {done['stamp'] / 1e9:.2f} s ({done['reason']}); lift "
          f"{at_grasp:.3f} -> {at_end:.3f} m, pads {opening(settled[-1]) * 1000:.1f} mm")
    # the FSM can retry: a new base goal for where the cylinder is now. The base stays where
    # it stands when that pose passes every check for the new estimate (grasp and tolerance
    # box): here it does, the cylinder moved 0.25 m along the edge, within the arm's reach
    first = r["/arm/base_goal"][0].pose.position
    later = [m for m in r["/arm/base_goal"] if ns_of(m.header.stamp) > done["stamp"]]
    assert later, f"no new base goal after the miss\n{ctx}"
    placed = [tuple(map(float, g)) for g in re.findall(
        r"base goal \(([-\d.]+), ([-\d.]+), [-\d.]+ deg\) for the target at \(([-\d.]+), ([-\d.]+), ", r["log"])]
    assert len(placed) >= 2, ctx
    target_moved = math.hypot(placed[-1][2] - placed[0][2], placed[-1][3] - placed[0][3])
    moved = math.hypot(later[-1].pose.position.x - first.x, later[-1].pose.position.y - first.y)
    print(f"base goal moved {moved:.3f} m after the miss, for the target {target_moved:.3f} m on "
          f"(cylinder moved {MISS_MOVE} m)")
    assert abs(target_moved - MISS_MOVE) <= BASE_GOAL_XY, target_moved  # placed for the cylinder where it is
    assert moved < 1e-3, moved  # from where the base stands: kept
