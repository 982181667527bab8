"""The live layer: scans mark what the map lacks, clear mapped cubes that moved, and never
clear walls or the table."""
import math

import numpy as np
from maps import box, room_map, scan
from navgrasp_common.core.pose import Pose2D

from planner.core.costmap import Costmap

RANGE_MAX = 5.0
CUBE_HALF = 0.2


def live_near(cm: Costmap, x: float, y: float) -> bool:
    """A live cell within one cell of (x, y) (a beam ending on a face marks the cell it
    ends in, on either side of the face)."""
    ix, iy = cm.world_to_cell(x, y)
    return bool(cm.live[ix - 1:ix + 2, iy - 1:iy + 2].any())


def sweep_poses():
    """A few poses near the origin, turned a little: beams sweep the area ahead."""
    return [Pose2D(0.0, y, math.radians(a)) for y in (-0.15, 0.0, 0.15) for a in range(0, 10, 2)]


def test_walls_and_mapped_cubes_explain_their_hits():
    cm = Costmap(room_map(obstacles=[box("c", 2.0, 0.0)]))
    for pose in sweep_poses():
        ranges, angles = scan(pose, [(2.0, 0.0, 0.0, CUBE_HALF, CUBE_HALF)])
        cm.update(pose, ranges, angles, RANGE_MAX)
    assert not cm.live.any()
    assert cm.movable[cm.world_to_cell(2.0, 0.0)]  # a cube that is there stays


def test_an_unmapped_box_is_marked_after_mark_hits_scans():
    cm = Costmap(room_map())  # the map lacks the box
    pose = Pose2D(0.0, 0.0, 0.0)
    ranges, angles = scan(pose, [(2.0, 0.0, 0.0, CUBE_HALF, CUBE_HALF)])
    first = cm.update(pose, ranges, angles, RANGE_MAX)
    assert first.marked == 0 and not cm.live.any()  # one scan is not evidence enough
    rev = cm.revision
    second = cm.update(pose, ranges, angles, RANGE_MAX)
    assert second.marked >= 1 and cm.revision > rev
    assert live_near(cm, 1.8, 0.0)
    assert cm.lethal()[cm.world_to_cell(1.6, 0.0)]  # the base centre may not come close now
    # once the box is gone, beams passing through unmark it
    empty, _ = scan(pose, [])
    for _ in range(cm.cfg.live.max_hits):
        cm.update(pose, empty, angles, RANGE_MAX)
    assert not cm.live.any()


def test_a_mapped_cube_that_moved_is_cleared_and_its_new_place_marked():
    cm = Costmap(room_map(obstacles=[box("c", 2.0, 0.0)]))
    old_cells = cm.movable.copy()
    moved = (2.0, 1.0, 0.0, CUBE_HALF, CUBE_HALF)  # pushed 1 m to the left
    cleared = 0
    for _ in range(2):
        for pose in sweep_poses():
            ranges, angles = scan(pose, [moved])
            cleared += cm.update(pose, ranges, angles, RANGE_MAX).cleared
    assert cleared > 0
    assert not cm.movable[cm.world_to_cell(2.0, 0.0)]  # the ray at 0 deg went through its centre
    assert (old_cells & ~cm.movable).sum() >= 0.9 * old_cells.sum()
    assert live_near(cm, 1.8, 1.8 * math.tan(math.radians(30)))  # the 30 deg beam ends on the new face
    for _ in range(2):  # seen from the far side too, the old place is free again
        for pose in sweep_poses():
            far_side = Pose2D(4.0 - pose.x, pose.y, math.pi + pose.yaw)
            ranges, angles = scan(far_side, [moved])
            cm.update(far_side, ranges, angles, RANGE_MAX)
    assert not (old_cells & cm.movable).any()
    assert cm.distance_at(2.0, 0.0) > 0.3


def test_beams_never_clear_walls_nor_the_table():
    table_pose = Pose2D(1.5, 0.0, 0.0)
    cm = Costmap(room_map(table_pose))
    static_before = cm.static.copy()
    static_distance = cm.static_distance.copy()
    # no return on every beam, traced far beyond the walls; the scan plane passes under
    # the table top (between its legs) from a pose right beside the table
    for pose in (Pose2D(0.0, 0.0, 0.0), Pose2D(0.6, 0.0, 0.1), Pose2D(-4.5, 4.5, 0.3)):
        angles = np.arange(360) * math.pi / 180.0 - math.pi
        cm.update(pose, np.full(360, np.inf), angles, 20.0)
    assert np.array_equal(cm.static, static_before)
    assert np.array_equal(cm.static_distance, static_distance)
    assert cm.lethal()[cm.world_to_cell(1.5, 0.0)] and cm.distance_at(-5.02, 0.0) == 0.0


def test_blocked_marks_are_sticky_until_cleared():
    cm = Costmap(room_map())
    pts = np.array([[1.01, 1.01], [1.02, 1.03], [np.nan, 0.0], [9.0, 9.0]])
    assert cm.mark_blocked(pts) == 1  # one cell; NaN and outside points ignored
    pose = Pose2D(0.0, 1.01, 0.0)
    angles = np.zeros(1)
    for _ in range(5):  # a beam straight through it
        cm.update(pose, np.array([np.inf]), angles, RANGE_MAX)
    assert cm.blocked[cm.world_to_cell(1.01, 1.01)] and cm.distance_at(1.01, 1.01) == 0.0
    cm.clear_blocked()
    assert not cm.blocked.any() and cm.distance_at(1.01, 1.01) > 0.5


def test_bad_scans_change_nothing():
    cm = Costmap(room_map())
    angles = np.linspace(-math.pi, math.pi, 36, endpoint=False)
    rev = cm.revision
    cm.update(Pose2D(float("nan"), 0.0, 0.0), np.ones(36), angles, RANGE_MAX)
    cm.update(Pose2D(0.0, 0.0, 0.0), np.full(36, np.nan), angles, RANGE_MAX)  # NaN: no reading
    cm.update(Pose2D(0.0, 0.0, 0.0), np.full(36, 0.05), angles, RANGE_MAX)  # the robot itself
    assert cm.revision == rev and not cm.live.any()


def test_explained_cells_match_the_truncated_distance_of_the_whole_map():
    """A beam end's check against the mapped obstacles, made in its cell's neighbourhood,
    agrees with the distance transform of the whole map (static layer and the movable
    cells still believed there) in every cell, including after cube cells were cleared."""
    from planner.core.costmap import truncated_distance
    cm = Costmap(room_map(obstacles=[box("c0", 1.5, 1.5, 0.4), box("c1", -2.0, 1.0, 1.1)]))
    rng = np.random.default_rng(3)
    cells = np.argwhere(cm.movable)
    cm.movable[tuple(cells[rng.choice(len(cells), len(cells) // 3, replace=False)].T)] = False  # beams cleared some
    lc = cm.cfg.live
    limit = lc.explain_distance + cm.resolution
    reference = np.minimum(cm.static_distance, truncated_distance(cm.movable, cm.resolution, limit)) \
        <= lc.explain_distance
    ix, iy = np.indices(cm.geometry.shape)
    assert np.array_equal(cm._explained(ix.ravel(), iy.ravel()).reshape(cm.geometry.shape), reference)
    cm.movable[:] = False  # every cube cleared: the static layer alone
    assert np.array_equal(cm._explained(ix.ravel(), iy.ravel()).reshape(cm.geometry.shape),
                          cm.static_distance <= lc.explain_distance)
