"""World map from the semantic map, and exact ray casting (localization.core.world_map)."""
import math

import numpy as np
import pytest

from localization.core.world_map import Box, WorldMap, expected_ranges

from generated_worlds import generated_map

ROOM = WorldMap(-5.0, 5.0, -5.0, 5.0)
FAR = 100.0  # m, a range_max nothing in the room exceeds
BEAMS_36 = np.arange(36) * (2 * math.pi / 36)
HALF_DIAG = 0.5 * math.sqrt(2.0)  # m, half-diagonal of a 1 m square


def cast(world, pose, angles, range_max=FAR, offset=(0.0, 0.0)):
    return expected_ranges(world, np.asarray(pose, float), np.asarray(angles, float),
                           range_max, offset)


# ------------------------------------------------------------------ walls
@pytest.mark.parametrize("pose, angle, distance", [
    ((1.0, 2.0, 0.0), 0.0, 4.0),
    ((1.0, 2.0, 0.0), math.pi / 2, 3.0),
    ((1.0, 2.0, 0.0), math.pi, 6.0),
    ((1.0, 2.0, 0.0), -math.pi / 2, 7.0),
    ((1.0, 2.0, math.pi / 2), 0.0, 3.0),
    ((1.0, 2.0, math.pi), math.pi / 2, 7.0),
    ((0.0, 0.0, 0.0), math.pi / 4, 5.0 * math.sqrt(2.0)),
    ((0.0, 0.0, math.pi / 4), 0.0, 5.0 * math.sqrt(2.0)),
    ((4.0, -3.0, 0.3), math.atan2(8.0, 1.0) - 0.3, math.hypot(1.0, 8.0)),  # ends at corner (5, 5)
])
def test_walls_by_hand(pose, angle, distance):
    assert cast(ROOM, pose, [angle])[0] == pytest.approx(distance, abs=1e-12)


def test_beam_past_range_max_reads_inf():
    r = cast(ROOM, (1.0, 2.0, 0.0), [0.0, math.pi], range_max=5.0)
    assert r[0] == pytest.approx(4.0) and r[1] == math.inf
    far_box = WorldMap(-10, 10, -10, 10, (Box(7.0, 0.0, 0.0, 0.5, 0.5),))
    assert cast(far_box, (0, 0, 0), [0.0], range_max=5.0)[0] == math.inf
    assert cast(far_box, (0, 0, 0), [0.0], range_max=8.0)[0] == pytest.approx(6.5)


def test_sensor_offset():
    # Sensor 0.2 m ahead and 0.1 m left of a base at (1, 2) facing +y: at (0.9, 2.2).
    r = cast(ROOM, (1.0, 2.0, math.pi / 2), [0.0, math.pi / 2, math.pi], offset=(0.2, 0.1))
    np.testing.assert_allclose(r, [5.0 - 2.2, 0.9 + 5.0, 2.2 + 5.0], atol=1e-12)


# ------------------------------------------------------------------ boxes
DIAMOND = WorldMap(-5, 5, -5, 5, (Box(3.0, 0.0, math.pi / 4, 0.5, 0.5),))


def test_rotated_box_vertex_and_face_hits():
    # The 45 deg square's left vertex is at x = 3 - sqrt(0.5).
    assert cast(DIAMOND, (0.0, 0.0, 0.0), [0.0])[0] == pytest.approx(3.0 - HALF_DIAG, abs=1e-12)
    # Its bottom vertex, seen from below.
    assert cast(DIAMOND, (3.0, -2.0, math.pi / 2), [0.0])[0] == pytest.approx(2.0 - HALF_DIAG)
    # A ray 0.2 m above the centre line meets the upper-left face (x - y = 3 - sqrt(0.5)).
    assert cast(DIAMOND, (0.0, 0.2, 0.0), [0.0])[0] == pytest.approx(3.0 - HALF_DIAG + 0.2)
    # Oblique: from (0, 0) at 5 deg onto the same face: t cos5 - t sin5 = 3 - sqrt(0.5).
    a = math.radians(5.0)
    t = (3.0 - HALF_DIAG) / (math.cos(a) - math.sin(a))
    assert t * math.sin(a) < HALF_DIAG  # the hit lies on the face, below the top vertex
    assert cast(DIAMOND, (0.0, 0.0, 0.0), [a])[0] == pytest.approx(t, abs=1e-12)
    # The same ray from a base facing 5 deg, beam 0.
    assert cast(DIAMOND, (0.0, 0.0, a), [0.0])[0] == pytest.approx(t, abs=1e-12)


def test_ray_that_grazes_past_a_box():
    world = WorldMap(-5, 5, -5, 5, (Box(3.0, 0.0, 0.0, 0.5, 0.5),))
    r = cast(world, (0.0, 0.5 + 1e-9, 0.0), [0.0])[0]
    assert r == pytest.approx(5.0)
    assert cast(world, (0.0, 0.5 - 1e-9, 0.0), [0.0])[0] == pytest.approx(2.5)
    # Aimed just past the corner (3.5, 0.5) and just inside it.
    corner = math.atan2(0.5, 2.5)  # through the near corner (2.5, 0.5)
    assert cast(world, (0.0, 0.0, 0.0), [corner + 1e-7])[0] > 4.0
    assert cast(world, (0.0, 0.0, 0.0), [corner - 1e-7])[0] == pytest.approx(
        2.5 / math.cos(corner), abs=1e-5)


