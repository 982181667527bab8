"""Stuck detection (the seed's rule: < 0.1 m in 2 sim-s while commanded to move) and the
recovery plan."""
import math

import numpy as np
import pytest
from maps import box, room_map
from navgrasp_common.core.pose import Pose2D

from planner.core.costmap import Costmap
from planner.core.progress import (ProgressConfig, ProgressMonitor, Stuck, backoff_command, blocked_strip,
                                   plan_recovery)

DT = 0.01  # s


def feed(monitor: ProgressMonitor, poses, v_cmd: float, w_cmd: float, t0: float = 0.0):
    """Observations every DT from t0; returns the first time stuck (or None) and why."""
    for k, pose in enumerate(poses):
        stuck = monitor.update(t0 + k * DT, pose, v_cmd, w_cmd)
        if stuck is not None:
            return t0 + k * DT, stuck
    return None, None


def test_blocked_while_driving_is_stuck_after_the_window():
    mon = ProgressMonitor()
    creeping = [Pose2D(0.0004 * k, 0.0, 0.0) for k in range(400)]  # 4 cm/s against 0.3 commanded
    t, why = feed(mon, creeping, 0.3, 0.0)
    assert why is Stuck.DRIVING and t == pytest.approx(ProgressConfig().window_s, abs=2 * DT)


def test_moving_is_never_stuck():
    mon = ProgressMonitor()
    driving = [Pose2D(0.003 * k, 0.0, 0.0) for k in range(1000)]  # 0.3 m/s
    assert feed(mon, driving, 0.3, 0.0) == (None, None)


def test_standing_still_when_not_commanded_is_not_stuck_and_a_stop_restarts_the_window():
    mon = ProgressMonitor()
    still = [Pose2D(0.0, 0.0, 0.0)] * 500
    assert feed(mon, still, 0.0, 0.0) == (None, None)
    assert feed(mon, still[:150], 0.3, 0.0, 5.0) == (None, None)  # 1.5 s commanded
    assert feed(mon, still[:10], 0.0, 0.0, 6.5) == (None, None)  # a stop
    assert feed(mon, still[:150], 0.3, 0.0, 6.6) == (None, None)  # 1.5 s again: not yet
    t, why = feed(mon, still[:100], 0.3, 0.0, 8.1)
    assert why is Stuck.DRIVING


def test_turning_on_the_spot_has_its_own_window():
    mon = ProgressMonitor()
    turning = [Pose2D(0.0, 0.0, 0.5 * DT * k) for k in range(500)]  # 0.5 rad/s: progress
    assert feed(mon, turning, 0.0, 0.6) == (None, None)
    mon.reset()
    wedged = [Pose2D(0.0, 0.0, 0.01 * math.sin(k)) for k in range(500)]
    t, why = feed(mon, wedged, 0.0, 0.6)
    assert why is Stuck.TURNING


def test_time_going_back_resets():
    mon = ProgressMonitor()
    still = [Pose2D(0.0, 0.0, 0.0)] * 150
    feed(mon, still, 0.3, 0.0, 10.0)
    assert feed(mon, still, 0.3, 0.0, 0.0) == (None, None)  # a reset, then 1.5 s


def test_recovery_backs_off_as_far_as_clear_and_marks_ahead():
    cm = Costmap(room_map(obstacles=[box("behind", -0.7, 0.0)]))  # a cube 0.5 m behind base_link
    pose = Pose2D(0.0, 0.0, 0.0)
    cfg = ProgressConfig(backoff_distance=0.5)
    rec = plan_recovery(cfg, cm, pose, forward=True)
    # the rear face is at -0.25, the cube's face at -0.5: 0.25 m of room, less the clearance
    assert rec.distance == pytest.approx(0.225) and rec.speed == -cfg.backoff_speed
    strip = rec.blocked_points
    assert strip[:, 0].min() >= 0.25 - 1e-9 and strip[:, 0].max() <= 0.25 + cfg.mark_depth + 1e-9
    assert np.abs(strip[:, 1]).max() <= 0.25 + 1e-9
    assert cm.mark_blocked(strip) > 0 and cm.lethal()[cm.world_to_cell(0.35, 0.0)]
    # driving the back-off: straight back until the distance is done
    v, w, done = backoff_command(rec, pose)
    assert (v, w, done) == (rec.speed, 0.0, False)
    assert backoff_command(rec, Pose2D(-rec.distance - 0.001, 0.0, 0.0))[2]
    # stuck reversing: forward is the way out, the strip is behind
    back = plan_recovery(ProgressConfig(), cm, Pose2D(-2.0, 2.0, 0.0), forward=False)
    assert back.speed > 0 and back.distance == pytest.approx(0.3)
    assert blocked_strip(cm, pose, False, 0.1)[:, 0].max() <= -0.25 + 1e-9
