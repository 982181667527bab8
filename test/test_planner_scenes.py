"""The planner in worlds the generator would not draw (bridge parameter world_edits), real
nodes over DDS in lockstep: bridge + particle filter + planner.

- The map lies: a cube is moved, in the physics only, onto the route planned on the map.
  The live layer sees it: the robot reaches the goal within tolerance without touching it.
- Two cubes in a row across the direct route (the seed method's single bypass fails
  there, see bench_navigation) and a walled-in pocket: a goal in the pocket fails with
  no_path and nothing moves; a goal is preempted mid-drive by the approach pose, which is
  reached around both cubes; a later goal is canceled mid-drive and the base stops within
  0.5 s.
"""
import json
import math

import pytest
from navgrasp_common.core.pose import Pose2D, yaw_of_quaternion
from navgrasp_common.stamps import ns_of
from planner.core.costmap import Costmap
from planner.core.global_planner import plan_path
from planner_runs import XY_TOLERANCE, YAW_TOLERANCE, goal_msg, planner_run, timed_goals
from sim_bridge.core.world_edits import apply_edits, parse_world_edits
from navgrasp_common.core.world_gen import CUBE_SIZE, generate_world
from navgrasp_eval.nav_geometry import polygon_gap, rect_corners

SPAWN = Pose2D(0.0, 0.0, 0.0)
FOOTPRINT_HALF = 0.25  # m, base_link to the footprint's faces (wheels included)
UNTOUCHED = 0.01  # m a cube may move and count as not pushed (the 1 cm)

# -- the map lies (seed 3): obstacle0 is really at LIE_POSE, the map keeps it far away
LIE_SEED = 3
LIE_POSE = (-1.6, -0.48, 0.3)
LIE_EDITS = json.dumps({"unmapped_cubes": {"obstacle0": list(LIE_POSE)}})
LIE_GOAL_NS = 500_000_000
LIE_DURATION_S = 40.0

# -- two cubes in a row and a pocket (seed 7)
ROW_SEED = 7
POCKET = {"obstacle0": [-4.55, 3.9, 0.0], "obstacle3": [-3.9, 3.9, 0.0], "obstacle4": [-3.9, 4.55, 0.0]}
POCKET_GOAL = (-4.55, 4.55, 0.0)  # the footprint fits, the gaps between cubes and walls do not
FIRST_GOAL = (1.0, 2.5, 1.57)  # driven towards, then preempted
POCKET_GOAL_NS = 500_000_000
FIRST_GOAL_NS = 1_500_000_000
PREEMPT_NS = 6_000_000_000
RETURN_DELAY_NS = 1_000_000_000  # after the approach succeeded: a goal back to the spawn
CANCEL_AFTER_NS = 3_000_000_000  # after that goal: cancel, mid-drive
ROW_DURATION_S = 50.0
STOP_WITHIN_NS = 500_000_000
STOPPED = 0.02  # m/s, ground-truth speed that counts as stopped


def row_edits() -> str:
    a = generate_world(ROW_SEED).approach
    row = {"obstacle1": [0.35 * a.x, 0.35 * a.y, 0.0], "obstacle2": [0.62 * a.x, 0.62 * a.y, 0.4]}
    return json.dumps({"cubes": {**row, **POCKET}})


def cube_gap(run, pose) -> float:
    """Least distance (m) between the base footprint (ground truth) and a cube at ``pose``."""
    cube = rect_corners(*pose, CUBE_SIZE / 2, CUBE_SIZE / 2)
    gaps = []
    for m in run.truth[::5]:
        p, q = m.pose.pose.position, m.pose.pose.orientation
        if math.hypot(p.x - pose[0], p.y - pose[1]) < 1.2:
            fp = rect_corners(p.x, p.y, yaw_of_quaternion(q.x, q.y, q.z, q.w), FOOTPRINT_HALF, FOOTPRINT_HALF)
            gaps.append(polygon_gap(fp, cube))
    return min(gaps, default=math.inf)


def cubes_moved(run) -> float:
    """Largest displacement (m) of any cube between the first and last /viz/scene."""
    a, b = run.cube_positions(run.scenes[0]), run.cube_positions(run.scenes[-1])
    return max(math.hypot(b[i][0] - a[i][0], b[i][1] - a[i][1]) for i in a)


