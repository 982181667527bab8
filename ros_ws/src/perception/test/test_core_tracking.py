"""Kalman tracks, gating, re-initialisation, the scene map and the seed's EMA baseline."""
import numpy as np

from perception.core.cubes import CubeDetection
from perception.core.pipeline import FrameResult
from perception.core.plane import Plane
from perception.core.target import TargetDetection
from perception.core.tracking import (EmaParams, EmaTrack, PositionTrack, SceneMap,
                                      UpdateOutcome)

TRUE = np.array([1.0, -2.0, 0.685])
SIGMA = 0.02  # m, per-axis detection noise


def test_kalman_converges_and_reports_shrinking_covariance():
    rng = np.random.default_rng(0)
    R = SIGMA ** 2 * np.eye(3)
    track = PositionTrack(TRUE + rng.normal(0, SIGMA, 3), R)
    traces = [np.trace(track.covariance)]
    for _ in range(60):
        assert track.update(TRUE + rng.normal(0, SIGMA, 3), R) is UpdateOutcome.ACCEPTED
        traces.append(np.trace(track.covariance))
    assert np.linalg.norm(track.position - TRUE) < 0.01
    assert traces[-1] < traces[0] / 10
    assert all(b <= a + 1e-12 for a, b in zip(traces, traces[1:]))


def test_gating_rejects_a_1m_outlier():
    rng = np.random.default_rng(1)
    R = SIGMA ** 2 * np.eye(3)
    track = PositionTrack(TRUE, R)
    for _ in range(10):
        track.update(TRUE + rng.normal(0, SIGMA, 3), R)
    before = track.position
    assert track.mahalanobis2(TRUE + (1.0, 0, 0), R) > track.gate
    assert track.update(TRUE + (1.0, 0, 0), R) is UpdateOutcome.REJECTED
    np.testing.assert_array_equal(track.position, before)
    # a single outlier does not re-initialise; good detections resume being fused
    assert track.update(TRUE, R) is UpdateOutcome.ACCEPTED


def test_consistent_far_detections_reinitialise_the_track():
    R = SIGMA ** 2 * np.eye(2)
    track = PositionTrack(np.array([0.0, 0.0]), R)
    for _ in range(5):
        track.update(np.zeros(2), R)
    moved = np.array([0.6, 0.2])
    outcomes = [track.update(moved + d, R) for d in ((0.01, 0), (-0.01, 0.0), (0, 0.01))]
    assert outcomes == [UpdateOutcome.REJECTED, UpdateOutcome.REJECTED, UpdateOutcome.REINITIALISED]
    assert np.linalg.norm(track.position - moved) < 0.02
    # scattered far detections (spurious) do not
    track2 = PositionTrack(np.zeros(2), R)
    outs = [track2.update(np.array(p), R) for p in ((1, 0), (0, 1), (-1, 0))]
    assert UpdateOutcome.REINITIALISED not in outs
    assert np.linalg.norm(track2.position) < 1e-9


def cube(color, xy, yaw=0.1):
    return CubeDetection(color=color, position=np.array([xy[0], xy[1], 0.2]), yaw=yaw,
                         raw_centroid=np.array([xy[0], xy[1], 0.2]),
                         covariance=0.02 ** 2 * np.eye(2), yaw_std=0.02, n_points=500,
                         pixel_count=500, residual_sigma_m=0.02)


def target(pos, conf=0.9):
    return TargetDetection(position=np.asarray(pos, float), raw_centroid=np.asarray(pos, float),
                           axis=np.array([0, 0, 1.0]), dimensions=np.array([0.12, 0.08, 0.04]),
                           covariance=SIGMA ** 2 * np.eye(3), confidence=conf, n_points=200,
                           pixel_count=200, residual_sigma_m=0.02)


def test_scene_map_reinitialises_a_pushed_cube_and_keeps_colours():
    scene = SceneMap()
    rng = np.random.default_rng(2)
    for _ in range(6):
        scene.update(FrameResult(cubes=[cube("blue", np.array([2.0, 1.0]) + rng.normal(0, 0.01, 2)),
                                        cube("yellow", (-1.0, 3.0))]))
    assert np.linalg.norm(scene.cubes["blue"].track.position - (2.0, 1.0)) < 0.02
    outcomes = [scene.update(FrameResult(cubes=[cube("blue", (2.5, 1.3), yaw=-0.2)]))["blue"]
                for _ in range(3)]
    assert outcomes[-1] is UpdateOutcome.REINITIALISED
    assert np.linalg.norm(scene.cubes["blue"].track.position - (2.5, 1.3)) < 0.02
    assert abs(scene.cubes["blue"].yaw + 0.2) < 1e-9
    assert np.linalg.norm(scene.cubes["yellow"].track.position - (-1.0, 3.0)) < 1e-9


def test_scene_map_target_and_table():
    scene = SceneMap()
    assert scene.update(FrameResult(target=target(TRUE, conf=0.05)))["target"] is None
    assert scene.update(FrameResult(target=target(TRUE)))["target"] is UpdateOutcome.INITIALISED
    assert scene.update(FrameResult(target=target(TRUE + 1.0)))["target"] is UpdateOutcome.REJECTED
    for h in (0.62, 0.63):
        scene.update(FrameResult(table=Plane(np.array([0, 0, 1.0]), -h, np.ones(100, bool), 0.005,
                                             np.array([1.0, 1.0, h]))))
    assert abs(scene.table.height - 0.625) < 1e-9
    scene.update(FrameResult(table=Plane(np.array([0, 0, 1.0]), -0.9, np.ones(100, bool), 0.005,
                                         np.array([1.0, 1.0, 0.9]))))
    assert abs(scene.table.height - 0.9) < 1e-9  # far from the kept plane: replaced


def test_seed_ema_baseline_is_dragged_by_outliers_the_kalman_track_is_not():
    rng = np.random.default_rng(3)
    ema = EmaTrack(EmaParams())
    R = SIGMA ** 2 * np.eye(3)
    kf = PositionTrack(TRUE, R)
    for _ in range(8):
        z = TRUE + rng.normal(0, SIGMA, 3)
        ema.update(z)
        kf.update(z, R)
    outlier = TRUE + (1.5, 0.0, 0.0)  # inside the EMA's 2 m jump gate and its height gate
    assert ema.update(outlier) is True
    assert kf.update(outlier, R) is UpdateOutcome.REJECTED
    assert np.linalg.norm(ema.estimate - TRUE) > 0.3
    assert np.linalg.norm(kf.position - TRUE) < 0.02
    # the seed's gates: > 2 m jumps after 5 detections, and z outside [0.55, 1.0]
    assert ema.update(TRUE + (2.5, 0, 0)) is False
    assert ema.update(TRUE + (0, 0, 0.5)) is False
    fresh = EmaTrack(EmaParams())
    assert fresh.update(TRUE) and fresh.update(TRUE + (3.0, 0, 0))  # gate not active yet
