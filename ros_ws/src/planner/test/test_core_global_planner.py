"""The global planner: failure reasons, routes around cubes, smooth paths, the table
approach with a straight final leg."""
import math

import numpy as np
import pytest
from maps import CUBE, box, room_map
from navgrasp_common.core.pose import Pose2D, wrap_angle

from planner.core.approach import turn_clear
from planner.core.costmap import Costmap
from planner.core.footprint import footprint_clear, poses_clear_mask, wheels_clear_mask
from planner.core.global_planner import PlanFailure, SearchConfig, plan_path

ORIGIN = Pose2D(0.0, 0.0, 0.0)
PEN = [box("n", 2.5, 3.3, sx=1.8, sy=0.2), box("s", 2.5, 1.7, sx=1.8, sy=0.2),
       box("w", 1.7, 2.5, sx=0.2, sy=1.8), box("e", 3.3, 2.5, sx=0.2, sy=1.8)]  # a closed pen


def turns(poses: np.ndarray) -> np.ndarray:
    """Heading change (rad) between consecutive segments of a path."""
    d = np.diff(poses[:, :2], axis=0)
    keep = np.hypot(d[:, 0], d[:, 1]) > 1e-9
    heading = np.arctan2(d[keep, 1], d[keep, 0])
    return np.array([wrap_angle(b - a) for a, b in zip(heading[:-1], heading[1:])])


def assert_smooth_and_clear(cm: Costmap, path, max_turn_deg: float = 20.0) -> None:
    """Every pose clear; within each leg (the base turns on the spot only at stops) the
    heading changes by at most ``max_turn_deg`` between segments, without zig-zags. A
    stop's pose is where base_link is after its turn on the spot, the pose before it where
    it is before: the leg's last segment is that turn's, not driven."""
    poses = path.poses
    assert poses_clear_mask(cm, poses).all()
    first = 0
    for stop in path.stops:
        driven = stop + 1 if stop == len(poses) - 1 else stop
        t = turns(poses[first:driven])
        assert np.abs(t).max(initial=0.0) <= math.radians(max_turn_deg)
        assert no_zigzag(t)
        first = stop


def no_zigzag(t: np.ndarray, window: int = 4, angle: float = math.radians(3.0)) -> bool:
    """Noticeable turns (> ``angle``) never alternate left/right within ``window`` segments."""
    idx = np.nonzero(np.abs(t) > angle)[0]
    for a, b in zip(idx[:-1], idx[1:]):
        if b - a <= window and t[a] * t[b] < 0:
            return False
    return True


@pytest.mark.parametrize("goal, code", [
    (Pose2D(2.0, 0.0, 0.0), PlanFailure.GOAL_IN_OBSTACLE),  # in a cube
    (Pose2D(2.0, 0.42, 0.0), PlanFailure.GOAL_IN_OBSTACLE),  # the footprint overlaps the cube
    (Pose2D(2.5, 2.5, 0.0), PlanFailure.NO_PATH),  # a walled-in pocket
    (Pose2D(6.0, 0.0, 0.0), PlanFailure.OUTSIDE_MAP),
    (Pose2D(-3.0, 5.2, 1.0), PlanFailure.OUTSIDE_MAP),
    (Pose2D(4.9, 0.0, 0.0), PlanFailure.GOAL_IN_OBSTACLE),  # inside the room, in the wall
    (Pose2D(float("nan"), 0.0, 0.0), PlanFailure.INVALID_GOAL),
    (Pose2D(1.0, 1.0, float("inf")), PlanFailure.INVALID_GOAL),
])
def test_failures_carry_a_reason(goal, code):
    cm = Costmap(room_map(obstacles=[box("c", 2.0, 0.0)] + PEN))
    res = plan_path(cm, ORIGIN, goal)
    assert not res.ok and res.path is None
    assert res.failure is code and res.message
    assert isinstance(res.failure.value, str)


def test_a_start_walled_in_fails_fast():
    cm = Costmap(room_map(obstacles=PEN))
    res = plan_path(cm, Pose2D(2.5, 2.5, 0.0), Pose2D(-3.0, -3.0, 0.0))
    assert res.failure is PlanFailure.NO_PATH
    # the connectivity check stops the search, not an exhausted room (40804 cells)
    assert res.expansions <= SearchConfig().connectivity_check_after
    assert plan_path(cm, Pose2D(float("nan"), 0.0, 0.0), ORIGIN).failure is PlanFailure.INVALID_START


def test_two_cubes_in_a_row_are_both_avoided():
    cubes = [box("a", -1.0, 0.0), box("b", 1.0, 0.05)]
    cm = Costmap(room_map(obstacles=cubes))
    start, goal = Pose2D(-3.0, 0.0, 0.0), Pose2D(3.0, 0.0, 0.0)
    res = plan_path(cm, start, goal)
    assert res.ok, res.message
    p = res.path.poses
    assert np.allclose(p[0, :2], [start.x, start.y]) and np.allclose(p[-1], [goal.x, goal.y, goal.yaw])
    for c in cubes:  # goes around each: never within the footprint's reach of a cube
        d = np.hypot(p[:, 0] - c.pose.x, p[:, 1] - c.pose.y)
        assert d.min() > CUBE / 2 + 0.25
    assert_smooth_and_clear(cm, res.path)
    assert res.path.length < 1.25 * 6.0
    # and keeps clear of them by more than the lethal radius where there is room
    clearance = np.array([cm.distance_at(x, y) for x, y in p[:, :2]])
    assert clearance.min() >= cm.cfg.footprint.circumscribed_radius


