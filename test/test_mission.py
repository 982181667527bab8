"""The mission end to end, as a user runs it: scripts/run_mission.sh starts every node with
ros2 run in lockstep, records a bag, and the referee judges from ground truth.

- Seed 3 (the README's): a referee-confirmed success, found although the table is behind
  the robot at the start (SEARCH turns to it), grasped, lifted, held, put back.
- The same seed with a 15 s budget and two CPU hogs beside it: the same states at the
  same sim times up to the budget (search, navigate, approach, grasp), then FAILURE
  mission_timeout; /cmd_vel, /arm_controller/joint_trajectory and /ground_truth/odom
  byte-identical to the full run's up to then.
- A missed grasp: the cylinder is nudged away (bridge world_edits) as the pads close in;
  the fingers close on nothing, the FSM recovers through APPROACH and the second grasp
  succeeds.
- A map that lies: a cube stands (physics only) where seed 3's route passes; the LiDAR's
  live layer sees it, the robot drives around it without touching it and still succeeds.
- A crash (issue 16): the planner is killed (SIGKILL) in the middle of NAVIGATE; the
  supervisor restarts it, the bridge pauses for it, the FSM sends its goal again to the new
  planner and the mission still ends in a referee-confirmed success. (Every autonomy node
  on two seeds: scripts/bench.sh crash.)
"""
import glob
import json
import math
import os
import shutil
import struct
import subprocess
import sys

import pytest
from nav_msgs.msg import Odometry
from navgrasp_bag.core.bagfile import read_messages
from navgrasp_common.launch import ros_env
from rclpy.serialization import deserialize_message
from navgrasp_common.core.world_gen import generate_world
from planner.core.follower import FollowerConfig

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SEED = 3
SHORT_BUDGET_S = 20.0  # s: seed 3 grasps from 18.2 s
NUDGE = '{"target_nudges": [[0.07, 0.0, 0.15]]}'  # 15 cm along the table as the pads close in
CUBE_XY = (-1.25, -0.55)  # on seed 3's route to the table; the map keeps the pink cube at (4.6, 2.1)
CUBE_IN_ROUTE = '{"unmapped_cubes": {"obstacle1": [%.2f, %.2f, 0.0]}}' % CUBE_XY
PLANNER_KILL_S = 8.0  # sim s: seed 3 drives to the table (NAVIGATE 2.8-13.3 s)
COMPARED = ("/cmd_vel", "/arm_controller/joint_trajectory", "/ground_truth/odom")  # issue 12's streams


def mission(*args, timeout=1500):
    """Run the mission; (exit code, stdout, run directory, referee verdict, FSM history)."""
    env = {**ros_env(), "ROS_DOMAIN_ID": str(40 + os.getpid() % 50)}
    proc = subprocess.run([os.path.join(ROOT, "scripts", "run_mission.sh"), "--seed", str(SEED), *args],
                          env=env, capture_output=True, text=True, timeout=timeout)
    line = next((x for x in proc.stdout.splitlines() if "output in " in x), None)
    assert line, proc.stdout[-3000:] + proc.stderr[-3000:]
    run_dir = os.path.join(ROOT, line.split("output in ", 1)[1].strip())
    verdict = json.load(open(os.path.join(run_dir, "summary.json")))["referee"]
    history = json.load(open(os.path.join(run_dir, "fsm_history.json")))
    return proc.returncode, proc.stdout, run_dir, verdict, history


def closest_approach(run_dir, xy):
    """Least distance (m) of the true base_link track (/ground_truth/odom) to ``xy``."""
    best = math.inf
    for m in read_messages(run_dir, ["/ground_truth/odom"]):
        p = deserialize_message(m.data, Odometry).pose.pose.position
        best = min(best, math.hypot(p.x - xy[0], p.y - xy[1]))
    return best


def states(history, until_s=math.inf):
    return [(s, t) for s, t, _ in history["history"] if t <= until_s]


@pytest.fixture(scope="module")
def full_run():
    run = mission()
    yield run
    shutil.rmtree(run[2], ignore_errors=True)  # ~350 MB of bag


def test_seed_3_is_a_referee_confirmed_success(full_run):
    code, out, run_dir, verdict, history = full_run
    ctx = out[-3000:]
    assert code == 0, ctx
    assert "[mission] outcome: referee SUCCESS" in out, ctx
    assert verdict["success"] and verdict["grasp"] and verdict["placed"], verdict
    assert verdict["lift_m"] >= 0.05 and verdict["slip_m"] < 0.01 and verdict["max_effort_ratio"] < 1.0
    assert not verdict["table_contact"] and not verdict["wall_contact"]
    assert max(verdict["cubes_pushed_m"].values()) < 0.01, verdict["cubes_pushed_m"]
    assert history["state"] == "success" and history["final"]
    assert [s for s, _ in states(history)] == ["idle", "search", "navigate", "approach", "grasp", "lift",
                                               "place", "success"]
    # the FSM's progress lines were printed as they happened
    assert "[fsm] " in out and "search -> navigate" in out
    assert glob.glob(os.path.join(run_dir, "*_0.mcap")) and os.path.exists(os.path.join(run_dir, "metadata.yaml"))
    facts = json.load(open(os.path.join(run_dir, "fsm_knowledge.json")))
    assert ["target", "red"] in facts["color"] and any(p[0] == "target" for p in facts["position"])
    # the end is clean: no node logged a fatal error (before: a callback's publish after
    # Ctrl-C shut the context down, "publisher's context is invalid", in half the runs)
    for log in glob.glob(os.path.join(run_dir, "*.log")):
        text = open(log).read()
        assert "FATAL" not in text, f"{os.path.basename(log)}: {text[-2000:]}"


