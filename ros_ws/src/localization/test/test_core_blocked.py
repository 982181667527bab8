"""A base held by an obstacle: free space (particles in walls or table legs die) and stall
detection (wheels turning, base standing still)."""
import math

import numpy as np
import pytest

from localization.core.beam_model import BeamModel
from localization.core.localizer import Localizer, LocalizerConfig
from localization.core.particle_filter import ParticleFilter
from localization.core.stall import StallConfig, StallDetector, held_vs_moved
from localization.core.world_map import Box, Footprint, WorldMap, expected_ranges, overlap_depths

MS = 1_000_000  # ns
BEAMS = np.arange(36) * (2 * math.pi / 36)
LEG = Box(1.0, 0.0, 0.0, 0.03, 0.03, "table_leg0")
CUBE = Box(-2.0, 2.0, 0.3, 0.2, 0.2, "obstacle0", movable=True)
WORLD = WorldMap(-5.0, 5.0, -5.0, 5.0, (LEG, CUBE))
FP = Footprint(front=0.25, back=0.25, half_width=0.275, margin=0.02)


# ---------------------------------------------------------------- free space
def test_overlap_depth_against_the_walls_uses_the_outline_not_the_centre():
    poses = np.array([[4.75, 0.0, 0.0],  # front face on the wall: touching, not in
                      [4.85, 0.0, 0.0],  # 10 cm in
                      [4.80, 0.0, math.pi / 2],  # sideways: the half width counts, 7.5 cm in
                      [0.0, 0.0, 0.0]])
    static, movable = overlap_depths(WorldMap(-5.0, 5.0, -5.0, 5.0), poses, FP)
    np.testing.assert_allclose(static, [0.0, 0.10, 0.075, 0.0], atol=1e-12)
    np.testing.assert_array_equal(movable, 0.0)
    corner = overlap_depths(WorldMap(-5.0, 5.0, -5.0, 5.0), np.array([[4.7, 0.0, math.pi / 4]]), FP)[0]
    assert corner[0] == pytest.approx(4.7 + (0.25 + 0.275) / math.sqrt(2) - 5.0)  # the far corner


def test_overlap_depth_against_a_box_is_the_least_separating_shift():
    static, _ = overlap_depths(WORLD, np.array([[0.70, 0.0, 0.0],  # front 0.95, leg face 0.97: clear
                                                [0.77, 0.0, 0.0],  # 5 cm past the leg's face
                                                [1.0, 0.26, 0.0]]), FP)  # leg inside the wheel line
    np.testing.assert_allclose(static, [0.0, 0.05, 0.275 + 0.03 - 0.26], atol=1e-12)


def _sampled_intersect(pose, box, fp):
    """Brute force: does any point of a fine grid over the outline lie in the box?"""
    u, v = np.meshgrid(np.linspace(-fp.back, fp.front, 60), np.linspace(-fp.half_width, fp.half_width, 60))
    c, s = math.cos(pose[2]), math.sin(pose[2])
    x, y = pose[0] + c * u - s * v, pose[1] + s * u + c * v
    bc, bs = math.cos(box.yaw), math.sin(box.yaw)
    lx, ly = bc * (x - box.cx) + bs * (y - box.cy), -bs * (x - box.cx) + bc * (y - box.cy)
    return bool(np.any((np.abs(lx) <= box.half_x) & (np.abs(ly) <= box.half_y)))


def test_overlap_with_yawed_boxes_agrees_with_brute_force():
    rng = np.random.default_rng(4)
    box = Box(0.0, 0.0, 0.5, 0.2, 0.2, "cube", movable=True)
    world = WorldMap(-5.0, 5.0, -5.0, 5.0, (box,))
    poses = np.column_stack([rng.uniform(-0.8, 0.8, 400), rng.uniform(-0.8, 0.8, 400),
                             rng.uniform(-math.pi, math.pi, 400)])
    _, depth = overlap_depths(world, poses, FP)
    checked = 0
    for pose, d in zip(poses, depth):
        if 0.0 < d < 0.01:
            continue  # grazing: the sampling grid cannot tell
        assert (d > 0.0) == _sampled_intersect(pose, box, FP), (pose, d)
        checked += 1
    assert checked > 300 and (depth > 0.01).sum() > 50 and (depth == 0.0).sum() > 50


def test_particles_in_a_wall_or_a_table_leg_die_and_in_a_cube_only_cost():
    poses = np.array([[4.80, 0.0, 0.0],  # 5 cm into the wall: dead
                      [4.76, 0.0, 0.0],  # 1 cm: within the margin, alive
                      [0.77, 0.0, 0.0],  # 5 cm into the leg: dead
                      [-2.0, 1.7, 0.0],  # in the mapped cube
                      [0.0, 0.0, 0.0]])
    lw = FP.log_weights(WORLD, poses)
    assert np.isneginf(lw[[0, 2]]).all()
    assert lw[1] == 0.0 and lw[3] == 0.0 and lw[4] == 0.0  # cubes cost nothing by default
    costly = Footprint(margin=0.02, movable_weight=0.5).log_weights(WORLD, poses)
    assert costly[3] == pytest.approx(math.log(0.5)) and costly[4] == 0.0
    assert np.all(Footprint(enabled=False).log_weights(WORLD, poses) == 0.0)


