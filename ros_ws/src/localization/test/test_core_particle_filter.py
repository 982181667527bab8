"""Resampling, estimates and end-to-end tracking (localization.core.particle_filter)."""
import math

import numpy as np
import pytest

from localization.core.beam_model import BeamModel
from localization.core.motion import MotionNoise, compose, twist_delta, wrap_angle
from localization.core.particle_filter import (Estimate, ParticleFilter, low_variance_resample,
                                               weighted_estimate)
from localization.core.world_map import Box, WorldMap, expected_ranges

from generated_worlds import generated_map

BEAMS = np.arange(36) * (2 * math.pi / 36)
RANGE_MAX = 5.0  # m
RANGE_MIN = 0.12  # m
LIDAR_NOISE = 0.02  # m


# ------------------------------------------------------------------ resampling
@pytest.mark.parametrize("seed", range(5))
def test_low_variance_copy_counts(seed):
    rng = np.random.default_rng(seed)
    n = 200
    w = rng.random(n) ** 4  # skewed
    w /= w.sum()
    counts = np.bincount(low_variance_resample(w, rng), minlength=n)
    assert counts.sum() == n
    assert np.all(counts >= np.floor(n * w) - 1e-9)
    assert np.all(counts <= np.ceil(n * w) + 1e-9)


def test_low_variance_keeps_the_distribution():
    rng = np.random.default_rng(21)
    n = 5000
    x = rng.uniform(-3.0, 3.0, n)
    w = np.exp(-0.5 * ((x - 1.0) / 0.5) ** 2)
    w /= w.sum()
    mean = float(w @ x)
    std = math.sqrt(float(w @ (x - mean) ** 2))
    idx = low_variance_resample(w, rng)
    assert abs(x[idx].mean() - mean) < 0.01
    assert abs(x[idx].std() - std) < 0.01
    assert 0.9 < mean < 1.1 and 0.45 < std < 0.55