def test_the_target_was_behind_the_robot_and_search_found_it(full_run):
    _, _, _, _, history = full_run
    world = generate_world(SEED)
    tx, ty = world.target_xy
    bearing = math.degrees(abs(math.atan2(ty, tx)))  # from the spawn pose (origin, yaw 0)
    assert bearing > 90.0, f"the target is only {bearing:.0f} degrees off the spawn heading"
    found = next(t for s, t, why in history["history"] if s == "navigate")
    assert found < 10.0  # SEARCH's first viewpoint: turn to the table where it stands


def stamped_streams(run_dir, until_ns):
    """topic -> the CDR bytes of its messages stamped before ``until_ns``, in the order
    recorded (one publisher each: the order it published them)."""
    out = {t: [] for t in COMPARED}
    for m in read_messages(run_dir, list(COMPARED)):
        data = bytes(m.data)
        sec, nanosec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)  # the header's stamp
        if sec * 1_000_000_000 + nanosec < until_ns:
            out[m.topic].append(data)
    return out


def test_same_seed_same_states_at_the_same_sim_times(full_run):
    """Also under load: the short run has two CPU hogs beside it, and its commands, arm
    trajectories and true base track are byte-identical to the full run's up to the budget."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        code, out, run_dir, verdict, history = mission("--budget", str(SHORT_BUDGET_S))
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    try:
        assert code != 0 and not verdict["success"], out[-2000:]
        assert history["state"] == "failure" and history["reason"].startswith("mission_timeout"), history
        want = states(full_run[4], SHORT_BUDGET_S)
        got = states(history, SHORT_BUDGET_S)
        assert len(want) >= 5 and got == want, f"{got} vs {want}"
        until = int((SHORT_BUDGET_S - 0.1) * 1e9)  # the budget's end stops the short run's base
        loaded, quiet = stamped_streams(run_dir, until), stamped_streams(full_run[2], until)
        commands = (SHORT_BUDGET_S - 0.1) / FollowerConfig().control_period  # one per control period
        assert len(quiet["/cmd_vel"]) >= 0.9 * commands and len(quiet["/arm_controller/joint_trajectory"]) >= 1, \
            {t: len(v) for t, v in quiet.items()}
        for topic in COMPARED:
            assert loaded[topic] == quiet[topic], (topic, len(loaded[topic]), len(quiet[topic]))
    finally:
        shutil.rmtree(run_dir, ignore_errors=True)


def test_a_missed_grasp_recovers_through_approach():
    code, out, run_dir, verdict, history = mission("--world-edits", NUDGE)
    try:
        ctx = out[-3000:]
        failures = [(t, why) for s, t, why in history["history"] if s == "failure"]
        assert failures and failures[0][1].startswith("grasp_missed"), f"{history['history']}\n{ctx}"
        after = [s for s, t, _ in history["history"] if t > failures[0][0]]
        assert after and after[0] == "approach", history["history"]
        assert code == 0 and verdict["success"] and history["state"] == "success", ctx
    finally:
        shutil.rmtree(run_dir, ignore_errors=True)


def test_a_cube_moved_into_the_route_after_the_map_was_written_is_driven_around(full_run):
    assert closest_approach(full_run[2], CUBE_XY) < 0.2  # the route the map alone gives crosses it
    code, out, run_dir, verdict, history = mission("--world-edits", CUBE_IN_ROUTE)
    try:
        ctx = out[-3000:]
        assert code == 0 and verdict["success"] and history["state"] == "success", ctx
        assert "pink" not in verdict["cube_contacts"], verdict
        assert verdict["cubes_pushed_m"]["pink"] < 0.01, verdict["cubes_pushed_m"]
        # base_link kept the cube's half side plus the base's half width away
        assert closest_approach(run_dir, CUBE_XY) > 0.45
    finally:
        shutil.rmtree(run_dir, ignore_errors=True)


def test_a_planner_killed_mid_navigation_is_restarted_and_the_mission_succeeds():
    code, out, run_dir, verdict, history = mission("--kill", f"planner@{PLANNER_KILL_S:g}")
    try:
        ctx = out[-3000:]
        assert "[supervise] planner: kill -9" in out and "planner: exited with signal 9 (SIGKILL); restart 1 of 3" in out, ctx
        bridge_log = open(os.path.join(run_dir, "sim_bridge.log")).read()
        assert "participant 'planner'" in bridge_log and "lockstep resumed at" in bridge_log, bridge_log[-3000:]
        assert "FATAL" not in bridge_log
        fsm_log = open(os.path.join(run_dir, "fsm.log")).read()
        assert "the planner reports idle, not about our goal (restarted?): goal sent again" in fsm_log, fsm_log[-3000:]
        killed_in = [s for s, t, _ in history["history"] if t <= PLANNER_KILL_S][-1]
        assert killed_in == "navigate", history["history"]
        assert code == 0 and verdict["success"] and history["state"] == "success", ctx
        assert not verdict["table_contact"] and not verdict["wall_contact"], verdict
    finally:
        shutil.rmtree(run_dir, ignore_errors=True)
