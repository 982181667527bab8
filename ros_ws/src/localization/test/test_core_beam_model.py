"""LiDAR beam model (localization.core.beam_model)."""
import math

import numpy as np
import pytest

from localization.core.beam_model import BeamModel, erfc
from localization.core.world_map import WorldMap, expected_ranges

from generated_worlds import generated_map

BEAMS = np.arange(36) * (2 * math.pi / 36)
RANGE_MAX = 5.0  # m
RANGE_MIN = 0.12  # m, the simulated LiDAR's minimum range
NOISE = 0.02  # m, the simulated LiDAR's range noise
TRUE_POSE = np.array([0.8, -0.6, 0.4])


def simulated_scan(world, pose, rng):
    """What the sim's LiDAR reads: the true range + N(0, 0.02) clipped to [0.12, 5], or inf."""
    z = expected_ranges(world, pose, BEAMS, RANGE_MAX).copy()
    hit = np.isfinite(z)
    z[hit] = np.clip(z[hit] + rng.normal(0.0, NOISE, hit.sum()), RANGE_MIN, RANGE_MAX)
    return z


def candidates():
    """The true pose first, then poses 5 cm / 2 deg off it."""
    off = [(0, 0, 0), (0.05, 0, 0), (-0.05, 0, 0), (0, 0.05, 0), (0, -0.05, 0),
           (0, 0, math.radians(2)), (0, 0, -math.radians(2)), (0.035, 0.035, math.radians(1))]
    return TRUE_POSE + np.array(off)


@pytest.fixture(scope="module")
def world():
    return WorldMap.from_semantic_map(generated_map(0))


def score(model, world, scan, poses):
    return model.log_likelihood(expected_ranges(world, poses, BEAMS, model.cast_range), scan)


@pytest.mark.parametrize("model", [BeamModel(), BeamModel.pure_gaussian(0.05, RANGE_MAX)],
                         ids=["mixture", "gaussian"])
def test_true_pose_beats_poses_5cm_or_2deg_off(world, model):
    rng = np.random.default_rng(11)
    for _ in range(20):
        ll = score(model, world, simulated_scan(world, TRUE_POSE, rng), candidates())
        assert np.all(np.isfinite(ll))
        assert np.argmax(ll) == 0 and np.all(ll[0] > ll[1:])


def test_unmapped_object_does_not_wreck_the_ranking(world):
    """With a mixture wide enough for it (sigma 5 cm, tempered), short readings cost
    every candidate about the same: the ranking survives an unmapped object."""
    rng = np.random.default_rng(12)
    model = BeamModel(z_hit=0.85, z_short=0.05, sigma_hit=0.05, beam_exponent=0.5, p_moved=0.0)
    blocked = [3, 4, 5]  # three adjacent beams see an unmapped object 0.4 m away
    wins_mixture = 0
    for _ in range(20):
        scan = simulated_scan(world, TRUE_POSE, rng)
        clean = score(model, world, scan, candidates())
        scan[blocked] = 0.4 + rng.normal(0.0, NOISE, len(blocked))
        ll = score(model, world, scan, candidates())
        wins_mixture += int(np.argmax(ll) == 0)
        # The short readings cost every candidate about the same, a bounded amount per beam.
        drop = clean - ll
        assert np.all(drop >= 0.0)
        assert np.ptp(drop) < 1.0
        assert drop[0] < len(blocked) * model.beam_exponent * 10.0
    assert wins_mixture == 20


def test_short_component_explains_short_readings():
    e = np.array([[3.0], [3.0]])
    with_short = BeamModel(z_short=0.2)
    without = BeamModel(z_short=0.0)
    z = np.array([1.0])
    # Relative to a perfect hit of another beam, the short reading is more likely with z_short.
    hit = np.array([3.0])
    assert (with_short.log_likelihood(e, z) - with_short.log_likelihood(e, hit))[0] > \
        (without.log_likelihood(e, z) - without.log_likelihood(e, hit))[0]


def test_no_return_readings():
    model = BeamModel()
    e = np.array([[math.inf], [RANGE_MAX + 0.5], [3.0], [RANGE_MAX - 0.01]])
    ll = model.log_likelihood(e, np.array([math.inf]))
    # Nothing expected in range: likely; a surface at 3 m: only z_max explains it.
    assert ll[0] == pytest.approx(ll[1], abs=1e-6)
    assert ll[0] > ll[3] > ll[2]
    assert ll[2] == pytest.approx(model.beam_exponent * math.log(model.z_max), abs=1e-6)
    assert ll[0] == pytest.approx(model.beam_exponent * math.log(model.z_max + model.z_hit),
                                  abs=1e-6)


def test_near_max_reading_with_surface_just_beyond_reach():
    """A wall 2 cm past range_max can still read 4.99 m: scored as a hit, not as random."""
    model = BeamModel()
    e = np.array([[RANGE_MAX + 0.02], [math.inf]])
    ll = model.log_likelihood(e, np.array([RANGE_MAX - 0.01]))
    assert ll[0] > ll[1] + 1.0