def test_low_variance_is_deterministic_for_a_seed():
    w = np.random.default_rng(0).random(100)
    a = low_variance_resample(w, np.random.default_rng(5))
    b = low_variance_resample(w, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    assert np.all(np.diff(a) >= 0)  # systematic resampling returns sorted indices


def test_low_variance_edge_cases():
    one_hot = np.zeros(10)
    one_hot[3] = 2.0  # unnormalised
    assert np.all(low_variance_resample(one_hot, np.random.default_rng(0)) == 3)
    for bad in (np.zeros(4), np.array([1.0, -0.1]), np.array([1.0, np.nan]), np.array([])):
        with pytest.raises(ValueError):
            low_variance_resample(bad, np.random.default_rng(0))


# ------------------------------------------------------------------ estimate
def test_circular_mean_across_pi():
    p = np.array([[0.0, 0.0, math.pi - 0.1], [2.0, 0.0, -math.pi + 0.1]])
    e = weighted_estimate(p, np.array([0.5, 0.5]))
    assert abs(wrap_angle(e.mean[2] - math.pi)) < 1e-9
    assert -math.pi <= e.mean[2] < math.pi
    assert e.cov[2, 2] == pytest.approx(0.01)
    assert e.mean[0] == pytest.approx(1.0) and e.cov[0, 0] == pytest.approx(1.0)
    assert e.n_eff == pytest.approx(2.0)
    skew = weighted_estimate(p, np.array([0.75, 0.25]))
    assert wrap_angle(skew.mean[2] - math.pi) < 0.0  # pulled towards pi - 0.1


def test_covariance_of_a_known_gaussian_cloud():
    mean = np.array([1.0, -2.0, math.pi - 0.02])  # the yaw spread straddles +-pi
    cov = np.array([[0.04, 0.01, 0.002],
                    [0.01, 0.09, -0.003],
                    [0.002, -0.003, 0.0025]])
    pf = ParticleFilter(40000, np.random.default_rng(22))
    pf.init_gaussian(mean, cov)
    assert np.any(pf.particles[:, 2] < 0) and np.all(np.abs(pf.particles[:, 2]) <= math.pi)
    e = pf.estimate()
    assert isinstance(e, Estimate)
    np.testing.assert_allclose(e.mean[:2], mean[:2], atol=0.005)
    assert abs(wrap_angle(e.mean[2] - mean[2])) < 0.002
    np.testing.assert_allclose(e.cov, cov, atol=0.004)
    np.testing.assert_allclose(np.diag(e.cov), np.diag(cov), rtol=0.05)
    assert e.n_eff == pytest.approx(40000)


# ------------------------------------------------------------------ filter mechanics
def small_world():
    return WorldMap(-5, 5, -5, 5, (Box(1.5, 1.0, 0.3, 0.2, 0.2), Box(-1.0, 2.0, 0.0, 0.03, 0.03)))


def test_update_resamples_only_below_the_ess_ratio():
    world = small_world()
    truth = np.array([0.2, 0.1, 0.3])
    scan = expected_ranges(world, truth, BEAMS, RANGE_MAX)
    cov = np.diag([0.05, 0.05, 0.03]) ** 2
    never = ParticleFilter(300, np.random.default_rng(1), resample_ess_ratio=0.0)
    never.init_gaussian(truth, cov)
    assert never.update(scan, BEAMS, world, BeamModel()) is False
    assert never.n_eff < 300 and never.weights.sum() == pytest.approx(1.0)
    always = ParticleFilter(300, np.random.default_rng(1), resample_ess_ratio=1.0)
    always.init_gaussian(truth, cov)
    assert always.update(scan, BEAMS, world, BeamModel()) is True
    np.testing.assert_array_equal(always.weights, np.full(300, 1.0 / 300))
    # Resampling keeps the better particles: the cloud moves towards the truth.
    err_before = np.hypot(*(never.particles[:, :2] - truth[:2]).T).mean()
    err_after = np.hypot(*(always.particles[:, :2] - truth[:2]).T).mean()
    assert err_after < err_before


def test_same_seed_same_cloud():
    world = small_world()
    clouds = []
    for _ in range(2):
        pf = ParticleFilter(200, np.random.default_rng(9))
        pf.init_gaussian([0.0, 0.0, 0.0], np.diag([0.1, 0.1, 0.05]) ** 2)
        for _ in range(5):
            pf.predict([0.02, 0.0, 0.01], MotionNoise(), 0.05)
            pf.update(expected_ranges(world, np.zeros(3), BEAMS, RANGE_MAX), BEAMS, world,
                      BeamModel())
        clouds.append((pf.particles.copy(), pf.weights.copy()))
    np.testing.assert_array_equal(clouds[0][0], clouds[1][0])
    np.testing.assert_array_equal(clouds[0][1], clouds[1][1])


def test_particles_are_read_only_and_inputs_validated():
    pf = ParticleFilter(10, np.random.default_rng(0))
    with pytest.raises(ValueError):
        pf.particles[0, 0] = 1.0
    with pytest.raises(ValueError):
        ParticleFilter(0, np.random.default_rng(0))
    with pytest.raises(ValueError):
        ParticleFilter(10, np.random.default_rng(0), resample_ess_ratio=1.5)
    with pytest.raises(ValueError):
        pf.init_gaussian([0, 0, 0], -np.eye(3))
    with pytest.raises(ValueError):
        pf.set_particles(np.zeros((9, 3)))


def test_all_nan_scan_leaves_the_weights():
    world = small_world()
    pf = ParticleFilter(50, np.random.default_rng(0))
    pf.init_gaussian([0, 0, 0], np.eye(3) * 0.01)
    before = pf.particles.copy()
    assert pf.update(np.full(36, np.nan), BEAMS, world, BeamModel()) is False
    np.testing.assert_array_equal(pf.weights, np.full(50, 1 / 50))
    np.testing.assert_array_equal(pf.particles, before)


# ------------------------------------------------------------------ end to end
DT = 0.05  # s, one scan period (20 Hz)
V, OMEGA = 0.3, 0.15  # m/s, rad/s: an arc of radius 2 m
DURATION = 15.0  # s
ODOM_SCALE = 1.05  # wheel odometry over-reads speed by 5 %
ODOM_YAW_BIAS = 0.02  # rad/s
SLIDE = 0.1  # m per rad turned: the truth slides sideways, odometry does not see it
CLEARANCE = 0.45  # m, the arc keeps the robot's footprint off every box


def truth_path():
    poses = [np.zeros(3)]
    for k in range(int(round(DURATION / DT))):
        slide = SLIDE * OMEGA * DT * math.sin(0.1 * k)
        poses.append(compose(poses[-1], twist_delta(V, OMEGA, DT) + [0.0, slide, 0.0]))
    return np.array(poses)


def clear_world(path):
    """The first generated world whose boxes stay CLEARANCE away from the path."""
    for seed in range(40):
        world = WorldMap.from_semantic_map(generated_map(seed))
        if all(np.min(np.hypot(path[:, 0] - b.cx, path[:, 1] - b.cy)) > CLEARANCE + b.radius
               for b in world.boxes):
            return world
    raise AssertionError("no generated world leaves the test arc clear")


def track(world, truth_world, path, seed=0):
    rng = np.random.default_rng(seed)
    pf = ParticleFilter(500, np.random.default_rng(seed + 1))
    pf.init_gaussian(path[0], np.diag([0.03, 0.03, math.radians(1.0)]) ** 2)
    odom = path[0].copy()
    errors, yaw_errors = [], []
    odom_delta = twist_delta(V * ODOM_SCALE, OMEGA + ODOM_YAW_BIAS, DT)
    for truth in path[1:]:
        odom = compose(odom, odom_delta)
        pf.predict(odom_delta, MotionNoise(), DT)
        scan = expected_ranges(truth_world, truth, BEAMS, RANGE_MAX).copy()
        hit = np.isfinite(scan)
        scan[hit] = np.clip(scan[hit] + rng.normal(0.0, LIDAR_NOISE, hit.sum()),
                            RANGE_MIN, RANGE_MAX)
        pf.update(scan, BEAMS, world, BeamModel())
        est = pf.estimate()
        errors.append(math.hypot(*(est.mean[:2] - truth[:2])))
        yaw_errors.append(abs(wrap_angle(est.mean[2] - truth[2])))
    return np.array(errors), np.array(yaw_errors), math.hypot(*(odom[:2] - path[-1][:2]))


@pytest.fixture(scope="module")
def scenario():
    path = truth_path()
    return path, clear_world(path)


def test_filter_tracks_an_arc_while_odometry_drifts(scenario):
    path, world = scenario
    errors, yaw_errors, odom_error = track(world, world, path)
    assert odom_error > 0.4  # dead reckoning ends about half a metre off
    assert odom_error > 10 * errors[-1]
    assert math.sqrt(np.mean(errors ** 2)) < 0.04
    assert errors.max() < 0.08
    assert errors[-20:].max() < 0.05
    assert math.degrees(yaw_errors.max()) < 4.0


def test_filter_tracks_with_a_pushed_cube(scenario):
    path, world = scenario
    # The nearest cube to the path was pushed 0.4 m; the map still has it where it was.
    cubes = [b for b in world.boxes if b.movable]
    near = min(cubes, key=lambda b: np.min(np.hypot(path[:, 0] - b.cx, path[:, 1] - b.cy)))
    moved = tuple(Box(b.cx + 0.4, b.cy - 0.1, b.yaw, b.half_x, b.half_y, b.name, True)
                  if b is near else b for b in world.boxes)
    truth_world = WorldMap(world.x_min, world.x_max, world.y_min, world.y_max, moved)
    errors, yaw_errors, _ = track(world, truth_world, path, seed=3)
    assert math.sqrt(np.mean(errors ** 2)) < 0.05
    assert errors.max() < 0.10
    assert math.degrees(yaw_errors.max()) < 5.0


def test_tempering_keeps_the_effective_sample_size():
    from localization.core.particle_filter import _ess, tempering
    prior = np.log(np.full(500, 1.0 / 500))
    gentle = -0.5 * np.linspace(0.0, 1.0, 500)  # every particle about as likely
    assert tempering(prior, gentle, 50.0) == 1.0
    sharp = -0.5 * (np.arange(500) / 5.0) ** 2  # only the first few fit
    assert _ess(prior + sharp) < 50.0
    beta = tempering(prior, sharp, 50.0)
    assert 0.0 < beta < 1.0
    assert _ess(prior + beta * sharp) == pytest.approx(50.0, rel=0.02)
    assert tempering(prior, sharp, 0.0) == 1.0  # off


def test_regularised_resampling_spreads_copies_by_the_cloud_size():
    rng = np.random.default_rng(4)
    pf = ParticleFilter(1000, rng, regularization=0.2)
    pf.init_gaussian(np.zeros(3), np.diag([0.05 ** 2, 0.02 ** 2, 0.01 ** 2]))
    before = pf.estimate().cov
    pf.resample()
    after = pf.estimate().cov
    # resampling equal weights keeps the cloud; the jitter adds 0.2^2 of its covariance
    assert np.sqrt(np.diag(after)) == pytest.approx(np.sqrt(np.diag(before) * 1.04), rel=0.1)
    w = np.zeros(1000)
    w[7] = 1.0  # a collapsed cloud: all weight on one particle
    pf.set_particles(pf.particles, w)
    pf.resample()
    assert np.unique(pf.particles[:, 0]).size == 1  # nothing to spread: the spread was 0