def test_when_every_particle_is_in_a_wall_the_least_deep_survive():
    poses = np.array([[4.90, 0.0, 0.0], [4.80, 0.0, 0.0], [5.2, 0.0, 0.0]])
    lw = FP.log_weights(WORLD, poses)
    assert np.isfinite(lw).all() and lw[1] > lw[0] > lw[2]


def test_the_filter_update_kills_particles_in_the_wall():
    pf = ParticleFilter(200, np.random.default_rng(1), resample_ess_ratio=0.0)  # weights stay visible
    pf.init_gaussian([4.7, 0.0, 0.0], np.diag([0.1 ** 2, 0.01 ** 2, 1e-6]))
    truth = np.array([4.75, 0.0, 0.0])  # pressed against the wall
    scan = expected_ranges(WORLD, truth, BEAMS, 5.0)
    pf.update(scan, BEAMS, WORLD, BeamModel(), log_free=FP.log_weights(WORLD, pf.particles))
    alive = pf.weights > 0
    front = pf.particles[:, 0] + FP.front
    assert np.all(front[alive] <= 5.0 + FP.margin + 1e-9)
    before = ParticleFilter(200, np.random.default_rng(1), resample_ess_ratio=0.0)
    before.init_gaussian([4.7, 0.0, 0.0], np.diag([0.1 ** 2, 0.01 ** 2, 1e-6]))
    before.update(scan, BEAMS, WORLD, BeamModel())  # without free space some in the wall live
    assert np.any((before.particles[:, 0] + FP.front > 5.0 + FP.margin) & (before.weights > 0))


# ---------------------------------------------------------------- stall detection
def test_the_stall_detector_compares_with_the_estimate_a_window_ago():
    cfg = StallConfig(window_s=0.25, min_travel=0.03, threshold=10.0, release=0.0, max_spread=0.1)
    det = StallDetector(cfg)
    model, held = BeamModel(), np.array([4.0, 0.5, 0.0])
    rng = np.random.default_rng(7)
    tight, wide = np.diag([1e-4, 1e-4, 1e-6]), np.diag([0.04, 0.04, 1e-6])

    def scan_at(pose):
        return expected_ranges(WORLD, pose, BEAMS, 5.0) + rng.normal(0.0, 0.02, BEAMS.size)

    states = []
    for k in range(20):  # wheels at 0.3 m/s, the base held: stalled once a window has passed
        t, odom = k * 50 * MS, np.array([0.3 * k * 0.05, 0.0, 0.0])
        states.append(det.check(t, odom, WORLD, model, scan_at(held), BEAMS))
        det.record(t, held, tight, odom)
    assert not any(states[:5]) and all(states[5:])  # no reference before 0.25 s
    assert det.llr > cfg.threshold
    # the wheels stop (1 cm since the reference 0.25 s ago): nothing to distrust
    assert not det.check(20 * 50 * MS, np.array([0.3 * 15 * 0.05 + 0.01, 0.0, 0.0]), WORLD, model,
                         scan_at(held), BEAMS)
    det.reset()
    states = []
    for k in range(20):  # the base drives as the wheels say: never stalled
        t, pose = k * 50 * MS, held + [0.3 * k * 0.05, 0.0, 0.0]
        odom = np.array([0.3 * k * 0.05, 0.0, 0.0])
        states.append(det.check(t, odom, WORLD, model, scan_at(pose), BEAMS))
        det.record(t, pose, tight, odom)
    assert not any(states) and det.llr < -cfg.threshold
    det.reset()
    for k in range(10):  # a wide cloud is no reference: no test
        odom = np.array([0.3 * k * 0.05, 0.0, 0.0])
        assert not det.check(k * 50 * MS, odom, WORLD, model, scan_at(held), BEAMS)
        det.record(k * 50 * MS, held, wide, odom)
    assert det.llr is None
    assert not StallDetector(StallConfig(enabled=False)).check(0, np.zeros(3), WORLD, model, None, BEAMS)