def speed(odom) -> float:
    return math.hypot(odom.twist.twist.linear.x, odom.twist.twist.linear.y)


def moving(odom) -> bool:
    """Driving or turning (ground truth)."""
    return speed(odom) > 0.1 or abs(odom.twist.twist.angular.z) > 0.2


# ---------------------------------------------------------------------- the map lies
def test_the_lie_is_on_the_route_planned_on_the_map():
    """Precondition of the system test below: planned on the map, the route crosses the
    cube's true place; planned on the truth, it goes around."""
    spec = generate_world(LIE_SEED)
    on_map = plan_path(Costmap(spec.semantic_map()), SPAWN, spec.approach)
    _, truth = apply_edits(spec, parse_world_edits(LIE_EDITS))
    on_truth = plan_path(Costmap(truth.semantic_map()), SPAWN, spec.approach)
    gap = lambda path: min(math.hypot(x - LIE_POSE[0], y - LIE_POSE[1]) for x, y, _ in path.poses)
    assert gap(on_map.path) < CUBE_SIZE / 2
    assert on_truth.failure is None and gap(on_truth.path) > CUBE_SIZE / 2 + FOOTPRINT_HALF


@pytest.fixture(scope="module")
def lie_run():
    goal = generate_world(LIE_SEED).approach
    run = planner_run(LIE_SEED, LIE_DURATION_S, timed_goals({LIE_GOAL_NS: goal_msg(LIE_GOAL_NS, goal.x, goal.y, goal.yaw)}),
                      world_edits=LIE_EDITS)
    return goal, run


def test_the_live_layer_sees_the_moved_cube_and_the_goal_is_reached(lie_run):
    goal, run = lie_run
    done = run.outcome(LIE_GOAL_NS)
    assert done is not None and done["state"] == "succeeded", run.context()
    err_xy, err_yaw = run.final_error(goal.x, goal.y, goal.yaw)
    gap, moved = cube_gap(run, LIE_POSE[:2] + (LIE_POSE[2],)), cubes_moved(run)
    print(f"map lies: reached in {(done['stamp'] - LIE_GOAL_NS) / 1e9:.2f} sim-s, replans {done['replans']}, "
          f"recoveries {done['recoveries']}; error {err_xy * 100:.2f} cm {math.degrees(err_yaw):.2f} deg; "
          f"least gap to the moved cube {gap * 100:.1f} cm; cubes moved {moved * 1000:.1f} mm")
    assert err_xy <= XY_TOLERANCE and err_yaw <= YAW_TOLERANCE, run.context()
    assert done["replans"] >= 1, "the route across the moved cube was never replanned"
    assert gap > 0.0 and moved < UNTOUCHED, f"gap {gap:.3f} m, moved {moved:.4f} m"


# ---------------------------------------------------------------------- row, pocket, preempt, cancel
def row_script(approach):
    """Pocket goal, first goal, preempting approach goal; once the approach succeeded, a
    goal back to the spawn and its cancel."""
    timed = timed_goals({POCKET_GOAL_NS: goal_msg(POCKET_GOAL_NS, *POCKET_GOAL),
                         FIRST_GOAL_NS: goal_msg(FIRST_GOAL_NS, *FIRST_GOAL),
                         PREEMPT_NS: goal_msg(PREEMPT_NS, approach.x, approach.y, approach.yaw)})
    later = {}

    def script(stamp_ns, run, send):
        timed(stamp_ns, run, send)
        done = run.outcome(PREEMPT_NS)
        if done is not None and done["state"] == "succeeded" and not later:
            later["goal"] = stamp_ns + RETURN_DELAY_NS
            later["cancel"] = later["goal"] + CANCEL_AFTER_NS
        if later.get("goal") is not None and stamp_ns >= later["goal"]:
            send("goal", goal_msg(later.pop("goal"), SPAWN.x, SPAWN.y, SPAWN.yaw))
        if "goal" not in later and later.get("cancel") is not None and stamp_ns >= later["cancel"]:
            later["cancel"] = None
            send("cancel", None)
    return script