def test_inside_a_box_or_outside_the_room_reads_zero_not_nan():
    world = WorldMap(-5, 5, -5, 5, (Box(3.0, 0.0, 0.3, 0.5, 0.5),))
    inside = cast(world, (3.1, 0.1, 1.0), BEAMS_36)
    assert np.all(inside == 0.0)
    outside = cast(world, (5.05, 0.0, 0.0), BEAMS_36)
    assert np.all(outside == 0.0)
    assert not np.isnan(cast(world, (3.5, 0.0, 0.0), BEAMS_36)).any()  # on a face


def test_shapes():
    poses = np.zeros((7, 3))
    assert expected_ranges(ROOM, poses, BEAMS_36, 5.0).shape == (7, 36)
    assert expected_ranges(ROOM, np.zeros(3), BEAMS_36, 5.0).shape == (36,)
    assert expected_ranges(ROOM, np.zeros((0, 3)), BEAMS_36, 5.0).shape == (0, 36)


def _random_clouds(world, rng):
    """Tracking clouds, wide clouds, heading spreads across +-pi, some inside boxes."""
    clouds = []
    for _ in range(8):
        centre = np.array([*rng.uniform(-4.5, 4.5, 2), rng.uniform(-math.pi, math.pi)])
        std = rng.choice([0.01, 0.03, 0.3, 2.0])
        ystd = rng.choice([0.005, 0.02, 0.5, 4.0])
        clouds.append(centre + rng.standard_normal((300, 3)) * [std, std, ystd])
    box = world.boxes[0]
    clouds.append(np.array([[box.cx, box.cy, 0.0], [box.cx + 0.05, box.cy, 3.0]]))
    clouds.append(np.array([[0.0, 0.0, math.pi - 1e-3], [0.01, 0.0, -math.pi + 1e-3]]))
    return clouds


def _random_boxes(rng, count):
    return WorldMap(-5, 5, -5, 5, tuple(
        Box(*rng.uniform(-4.5, 4.5, 2), rng.uniform(-math.pi, math.pi),
            *rng.uniform(0.02, 0.6, 2)) for _ in range(count)))


@pytest.mark.parametrize("source", ["seed0", "seed3", "random"])
def test_culling_never_changes_results(source):
    rng = np.random.default_rng(len(source) + ord(source[-1]))
    if source == "random":
        world = _random_boxes(rng, 15)
    else:
        world = WorldMap.from_semantic_map(generated_map(int(source[-1])))
    for offset in ((0.0, 0.0), (0.15, -0.05)):
        for poses in _random_clouds(world, rng):
            for range_max in (5.2, 1.5):
                fast = expected_ranges(world, poses, BEAMS_36, range_max, offset, cull=True)
                slow = expected_ranges(world, poses, BEAMS_36, range_max, offset, cull=False)
                np.testing.assert_array_equal(np.isinf(fast), np.isinf(slow))
                finite = np.isfinite(slow)
                np.testing.assert_allclose(fast[finite], slow[finite], rtol=0, atol=1e-9)


def test_cull_and_brute_force_see_the_boxes():
    """Guard against a brute force that misses boxes too: a cube must shorten a beam."""
    doc = generated_map(0)
    world = WorldMap.from_semantic_map(doc)
    cube = doc.obstacles[0].pose
    angle = math.atan2(cube.y, cube.x)
    r = expected_ranges(world, np.zeros(3), np.array([angle]), 20.0)[0]
    d = math.hypot(cube.x, cube.y)
    assert d - 0.2 * math.sqrt(2) - 1e-9 <= r <= d - 0.2 + 1e-9


# ------------------------------------------------------------------ semantic map
@pytest.mark.parametrize("seed", [0, 1, 7])
def test_from_real_semantic_map(seed):
    doc = generated_map(seed)
    world = WorldMap.from_semantic_map(doc)
    assert (world.x_min, world.x_max, world.y_min, world.y_max) == (-5.0, 5.0, -5.0, 5.0)
    cubes = [b for b in world.boxes if b.movable]
    legs = [b for b in world.boxes if not b.movable]
    assert len(world.boxes) == 9 and len(cubes) == 5 and len(legs) == 4
    for box, cube in zip(cubes, doc.obstacles):
        assert (box.cx, box.cy, box.yaw) == (cube.pose.x, cube.pose.y, cube.pose.yaw)
        assert box.half_x == box.half_y == pytest.approx(0.2)
    for box, (lx, ly) in zip(legs, doc.table.legs):
        assert (box.cx, box.cy) == pytest.approx((lx, ly))
        assert box.half_x == pytest.approx(0.03) and box.yaw == pytest.approx(doc.table.pose.yaw)
    assert world.walls_only().boxes == ()
    assert world.static_only().boxes == tuple(legs)


def test_scan_height_selects_what_the_plane_cuts():
    doc = generated_map(0)
    top = WorldMap.from_semantic_map(doc, scan_height=0.6)  # through the table top only
    assert [b.name for b in top.boxes] == ["table_top"]
    assert top.boxes[0].half_x == pytest.approx(0.75) and top.boxes[0].half_y == pytest.approx(0.4)
    legs = WorldMap.from_semantic_map(doc, scan_height=0.5)  # above the cubes, below the top
    assert len(legs.boxes) == 4 and not any(b.movable for b in legs.boxes)


def test_direct_construction_is_validated():
    with pytest.raises(ValueError, match="x_min"):
        WorldMap(1.0, 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="half"):
        Box(0.0, 0.0, 0.0, 0.0, 0.1)
    with pytest.raises(ValueError, match="cx"):
        Box(float("nan"), 0.0, 0.0, 0.1, 0.1)