def test_held_vs_moved_tells_a_held_base_from_a_moving_one_by_the_static_map():
    pose = np.array([-2.0, 1.2, math.pi / 2])  # facing the mapped cube 0.8 m ahead
    delta = np.array([0.075, 0.0, 0.0])  # a window of 0.3 m/s wheel travel
    model = BeamModel()
    held_scan = expected_ranges(WORLD, pose, BEAMS, 5.0)
    moved_scan = expected_ranges(WORLD, pose + [0.0, 0.075, 0.0], BEAMS, 5.0)
    assert held_vs_moved(WORLD, model, pose, delta, held_scan, BEAMS) > 10.0
    assert held_vs_moved(WORLD, model, pose, delta, moved_scan, BEAMS) < -10.0
    # pushing the cube: it moves with the base, its beams read the same range; the static
    # map (here only walls, beyond 5 m ahead) says the base moved
    pushed = WorldMap(-5.0, 5.0, -5.0, 5.0, (LEG, Box(-2.0, 2.075, 0.3, 0.2, 0.2, "obstacle0", movable=True)))
    pushing = expected_ranges(pushed, pose + [0.0, 0.075, 0.0], BEAMS, 5.0)
    assert held_vs_moved(WORLD, model, pose, delta, pushing, BEAMS) < -10.0


def stalled_inputs(truth, v, seconds, rng, moving=False):
    """Bridge-rate inputs of a base whose wheels say ``v`` m/s straight on; the scans are
    cast from ``truth`` (held still) or from where the wheels say (``moving``), noise 2 cm."""
    out = []
    for i in range(int(seconds * 100) + 1):
        t = i * 10 * MS
        out.append(("gyro", t, 0.0))
        if i % 2 == 0:
            out.append(("wheels", t, (v, 0.0)))
        if i % 5 == 0:
            here = truth + [v * t / 1e9, 0.0, 0.0] if moving else truth
            scan = expected_ranges(WORLD, here, BEAMS, 5.0) + rng.normal(0.0, 0.02, BEAMS.size)
            out.append(("scan", t, (scan, BEAMS)))
    return out


def run(cfg, inputs):
    loc = Localizer(cfg, WORLD)
    for kind, t, data in inputs:
        getattr(loc, f"add_{kind}")(t, *(data if isinstance(data, tuple) else (data,)))
    return loc.process_until(None)


@pytest.mark.parametrize("truth", [np.array([4.75, 0.5, 0.0]),  # pressed against the wall
                                   np.array([0.72, 0.0, 0.0])])  # against a table leg
def test_a_base_pressed_against_a_wall_or_leg_stays_where_it_is(truth):
    inputs = stalled_inputs(truth, 0.3, 5.0, np.random.default_rng(2))
    cfg = LocalizerConfig(initial_pose=tuple(truth), initial_std=(0.01, 0.01, 0.005), icr_offset=0.0)
    out = run(cfg, inputs)
    err = [math.hypot(o.estimate.mean[0] - truth[0], o.estimate.mean[1] - truth[1]) for o in out]
    assert max(err) < 0.03, max(err)
    assert all(o.stalled for o in out[5:])  # the scans decide once a window (0.25 s) has passed
    # without both guards the wheels win: this is the failure the guards fix
    plain = LocalizerConfig(initial_pose=tuple(truth), initial_std=(0.01, 0.01, 0.005), icr_offset=0.0,
                            footprint=Footprint(enabled=False), stall=StallConfig(enabled=False))
    lost = run(plain, inputs)[-1].estimate.mean
    assert math.hypot(lost[0] - truth[0], lost[1] - truth[1]) > 0.3


def test_each_guard_alone_holds_a_base_pressed_against_a_wall():
    """Free space: the odometry would put every particle into the wall, so its travel is
    not applied. Stall detection: the scans say the base stands still."""
    truth = np.array([4.75, 0.5, 0.0])
    inputs = stalled_inputs(truth, 0.3, 5.0, np.random.default_rng(3))
    base = dict(initial_pose=tuple(truth), initial_std=(0.01, 0.01, 0.005), icr_offset=0.0)
    for cfg in (LocalizerConfig(**base, footprint=Footprint(enabled=False)),
                LocalizerConfig(**base, stall=StallConfig(enabled=False))):
        out = run(cfg, inputs)
        assert max(abs(o.estimate.mean[0] - truth[0]) for o in out[10:]) < 0.02
        assert max(o.estimate.mean[0] for o in out) + FP.front < 5.0 + 0.05
    loc = Localizer(LocalizerConfig(**base), WORLD)
    for kind, t, data in inputs:
        getattr(loc, f"add_{kind}")(t, *(data if isinstance(data, tuple) else (data,)))
    loc.process_until(None)
    alive = loc.pf.weights > 0
    assert np.all(loc.pf.particles[alive, 0] + FP.front <= 5.0 + FP.margin + 1e-9)