@pytest.mark.parametrize("seed", range(8))
def test_paths_are_smooth_and_clear_in_cluttered_rooms(seed):
    rng = np.random.default_rng(100 + seed)
    cubes = []
    while len(cubes) < 7:
        x, y = rng.uniform(-4.2, 4.2, size=2)
        if math.hypot(x, y) > 1.0 and math.hypot(x - 3.5, y - 3.5) > 1.0 and all(
                math.hypot(x - c.pose.x, y - c.pose.y) > 0.9 for c in cubes):
            cubes.append(box(f"c{len(cubes)}", float(x), float(y), float(rng.uniform(-0.7, 0.7))))
    table_pose = Pose2D(-3.6, 3.8, 0.0)
    cm = Costmap(room_map(table_pose, cubes))
    goal = Pose2D(3.5, 3.5, float(rng.uniform(-math.pi, math.pi)))
    res = plan_path(cm, ORIGIN, goal)
    assert res.ok, res.message
    assert_smooth_and_clear(cm, res.path)


def approach_world():
    """A table with its long side along x, centre (0, 2.5); its near edge at y = 2.1."""
    return Costmap(room_map(Pose2D(0.0, 2.5, 0.0), [box("c", 2.2, 0.6)]))


@pytest.mark.parametrize("start", [ORIGIN, Pose2D(0.0, 4.4, math.pi), Pose2D(3.5, 1.5, 2.0)])
def test_the_table_approach_ends_with_a_straight_checked_leg(start):
    cm = approach_world()
    goal = Pose2D(0.3, 2.1 - 0.33, math.pi / 2)  # base front 8 cm from the edge, facing the table
    fp = cm.cfg.footprint
    # the circle footprint would collide here: only the oriented rectangle fits
    assert cm.distance_at(goal.x, goal.y) < fp.circumscribed_radius
    assert footprint_clear(cm, goal, 0.01)
    res = plan_path(cm, start, goal)
    assert res.ok, res.message
    path = res.path
    k = path.approach_from
    assert k is not None and k < len(path) - 1
    leg = path.poses[k:]
    assert np.allclose(leg[:, 2], goal.yaw)  # the final leg heads along the goal heading ...
    lateral = -math.sin(goal.yaw) * (leg[:, 0] - goal.x) + math.cos(goal.yaw) * (leg[:, 1] - goal.y)
    assert np.abs(lateral).max() < 1e-9  # ... on a straight line through the goal
    assert math.hypot(*(leg[0, :2] - leg[-1, :2])) >= SearchConfig().approach.align_distance - 1e-9
    assert turn_clear(cm, Pose2D(*leg[0]), SearchConfig().approach.icr_offset, 0.0)  # room to turn there
    assert all(footprint_clear(cm, Pose2D(*p), 0.01) for p in leg)
    assert poses_clear_mask(cm, path.poses).all()
    assert path.stops[-1] == len(path) - 1


def test_a_goal_whose_footprint_hits_the_table_is_refused():
    cm = approach_world()
    res = plan_path(cm, ORIGIN, Pose2D(0.3, 2.1 - 0.255, math.pi / 2))  # the base's front 5 mm off
    assert res.failure is PlanFailure.GOAL_IN_OBSTACLE


def test_a_start_in_the_lethal_zone_escapes():
    cm = Costmap(room_map(obstacles=[box("c", 1.0, 0.0)]))
    start = Pose2D(1.0 - 0.2 - 0.26, 0.0, 0.0)  # 26 cm from the cube's face
    assert cm.lethal()[cm.world_to_cell(start.x, start.y)]
    res = plan_path(cm, start, Pose2D(-2.0, 0.0, math.pi))
    assert res.ok, res.message
    assert np.allclose(res.path.poses[0, :2], [start.x, start.y])


def test_a_start_on_the_final_leg_drives_it_straight():
    cm = Costmap(room_map())
    res = plan_path(cm, Pose2D(0.0, 0.005, 0.02), Pose2D(0.4, 0.0, 0.0))
    assert res.ok and res.path.approach_from == 0 and res.path.stops == (len(res.path) - 1,)
    assert res.path.length == pytest.approx(0.4, abs=0.01)


