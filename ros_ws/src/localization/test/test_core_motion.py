"""Pose algebra and the sampled motion model (localization.core.motion)."""
import math

import numpy as np
import pytest

from localization.core.motion import (SMALL_TURN, MotionNoise, arc_step, compose,
                                      relative_motion, sample_motion, twist_delta,
                                      wrap_angle)


def assert_pose_close(a, b, atol=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    np.testing.assert_allclose(a[..., :2], b[..., :2], atol=atol)
    np.testing.assert_allclose(wrap_angle(a[..., 2] - b[..., 2]), 0.0, atol=atol)


def test_wrap_angle_range():
    a = np.array([math.pi, -math.pi, 3 * math.pi, -1e-17, 1e-17, 7.0, -7.0, 0.0])
    w = wrap_angle(a)
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    assert w[0] == -math.pi and w[1] == -math.pi
    np.testing.assert_allclose(w[3:5], [-1e-17, 1e-17], atol=1e-15)
    np.testing.assert_allclose(w[5], 7.0 - 2 * math.pi)
    assert isinstance(wrap_angle(1.0), float)


def test_quarter_circle_ends_where_geometry_says():
    # v = 1 m/s, omega = 0.5 rad/s: radius 2 m; a quarter turn takes pi s.
    end = arc_step(np.array([0.0, 0.0, 0.0]), 1.0, 0.5, math.pi)
    assert_pose_close(end, [2.0, 2.0, math.pi / 2])
    # Right turn from a rotated start: centre 2 m to the right of (1, -1) facing +y.
    end = arc_step(np.array([1.0, -1.0, math.pi / 2]), 1.0, -0.5, math.pi)
    assert_pose_close(end, [3.0, 1.0, 0.0])
    # Left turn ending at heading pi: the yaw comes back wrapped to -pi.
    end = arc_step(np.array([1.0, -1.0, math.pi / 2]), 1.0, 0.5, math.pi)
    assert_pose_close(end, [-1.0, 1.0, math.pi])
    assert end[2] == pytest.approx(-math.pi)


def test_straight_line_and_pure_rotation():
    start = np.array([1.0, 2.0, math.pi / 4])
    end = arc_step(start, 0.5, 0.0, 2.0)
    assert_pose_close(end, [1.0 + math.sqrt(0.5), 2.0 + math.sqrt(0.5), math.pi / 4])
    end = arc_step(start, 0.0, 1.0, 0.5)
    assert_pose_close(end, [1.0, 2.0, math.pi / 4 + 0.5])


def test_many_small_steps_equal_one_big_step():
    start = np.array([0.3, -0.7, 2.9])
    v, omega, total = 0.4, 0.8, 5.0
    pose = start.copy()
    steps = 1000
    for _ in range(steps):
        pose = arc_step(pose, v, omega, total / steps)
    assert_pose_close(pose, arc_step(start, v, omega, total), atol=1e-9)


def test_small_turn_matches_the_arc_on_both_sides_of_the_series_threshold():
    dt, v = 0.1, 1.0
    s = v * dt
    for phi in (0.5 * SMALL_TURN, 0.999 * SMALL_TURN, 1.001 * SMALL_TURN, 2 * SMALL_TURN):
        d = twist_delta(v, phi / dt, dt)
        # Arc of length s turning phi: chord s sin(phi)/phi ahead, s (1 - cos phi)/phi left.
        np.testing.assert_allclose(d, [s * (1 - phi ** 2 / 6), s * phi / 2, phi],
                                   rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(twist_delta(v, 0.0, dt), [0.1, 0.0, 0.0], atol=1e-15)


def test_arc_step_vectorised_over_particles():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [-2.0, 0.5, -3.0]])
    v = np.array([0.1, 0.5, -0.3])
    w = np.array([0.0, 1.0, -0.4])
    out = arc_step(poses, v, w, 0.7)
    assert out.shape == (3, 3)
    for i in range(3):
        assert_pose_close(out[i], arc_step(poses[i], v[i], w[i], 0.7))


def test_relative_motion_compose_round_trip():
    rng = np.random.default_rng(3)
    p0 = np.column_stack([rng.uniform(-5, 5, (50, 2)), rng.uniform(-math.pi, math.pi, 50)])
    p1 = np.column_stack([rng.uniform(-5, 5, (50, 2)), rng.uniform(-math.pi, math.pi, 50)])
    for a, b in zip(p0, p1):
        d = relative_motion(a, b)
        assert_pose_close(compose(a[None], d)[0], b)
        assert_pose_close(relative_motion(a, compose(a[None], d)[0]), d)
    # (N, 3) deltas, and a known case: 1 m ahead of a pose facing +y is +y in the map.
    assert_pose_close(compose(p0, relative_motion(p0, p1)), p1)
    assert_pose_close(relative_motion([0, 0, math.pi / 2], [0, 1, math.pi / 2]), [1, 0, 0])


def test_sample_motion_statistics_and_determinism():
    noise = MotionNoise()
    delta = np.array([0.05, 0.0, 0.02])
    dt = 0.05
    poses = np.zeros((20000, 3))
    a = sample_motion(poses, delta, noise, np.random.default_rng(7), dt)
    b = sample_motion(poses, delta, noise, np.random.default_rng(7), dt)
    np.testing.assert_array_equal(a, b)
    std = noise.std(delta, dt)
    # From the origin facing +x the robot frame is the map frame.
    for k in range(3):
        assert abs(a[:, k].mean() - delta[k]) < 4 * std[k] / math.sqrt(len(a))
    np.testing.assert_allclose(a.std(axis=0), std, rtol=0.05)
    assert std[1] >= noise.lateral_per_rad * 0.02  # turning makes the base slide sideways


def test_sample_motion_without_noise_is_compose():
    zero = MotionNoise(**{k: 0.0 for k in vars(MotionNoise())})
    poses = np.array([[1.0, 2.0, 0.5], [0.0, -1.0, -2.0]])
    delta = np.array([0.1, 0.02, -0.3])
    out = sample_motion(poses, delta, zero, np.random.default_rng(0), 0.05)
    assert_pose_close(out, compose(poses, delta), atol=0.0)


def test_motion_noise_floors_scale_with_dt():
    noise = MotionNoise()
    np.testing.assert_allclose(noise.std(np.zeros(3), 0.1),
                               [noise.trans_floor * 0.1, noise.lateral_floor * 0.1,
                                noise.rot_floor * 0.1])


def test_wheel_slip_widens_travel_and_sideways_noise_only():
    noise = MotionNoise(slip_per_m=2.0)
    delta, dt = np.array([0.05, 0.0, 0.02]), 0.05
    np.testing.assert_allclose(noise.std(delta, dt, slip=0.01) - noise.std(delta, dt), [0.02, 0.02, 0.0])
    np.testing.assert_array_equal(noise.std(delta, dt, slip=-1.0), noise.std(delta, dt))
    a = sample_motion(np.zeros((20000, 3)), delta, noise, np.random.default_rng(3), dt, slip=0.01)
    np.testing.assert_allclose(a.std(axis=0), noise.std(delta, dt, slip=0.01), rtol=0.05)


def test_motion_noise_rejects_negative():
    with pytest.raises(ValueError, match="trans_per_m"):
        MotionNoise(trans_per_m=-0.1)
    with pytest.raises(ValueError, match="rot_floor"):
        MotionNoise(rot_floor=float("nan"))