def test_held_in_the_open_only_the_stall_detection_helps():
    """Held by something the scan plane does not cut (the table top meets the upper body):
    no particle is in a wall or a leg, so free space cannot tell."""
    truth = np.array([3.0, 0.5, 0.0])
    inputs = stalled_inputs(truth, 0.3, 5.0, np.random.default_rng(6))
    base = dict(initial_pose=tuple(truth), initial_std=(0.01, 0.01, 0.005), icr_offset=0.0)
    held = run(LocalizerConfig(**base), inputs)
    assert max(math.hypot(*(o.estimate.mean[:2] - truth[:2])) for o in held[10:]) < 0.02
    free_only = run(LocalizerConfig(**base, stall=StallConfig(enabled=False)), inputs)[-1].estimate.mean
    assert free_only[0] - truth[0] > 0.3


def test_a_moving_base_is_not_taken_for_a_stalled_one():
    start = np.array([-2.0, -1.0, 0.0])
    inputs = stalled_inputs(start, 0.3, 5.0, np.random.default_rng(5), moving=True)
    out = run(LocalizerConfig(initial_pose=tuple(start), initial_std=(0.01, 0.01, 0.005), icr_offset=0.0),
              inputs)
    assert not any(o.stalled for o in out)
    assert out[-1].estimate.mean[0] == pytest.approx(start[0] + 1.5, abs=0.03)


# ---------------------------------------------------------------- a tilted base
def test_tilt_from_gravity_and_a_levelled_scan():
    from localization.core.tilt import level_scan, tilt_of
    g = 9.81
    pitch, roll = -0.175, 0.05  # nose up 10 degrees, a little to the right
    f = g * np.array([-math.sin(pitch), math.cos(pitch) * math.sin(roll), math.cos(pitch) * math.cos(roll)])
    assert tilt_of(f) == pytest.approx((pitch, roll), abs=1e-12)
    assert tilt_of([0.0, 0.0, g]) == (0.0, 0.0)
    # a wall 0.3 m ahead of base_link; the LiDAR 0.30 m up, pitched back: what it reads
    p, h = -0.175, 0.30
    sensor_x = h * math.sin(p)  # 5.2 cm behind base_link
    beam = np.array([math.cos(p), 0.0, -math.sin(p)])  # its forward beam, tilted up
    reading = (0.3 - sensor_x) / beam[0]
    r, a, off = level_scan(np.array([reading, np.inf]), np.array([0.0, math.pi / 2]), p, 0.0, (0.0, 0.0), h)
    assert off == pytest.approx((sensor_x, 0.0), abs=1e-12)
    assert off[0] + r[0] == pytest.approx(0.3, abs=1e-12) and a[0] == pytest.approx(0.0)
    assert np.isinf(r[1]) and a[1] == pytest.approx(math.pi / 2)


def tilted_inputs(truth, v, seconds, pitch_of_t, rng):
    """Inputs of a base whose wheels say ``v`` m/s while its accelerometer reads gravity at
    pitch ``pitch_of_t(t)`` (rad); the scans are cast from ``truth`` (and useless anyway)."""
    out = []
    for i in range(int(seconds * 100) + 1):
        t = i * 10 * MS
        p = pitch_of_t(t / 1e9)
        out.append(("gyro", t, 0.0))
        out.append(("accel", t, 9.81 * np.array([-math.sin(p), 0.0, math.cos(p)])))
        if i % 2 == 0:
            out.append(("wheels", t, (v, 0.0)))
        if i % 5 == 0:
            scan = expected_ranges(WORLD, truth, BEAMS, 5.0) + rng.normal(0.0, 0.02, BEAMS.size)
            out.append(("scan", t, (scan, BEAMS)))
    return out


def test_a_base_wedged_at_a_steep_tilt_ignores_its_wheels_and_one_still_tilting_uses_them():
    truth = np.array([3.0, 0.5, 0.0])
    base = dict(initial_pose=tuple(truth), initial_std=(0.01, 0.01, 0.005), icr_offset=0.0,
                stall=StallConfig(enabled=False))  # the tilt alone decides here
    wedged = run(LocalizerConfig(**base), tilted_inputs(truth, 0.3, 3.0, lambda t: -0.6, np.random.default_rng(8)))
    assert abs(wedged[-1].estimate.mean[0] - truth[0]) < 0.02 and all(o.stalled for o in wedged[6:])
    assert not any(o.updated for o in wedged[6:])  # 34 degrees: the scan plane cuts the floor
    climbing = run(LocalizerConfig(**base), tilted_inputs(truth, 0.3, 3.0, lambda t: -0.3 - 0.25 * t,
                                                          np.random.default_rng(8)))
    moved = climbing[-1].estimate.mean[0] - climbing[20].estimate.mean[0]  # over the last 2 s
    assert moved == pytest.approx(0.6, abs=0.03)  # the wheels carry it
    level = run(LocalizerConfig(**base, tilt_max=1.0), tilted_inputs(truth, 0.3, 3.0, lambda t: -0.6,
                                                                     np.random.default_rng(8)))
    assert all(o.updated for o in level)  # below tilt_max the scans are used
