"""Timed joint trajectories: within the velocity limits, through the waypoints, reached()."""
import numpy as np
import pytest

from arm_control.core.trajectory import TrajectoryConfig, reached, time_parameterize

NAMES = ("lift_joint", "arm_base_joint", "shoulder_joint", "elbow_joint", "wrist_pitch_joint", "wrist_roll_joint")
VMAX = np.array([0.15, 1.2, 1.2, 1.5, 2.0, 2.5])  # the URDF's limits


def test_a_move_stays_within_the_scaled_limits_and_is_synchronised():
    cfg = TrajectoryConfig(velocity_scale=0.5)
    start = np.array([0.45, 0.0, -1.5, 2.5, 0.0, 0.0])
    goal = np.array([0.2, 0.3, -0.6, 1.2, -0.6, 0.1])
    traj = time_parameterize([start, goal], VMAX, NAMES, cfg)
    assert np.all(traj.peak_velocities() <= 0.5 * VMAX + 1e-9)
    # the slowest joint (the lift: 0.25 m at 0.075 m/s) sets the pace: cruise + one ramp
    assert traj.duration == pytest.approx(0.25 / 0.075 + cfg.ramp_time, rel=1e-6)
    np.testing.assert_allclose(traj.final, goal)
    np.testing.assert_allclose(traj.sample(0.0), start)
    # synchronised: every joint is the same fraction of the way at every instant
    for t in (0.3, 0.9, 1.5):
        frac = (traj.sample(t) - start) / (goal - start)
        np.testing.assert_allclose(frac, frac[0], atol=1e-9)
    times = [p.time_from_start for p in traj.points]
    assert times[0] > 0 and all(b > a for a, b in zip(times, times[1:]))
    assert max(np.diff([0.0] + times)) <= cfg.sample_period + 1e-9


def test_trapezoid_speed_profile():
    cfg = TrajectoryConfig(velocity_scale=1.0, ramp_time=0.4, sample_period=0.01)
    traj = time_parameterize([[0.0] * 6, [0.15, 0, 0, 0, 0, 0]], VMAX, NAMES, cfg)  # 1 s at full lift speed
    v = np.diff([0.0] + [p.positions[0] for p in traj.points]) / np.diff([0.0] + [p.time_from_start for p in traj.points])
    assert v[0] < 0.2 * 0.15  # starts from rest
    assert v.max() == pytest.approx(0.15, rel=0.02)  # cruises at the limit
    assert v[-1] < 0.2 * 0.15  # and stops


def test_short_moves_use_a_triangle_and_holds_have_a_point():
    cfg = TrajectoryConfig()
    traj = time_parameterize([[0.0] * 6, [0.001, 0, 0, 0, 0, 0]], VMAX, NAMES, cfg)
    assert traj.duration >= cfg.min_duration
    assert np.all(traj.peak_velocities() <= cfg.velocity_scale * VMAX + 1e-9)
    hold = time_parameterize([[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]], VMAX, NAMES, cfg)
    assert len(hold.points) == 1 and hold.points[0].positions == (0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    assert hold.points[0].time_from_start > 0


def test_waypoints_are_passed_exactly():
    cfg = TrajectoryConfig()
    path = [np.zeros(6), np.array([0.1, 0.2, 0, 0, 0, 0]), np.array([0.1, 0.2, 0.5, 0, 0, 0]),
            np.array([0.0, 0.0, 0.5, 0.3, 0, 0])]
    traj = time_parameterize(path, VMAX, NAMES, cfg)
    rows = [np.array(p.positions) for p in traj.points]
    for w in path[1:]:
        assert min(np.max(np.abs(r - w)) for r in rows) < 1e-9
    assert np.all(traj.peak_velocities() <= cfg.velocity_scale * VMAX + 1e-9)


def test_bad_input_is_refused():
    with pytest.raises(ValueError):
        time_parameterize([[0.0] * 5], VMAX, NAMES)
    with pytest.raises(ValueError):
        time_parameterize([[np.nan] * 6], VMAX, NAMES)
    with pytest.raises(ValueError):
        TrajectoryConfig(velocity_scale=1.5)


def test_reached():
    target = np.array([0.2, 0.0, -0.5, 1.0, 0.3, 0.0])
    tol = (0.01, 0.03, 0.03, 0.03, 0.03, 0.05)
    assert reached(target + 0.005, target, tol)
    assert not reached(target + np.array([0.02, 0, 0, 0, 0, 0]), target, tol)
    assert reached(target + 0.02, target, 0.03)
    assert not reached(target[:5], target, tol)
    assert not reached(target * np.nan, target, tol)
