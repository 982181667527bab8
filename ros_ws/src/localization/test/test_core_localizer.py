"""The localizer: stamp-ordered inputs, odometry integration, resets, bad scans."""
import math

import numpy as np
import pytest

from localization.core.localizer import (Localizer, LocalizerConfig, check_scan,
                                         pose_covariance_3x3, pose_covariance_6x6, wheel_velocity)
from localization.core.motion import MotionNoise
from localization.core.world_map import WorldMap, expected_ranges

MS = 1_000_000  # ns
BEAMS = np.arange(36) * (2 * math.pi / 36)
ROOM = WorldMap(-5.0, 5.0, -5.0, 5.0)
QUIET = MotionNoise(**{f: 0.0 for f in ("trans_per_m", "trans_per_rad", "lateral_per_m",
                                        "lateral_per_rad", "rot_per_rad", "rot_per_m",
                                        "trans_floor", "lateral_floor", "rot_floor", "slip_per_m")})


def dead_reckoning(**kw) -> LocalizerConfig:
    kw.setdefault("icr_offset", 0.0)  # the closed-form arcs are those of base_link turning in place
    return LocalizerConfig(n_particles=1, initial_std=(0.0, 0.0, 0.0), motion=QUIET, use_scans=False, **kw)


def drive_inputs(v=0.3, w=0.2, seconds=2.0, gyro=None):
    """(kind, stamp, data) in arrival order of a bridge: imu 100 Hz, wheels 50 Hz, scan 20 Hz."""
    out = []
    for i in range(int(seconds * 100) + 1):
        t = i * 10 * MS
        out.append(("gyro", t, w if gyro is None else gyro))
        if i % 2 == 0:
            out.append(("wheels", t, (v, w)))
        if i % 5 == 0:
            out.append(("scan", t, (np.full(36, np.inf), BEAMS)))
    return out


def feed(loc, inputs):
    for kind, t, data in inputs:
        getattr(loc, f"add_{kind}")(t, *(data if isinstance(data, tuple) else (data,)))


def test_dead_reckoning_follows_the_closed_form_arc():
    loc = Localizer(dead_reckoning(use_gyro=True))
    feed(loc, drive_inputs(v=0.3, w=0.2, seconds=2.0))
    out = loc.process_until(None)
    assert len(out) == 41  # a pose per scan, the first at t = 0
    x, y, yaw = out[-1].estimate.mean
    r, phi = 0.3 / 0.2, 0.2 * 2.0
    assert x == pytest.approx(r * math.sin(phi), abs=1e-9)
    assert y == pytest.approx(r * (1 - math.cos(phi)), abs=1e-9)
    assert yaw == pytest.approx(phi, abs=1e-9)


def test_yaw_rate_comes_from_the_gyro_or_from_the_wheels():
    inputs = drive_inputs(v=0.0, w=0.5, seconds=1.0, gyro=0.4)  # wheels say 0.5, gyro 0.4
    gyro = Localizer(dead_reckoning(use_gyro=True))
    wheels = Localizer(dead_reckoning(use_gyro=False))
    feed(gyro, inputs)
    feed(wheels, inputs)
    assert gyro.process_until(None)[-1].estimate.mean[2] == pytest.approx(0.4, abs=1e-9)
    assert wheels.process_until(None)[-1].estimate.mean[2] == pytest.approx(0.5, abs=1e-9)


@pytest.mark.parametrize("gyro,use_gyro,expected_m", [
    (0.4, True, math.sqrt(20) * 0.1 * 0.225 * 0.05),  # 20 scan steps of |0.5 - 0.4| x 0.225 m x 0.05 s
    (0.5, True, 0.0),  # gyro and wheels agree: no slip
    (0.4, False, 0.0),  # no gyro in use: nothing to compare the wheels with
])
def test_wheel_slip_from_the_gyro_spreads_the_particles(gyro, use_gyro, expected_m):
    noise = MotionNoise(**{**vars(QUIET), "slip_per_m": 1.0})
    cfg = LocalizerConfig(n_particles=4000, initial_std=(0.0, 0.0, 0.0), motion=noise, use_scans=False,
                          use_gyro=use_gyro, wheel_track=0.45)
    loc = Localizer(cfg)
    feed(loc, drive_inputs(v=0.0, w=0.5, seconds=1.0, gyro=gyro))
    loc.process_until(None)
    spread = loc.pf.particles[:, :2].std(axis=0)
    np.testing.assert_allclose(spread, expected_m, rtol=0.06, atol=1e-12)


def test_skid_steer_offset_slides_the_base_sideways_when_turning():
    loc = Localizer(dead_reckoning(icr_offset=0.1))
    feed(loc, drive_inputs(v=0.0, w=0.5, seconds=1.0))
    x, y, yaw = loc.process_until(None)[-1].estimate.mean
    # base_link runs on a circle of radius 0.1 about a point 0.1 m ahead of the start
    assert math.hypot(x - 0.1, y) == pytest.approx(0.1, abs=1e-9)
    assert yaw == pytest.approx(0.5, abs=1e-9)