def test_nan_beams_are_ignored(world):
    rng = np.random.default_rng(13)
    model = BeamModel()
    scan = simulated_scan(world, TRUE_POSE, rng)
    exp = expected_ranges(world, candidates(), BEAMS, model.cast_range)
    keep = np.ones(len(BEAMS), bool)
    keep[[0, 7, 20]] = False
    with_nan = scan.copy()
    with_nan[~keep] = np.nan
    np.testing.assert_allclose(model.log_likelihood(exp, with_nan),
                               model.log_likelihood(exp[:, keep], scan[keep]), rtol=1e-12)
    gauss = BeamModel.pure_gaussian(0.05, RANGE_MAX)
    np.testing.assert_allclose(gauss.log_likelihood(exp, with_nan),
                               gauss.log_likelihood(exp[:, keep], scan[keep]), rtol=1e-12)
    assert np.all(model.log_likelihood(exp, np.full(len(BEAMS), np.nan)) == 0.0)


def test_pure_gaussian_equals_the_seed_formula():
    rng = np.random.default_rng(14)
    sigma = 0.05
    model = BeamModel(z_hit=1.0, z_short=0.0, z_max=0.0, z_rand=0.0, sigma_hit=sigma,
                      range_max=RANGE_MAX, beam_exponent=1.0, p_moved=0.0)
    assert model.is_pure_gaussian
    expected = rng.uniform(0.2, 6.0, (50, 36))
    expected[rng.random((50, 36)) < 0.2] = np.inf
    measured = rng.uniform(0.2, RANGE_MAX, 36)
    measured[[1, 5, 9]] = np.inf
    # Seed report: inf read as range_max on both sides.
    e = np.where(np.isfinite(expected), np.minimum(expected, RANGE_MAX), RANGE_MAX)
    z = np.where(np.isfinite(measured), measured, RANGE_MAX)
    formula = -0.5 * np.sum((z - e) ** 2, axis=1) / sigma ** 2
    np.testing.assert_allclose(model.log_likelihood(expected, measured), formula, rtol=1e-12)
    assert BeamModel.pure_gaussian(sigma, RANGE_MAX) == model


def test_beam_exponent_scales_the_log_likelihood():
    rng = np.random.default_rng(15)
    expected = rng.uniform(0.2, 4.0, (10, 36))
    measured = rng.uniform(0.2, 4.0, 36)
    full = BeamModel(beam_exponent=1.0).log_likelihood(expected, measured)
    half = BeamModel(beam_exponent=0.5).log_likelihood(expected, measured)
    np.testing.assert_allclose(half, 0.5 * full, rtol=1e-12)


def test_particle_inside_a_box_stays_finite():
    model = BeamModel()
    expected = np.array([[0.0, 0.0], [2.0, 3.0]])
    ll = model.log_likelihood(expected, np.array([2.0, 3.0]))
    assert np.all(np.isfinite(ll)) and ll[1] > ll[0]


def test_erfc_accuracy():
    x = np.linspace(-6.0, 6.0, 2001)
    ref = np.array([math.erfc(v) for v in x])
    assert np.max(np.abs(erfc(x) - ref)) < 2e-7
    np.testing.assert_array_equal(erfc(np.array([-np.inf, np.inf])), [2.0, 0.0])


def test_shape_mismatch_and_bad_parameters():
    with pytest.raises(ValueError, match="shape"):
        BeamModel().log_likelihood(np.zeros((3, 4)), np.zeros(5))
    with pytest.raises(ValueError, match="sigma_hit"):
        BeamModel(sigma_hit=0.0)
    with pytest.raises(ValueError, match="z_rand"):
        BeamModel(z_rand=-1.0)
    with pytest.raises(ValueError, match="all be 0"):
        BeamModel(z_hit=0.0, z_short=0.0, z_max=0.0, z_rand=0.0)
    with pytest.raises(ValueError, match="beam_exponent"):
        BeamModel(beam_exponent=0.0)


def test_a_moved_cube_hypothesis_costs_nothing_near_a_mapped_cube():
    """On a beam that meets a mapped cube, a reading at the cube and a reading of what
    lies behind it (the cube was pushed away) both score at least like a plain hit."""
    model = BeamModel(p_moved=0.5)
    cube, behind = np.array([[2.0]]), np.array([[4.0]])
    for z in (2.0, 4.0):
        plain = model.log_likelihood(np.array([[z]]), np.array([z]))[0]
        moved = model.log_likelihood(cube, np.array([z]), behind)[0]
        assert moved >= plain - 1e-12
    # a particle inside a mapped cube (every range 0): the pushed cube's readings, short of
    # the walls behind, are explained by the moved hypothesis, not by chance
    inside = np.zeros((1, 3))
    walls = np.array([[3.0, 4.0, 4.5]])
    z = np.array([0.25, 4.0, 4.5])
    with_moved = model.log_likelihood(inside, z, walls)[0]
    without = BeamModel(p_moved=0.0).log_likelihood(inside, z)[0]
    assert with_moved > without + 5.0