@pytest.fixture(scope="module")
def row_run():
    approach = generate_world(ROW_SEED).approach
    return approach, planner_run(ROW_SEED, ROW_DURATION_S, row_script(approach), world_edits=row_edits())


def test_a_goal_in_a_walled_in_pocket_fails_without_motion(row_run):
    _, run = row_run
    pocket = run.outcome(POCKET_GOAL_NS)
    assert pocket is not None and pocket["state"] == "failed" and pocket["reason"] == "no_path", run.context()
    early = [c for c in run.cmds if ns_of(c.header.stamp) < FIRST_GOAL_NS + 20_000_000]
    assert early and all(c.twist.linear.x == 0.0 and c.twist.angular.z == 0.0 for c in early)
    start = run.truth[0].pose.pose.position
    end = run.truth_at(FIRST_GOAL_NS + 40_000_000).pose.pose.position
    assert math.hypot(end.x - start.x, end.y - start.y) < 0.002


def test_a_new_goal_preempts_and_the_approach_is_reached_around_both_cubes(row_run):
    approach, run = row_run
    first = [s for s in run.statuses if s["goal_stamp"] == FIRST_GOAL_NS]
    assert first and all(s["state"] == "active" for s in first), f"first goal: {first[-3:]}"
    assert moving(run.truth_at(PREEMPT_NS)), "the base was not moving when preempted"
    after = [s for s in run.statuses if s["stamp"] > PREEMPT_NS + 20_000_000]
    assert after and after[0]["goal_stamp"] == PREEMPT_NS and after[0]["state"] == "active", after[:2]
    paths = [p for p in run.paths if ns_of(p.header.stamp) >= PREEMPT_NS]
    end = paths[0].poses[-1].pose.position
    assert math.hypot(end.x - approach.x, end.y - approach.y) < 1e-6, "the first path after preemption"
    done = run.outcome(PREEMPT_NS)
    assert done is not None and done["state"] == "succeeded", run.context()
    ending = run.truth_at(done["stamp"]).pose.pose
    q = ending.orientation
    err = math.hypot(ending.position.x - approach.x, ending.position.y - approach.y)
    yaw_err = abs(math.remainder(yaw_of_quaternion(q.x, q.y, q.z, q.w) - approach.yaw, 2 * math.pi))
    edits = json.loads(row_edits())["cubes"]
    gaps = {n: cube_gap(run, tuple(edits[n])) for n in ("obstacle1", "obstacle2")}
    print(f"row: approach reached {(done['stamp'] - PREEMPT_NS) / 1e9:.2f} sim-s after preemption, "
          f"error {err * 100:.2f} cm {math.degrees(yaw_err):.2f} deg, gaps to the row "
          f"{', '.join(f'{g * 100:.1f} cm' for g in gaps.values())}, cubes moved {cubes_moved(run) * 1000:.1f} mm")
    assert err <= XY_TOLERANCE and yaw_err <= YAW_TOLERANCE
    assert all(g > 0.0 for g in gaps.values()) and cubes_moved(run) < UNTOUCHED


def test_cancel_stops_the_base_within_half_a_second(row_run):
    _, run = row_run
    assert "cancel" in run.sent, f"never canceled: the approach did not succeed in time\n{run.context()}"
    at = run.sent["cancel"]
    assert moving(run.truth_at(at)), "the base was not moving when canceled"
    canceled = [s for s in run.statuses if s["stamp"] >= at and s["state"] == "canceled"]
    assert canceled and canceled[0]["stamp"] - at <= 100_000_000, run.context()
    stop = run.truth_at(at + STOP_WITHIN_NS)
    assert speed(stop) < STOPPED and abs(stop.twist.twist.angular.z) < STOPPED / FOOTPRINT_HALF, \
        f"still moving {STOP_WITHIN_NS / 1e9} s after the cancel: {stop.twist.twist}"
    cmds = [c for c in run.cmds if ns_of(c.header.stamp) > canceled[0]["stamp"]]
    assert cmds and all(c.twist.linear.x == 0.0 and c.twist.angular.z == 0.0 for c in cmds)