def test_arrival_order_does_not_matter():
    """Shuffled arrival (within an instant and across topics) gives the same estimates."""
    world = ROOM
    inputs = drive_inputs(seconds=1.0)
    scans = []
    for kind, t, data in inputs:  # real scans of the room from the true pose
        if kind == "scan":
            truth = np.array([0.3 * t / 1e9, 0.0, 0.0])
            data = (expected_ranges(world, truth, BEAMS, 5.0), BEAMS)
        scans.append((kind, t, data))
    cfg = LocalizerConfig(n_particles=200, seed=3)
    a, b = Localizer(cfg, world), Localizer(cfg, world)
    feed(a, scans)
    rng = np.random.default_rng(0)
    shuffled = [scans[i] for i in rng.permutation(len(scans))]
    feed(b, shuffled)
    ea = [o.estimate.mean for o in a.process_until(None)]
    eb = [o.estimate.mean for o in b.process_until(None)]
    assert len(ea) == len(eb) == 21
    assert np.array_equal(np.array(ea), np.array(eb))


def test_process_until_keeps_later_inputs_for_later():
    loc = Localizer(dead_reckoning())
    feed(loc, drive_inputs(seconds=1.0))
    first = loc.process_until(500 * MS)
    assert [o.stamp_ns for o in first] == [k * 50 * MS for k in range(11)]
    rest = loc.process_until(None)
    assert [o.stamp_ns for o in rest] == [k * 50 * MS for k in range(11, 21)]


def test_time_going_back_resets_and_late_inputs_are_dropped():
    loc = Localizer(dead_reckoning())
    feed(loc, drive_inputs(v=0.3, w=0.0, seconds=2.0))
    assert loc.process_until(None)[-1].estimate.mean[0] == pytest.approx(0.6, abs=1e-9)
    loc.add_wheels(1_900 * MS, 0.3, 0.0)  # 0.1 s late: dropped
    assert loc.process_until(None) == []
    assert [k for k, _ in loc.warnings] == ["late"]
    loc.add_scan(100 * MS, np.full(36, np.inf), BEAMS)  # 1.9 s back: a bag loop
    out = loc.process_until(None)
    assert "time" in [k for k, _ in loc.warnings]
    assert np.allclose(out[-1].estimate.mean, 0.0)


def test_with_a_clock_an_old_input_is_dropped_and_only_the_clock_resets():
    """Issue 16 defect 5: one scan stamped far back reset the filter to the initial pose."""
    loc = Localizer(dead_reckoning())
    loc.resets_on_stamps = False  # the node hears /clock
    feed(loc, drive_inputs(v=0.3, w=0.0, seconds=2.0))
    loc.process_until(None)
    loc.add_scan(100 * MS, np.full(36, np.inf), BEAMS)  # 1.9 s back, but /clock did not go back
    assert loc.process_until(None) == []
    assert [k for k, _ in loc.warnings] == ["late"]
    loc.add_wheels(2_050 * MS, 0.3, 0.0)
    assert loc.process_until(None) == [] and "time" not in [k for k, _ in loc.warnings]
    loc.time_went_back()  # /clock went back: a bag loop
    loc.add_scan(50 * MS, np.full(36, np.inf), BEAMS)
    assert np.allclose(loc.process_until(None)[-1].estimate.mean, 0.0)


def test_initial_pose_is_applied_in_stamp_order():
    loc = Localizer(dead_reckoning())
    feed(loc, drive_inputs(v=0.3, w=0.0, seconds=1.0))
    loc.add_initial_pose(500 * MS, np.array([2.0, 1.0, 0.5]), np.zeros((3, 3)))
    out = {o.stamp_ns: o.estimate.mean for o in loc.process_until(None)}
    assert out[450 * MS][0] == pytest.approx(0.135, abs=1e-9)
    assert np.allclose(out[500 * MS], [2.0, 1.0, 0.5])
    x, y, yaw = out[1000 * MS]  # then 0.5 s at 0.3 m/s along yaw 0.5
    assert (x, y) == pytest.approx((2.0 + 0.15 * math.cos(0.5), 1.0 + 0.15 * math.sin(0.5)), abs=1e-9)


@pytest.mark.parametrize("ranges, angles, why", [
    (np.array([]), np.array([]), "no ranges"),
    (np.ones(36), np.ones(35), "36 ranges but 35 beam angles"),
    (np.full(36, np.nan), BEAMS, "every range is NaN"),
    (-np.ones(36), BEAMS, "negative ranges"),
])
def test_bad_scans_are_named_and_skipped(ranges, angles, why):
    assert check_scan(ranges, angles) == why
    loc = Localizer(LocalizerConfig(n_particles=50), ROOM)
    loc.add_scan(0, ranges, angles)
    out = loc.process_until(None)
    assert len(out) == 1 and not out[0].updated
    assert why in loc.warnings[0][1]


def test_a_scan_with_some_nan_beams_still_weighs():
    ranges = expected_ranges(ROOM, np.zeros(3), BEAMS, 5.0)
    ranges[::3] = np.nan
    assert check_scan(ranges, BEAMS) == ""
    loc = Localizer(LocalizerConfig(n_particles=50), ROOM)
    loc.add_scan(0, ranges, BEAMS)
    assert loc.process_until(None)[0].updated


def test_wheel_velocity_and_covariance_conversions():
    assert wheel_velocity([1.0, 1.0, 1.0, 1.0], 0.1, 0.45) == pytest.approx((0.1, 0.0))
    v, w = wheel_velocity([-1.0, 1.0, -1.0, 1.0], 0.1, 0.45)
    assert v == pytest.approx(0.0) and w == pytest.approx(0.2 / 0.45)
    cov = np.array([[0.04, 0.01, 0.002], [0.01, 0.09, 0.003], [0.002, 0.003, 0.01]])
    six = pose_covariance_6x6(cov)
    assert len(six) == 36 and six[0] == 0.04 and six[35] == 0.01 and six[5] == 0.002
    assert np.array_equal(pose_covariance_3x3(six), cov)