def test_paths_keep_the_wheels_clear_where_only_the_rectangle_fits():
    """A 0.66 m gap: the rectangle (0.5 m wide) passes it 8 cm clear each side, the wheel
    discs (0.325 m out from base_link) only 0.5 cm. The path goes round the walls instead."""
    half_gap, sy = 0.33, 2.0
    walls = [box("upper", 0.0, half_gap + sy / 2, sy=sy), box("lower", 0.0, -half_gap - sy / 2, sy=sy)]
    cm = Costmap(room_map(obstacles=walls))
    margin = SearchConfig().footprint_margin
    through = np.column_stack([np.linspace(-2.0, 2.0, 81), np.zeros(81), np.zeros(81)])
    assert poses_clear_mask(cm, through, margin).all()  # the rectangle fits through the gap
    assert not wheels_clear_mask(cm, through, margin).all()  # the wheels do not
    res = plan_path(cm, Pose2D(-2.0, 0.0, 0.0), Pose2D(2.0, 0.0, 0.0))
    assert res.ok
    poses = res.path.poses
    assert wheels_clear_mask(cm, poses, margin).all() and poses_clear_mask(cm, poses, margin).all()
    assert np.abs(poses[:, 1]).max() > half_gap + sy  # round the end of a wall, not through the gap


@pytest.mark.parametrize("cube_y, fits", [(0.5, False), (0.6, True)])
def test_the_final_leg_keeps_the_wheels_off_a_cube_beside_it(cube_y, fits):
    """A cube beside the straight leg into the goal: at y = 0.5 its near face (0.3 m out)
    is 5 cm beyond the rectangle but inside the wheel discs' reach (0.325 m): that leg
    would run a wheel into it, so there is no path; at y = 0.6 the wheels pass 7.5 cm clear."""
    cube = box("cube", 1.6, cube_y)
    cm = Costmap(room_map(obstacles=[cube]))
    leg = np.column_stack([np.linspace(1.0, 2.0, 21), np.zeros(21), np.zeros(21)])
    assert poses_clear_mask(cm, leg, SearchConfig().footprint_margin).all()  # the rectangle fits either way
    res = plan_path(cm, Pose2D(-2.0, -2.0, 0.0), Pose2D(2.0, 0.0, 0.0))
    if fits:
        assert res.ok
        k = res.path.approach_from
        assert wheels_clear_mask(cm, res.path.poses[k:], 0.0, under_top=True).all()
    else:
        assert res.failure is PlanFailure.NO_PATH, res


def test_free_space_goals_end_with_an_aligned_leg():
    cm = Costmap(room_map())
    goal = Pose2D(2.0, -1.0, 2.5)
    res = plan_path(cm, ORIGIN, goal)
    assert res.ok
    k = res.path.approach_from
    assert k is not None
    align = SearchConfig().approach.align_distance
    assert math.hypot(*(res.path.poses[k, :2] - [goal.x, goal.y])) == pytest.approx(align, abs=1e-9)
    assert len(res.path.stops) == 2  # the join onto the leg is sharp: stop and turn there


def test_nearly_at_a_goal_by_a_wall_facing_its_way_drives_straight_at_it():
    """2 cm from a goal whose back is 22 cm from a wall and front 8 cm from the table,
    heading 2 deg off: the path is the short leg itself, not a detour by a staging point
    behind the goal (turning there sweeps the wall and the table)."""
    cm = Costmap(room_map(table_pose=Pose2D(0.0, -3.8, 0.0)))
    goal = Pose2D(0.0, -4.53, math.pi / 2)  # front 8 cm from the table's edge at y = -4.2
    assert not turn_clear(cm, goal, 0.117, 0.03)
    res = plan_path(cm, Pose2D(0.012, -4.545, math.pi / 2 + math.radians(2.0)), goal)
    assert res.ok and res.path.length < 0.03 and len(res.path.stops) == 1
    assert np.allclose(res.path.poses[:, 2], goal.yaw)


@pytest.mark.parametrize("yaw", [0.0, 0.5, 1.2, 2.0])
def test_a_start_beside_the_table_after_a_grasp_plans_its_way_out(yaw):
    """The base where a grasp leaves it, its front 8 cm from a table edge, facing the
    table: a goal across the room is planned (the way out beside the table is exempt from
    the footprint check, as from the lethal zone), not refused as no_path."""
    table_pose = Pose2D(0.0, 0.0, yaw)
    cm = Costmap(room_map(table_pose=table_pose))
    start = table_pose.compose(Pose2D(0.0, -(0.4 + 0.08 + 0.25), math.pi / 2))
    res = plan_path(cm, start, Pose2D(-3.0, -3.0, 0.0))
    assert res.ok, res.message


def test_a_start_wedged_between_the_table_and_a_wall_plans_its_way_out():
    """The base in the 0.85 m corridor between a table and the wall, its footprint over
    the table's margin, turned across the corridor (where a failed approach left it in
    world 111): the route along the corridor to a base pose beside the table is planned;
    the poses until the footprint first fits are its way out."""
    table_pose = Pose2D(-3.56, -3.73, 0.24)
    cm = Costmap(room_map(table_pose=table_pose))
    start = Pose2D(-3.59, -4.40, 0.0)
    assert not footprint_clear(cm, start, 0.03)
    goal = Pose2D(-3.22, -4.62, math.radians(103.7))
    res = plan_path(cm, start, goal)
    assert res.ok, res.message
    fits = poses_clear_mask(cm, res.path.poses, 0.03)
    first = int(np.argmax(fits))
    assert first > 0 and fits[first:].all()  # exempt only before the footprint first fits
