"""Validated IK: round trips over the reach, and every validation check rejecting."""
import math
import time

import numpy as np
import pytest

from arm_control.core.collision import make_obstacles
from arm_control.core.ik import GripperTarget, IkStatus
from arm_control.core.kinematics import rotation_angle
from navgrasp_common.core.pose import Pose2D

from arm_fixtures import make_table

FREE = None  # obstacles: the floor only (built in a fixture)
ROUND_TRIPS = 150
MIN_SUCCESS = 0.97  # measured 299 / 300 (the miss: a solution 0.2 mm inside the self-clearance)


@pytest.fixture(scope="module")
def floor_only():
    return make_obstacles(None, None, floor=True)


def _random_valid_configurations(arm, obstacles, n, seed):
    rng = np.random.default_rng(seed)
    lim = arm.chain.limits
    out = []
    while len(out) < n:
        q = rng.uniform(lim.lower, lim.upper)
        if arm.solver.validate(q, None, obstacles).ok:
            out.append(q)
    return out


def _target_of(arm, q) -> GripperTarget:
    T = arm.chain.tcp_pose(q)
    return GripperTarget(T[:3, 3], T[:3, 0], T[:3, 1])


def test_round_trips_over_the_reach(arm, floor_only):
    solved = 0
    for q in _random_valid_configurations(arm, floor_only, ROUND_TRIPS, seed=5):
        target = _target_of(arm, q)
        r = arm.solver.solve(target, floor_only)
        if not r.ok:
            continue
        solved += 1
        T = arm.chain.tcp_pose(r.joints)  # checked here independently of the validation
        assert np.linalg.norm(T[:3, 3] - target.position) <= 0.005
        flip = target.rotation() @ np.diag([1.0, -1.0, -1.0])
        err = min(rotation_angle(T[:3, :3].T @ target.rotation()), rotation_angle(T[:3, :3].T @ flip))
        assert err <= math.radians(2.0)
        assert arm.chain.within_limits(r.joints, arm.solver.config.joint_margin)
        assert r.validation.ok and r.valid_candidates >= 1
    assert solved / ROUND_TRIPS >= MIN_SUCCESS, f"{solved} of {ROUND_TRIPS} round trips solved"


def test_analytic_solutions_are_exact(arm, floor_only):
    for q in _random_valid_configurations(arm, floor_only, 20, seed=6):
        target = _target_of(arm, q)
        r = arm.solver.solve(target, floor_only)
        assert r.ok
        assert r.validation.position_error < 1e-9 and r.validation.orientation_error < 1e-6


def test_solve_prefers_margin(arm, floor_only):
    target = GripperTarget.from_angles((0.6, 0.1, 0.7), math.atan2(0.1, 0.46), 0.0)
    r = arm.solver.solve(target, floor_only)
    assert r.ok and r.valid_candidates > 1
    # every other analytic candidate (pinned to each sampled lift) has no more margin
    lo, hi = arm.chain.limits.lower[0] + 0.02, arm.chain.limits.upper[0] - 0.02
    for lift in np.linspace(lo, hi, arm.solver.config.lift_samples):
        other = arm.solver.solve(target, floor_only, lift_range=(lift, lift))
        if other.ok:
            assert other.validation.margins <= r.validation.margins


def test_out_of_reach(arm, floor_only):
    r = arm.solver.solve(GripperTarget.from_angles((1.6, 0.0, 0.7), 0.0, 0.0), floor_only)
    assert not r.ok and r.status is IkStatus.OUT_OF_REACH and r.joints is None


def test_orientation_the_arm_cannot_take(arm, floor_only):
    # approach sideways across the bearing: not in the arm's vertical plane
    target = GripperTarget.from_angles((0.6, 0.0, 0.7), math.pi / 2, 0.0)
    r = arm.solver.solve(target, floor_only)
    assert not r.ok and r.status is IkStatus.ORIENTATION_ERROR
    assert "orientation_error" in r.reason


def test_validation_rejects_limits_with_margin(arm, floor_only):
    q = np.array([0.2, 0.0, -0.5, 1.0, -0.5, 0.0])
    assert arm.solver.validate(q, None, floor_only).ok
    for joint, value in ((3, 2.59), (3, 2.7), (0, 0.445), (1, -2.05)):
        bad = q.copy()
        bad[joint] = value
        v = arm.solver.validate(bad, None, floor_only)
        assert v.status is IkStatus.JOINT_LIMITS, (joint, value, v)


def test_validation_rejects_self_collision(arm, floor_only):
    q = np.array([0.05, 0.0, 1.5, 0.0, 0.0, 0.0])  # upper arm hanging into the base
    v = arm.solver.validate(q, None, floor_only)
    assert v.status is IkStatus.SELF_COLLISION and "base_link" in v.closest["self"]
    folded = np.array([0.05, 0.0, 1.2, 1.5, 0.0, 0.0])  # forearm folded back down into the base
    v = arm.solver.validate(folded, None, floor_only)
    assert v.status is IkStatus.SELF_COLLISION and v.clearance["self"] < arm.solver.config.self_clearance


def test_validation_rejects_table_contact_with_clearance(arm):
    table = make_table(Pose2D(0.95, 0.0, math.pi / 2))  # near edge 0.55 m ahead, top at 0.625 m
    obs = make_obstacles(table, Pose2D(0.0, 0.0, 0.0))
    # the TCP inside the table top: no valid solution, and the reason says why
    r = arm.solver.solve(GripperTarget.from_angles((0.60, 0.0, 0.60), 0.0, 0.0), obs)
    assert not r.ok and r.status is IkStatus.TABLE_COLLISION
    # just above the top: valid with a top-down approach but not closer than the clearance
    above = GripperTarget.from_angles((0.65, 0.0, 0.625 + 0.06), 0.0, math.pi / 2)
    ok = arm.solver.solve(above, obs)
    assert ok.ok and ok.validation.clearance["table"] >= arm.solver.config.table_clearance
    low = GripperTarget.from_angles((0.65, 0.0, 0.625 + 0.04 + 0.01), 0.0, math.pi / 2)  # pad tips 1 cm above
    r = arm.solver.solve(low, obs)
    assert not r.ok and r.status is IkStatus.TABLE_COLLISION


def test_validation_rejects_the_floor(arm, floor_only):
    r = arm.solver.solve(GripperTarget.from_angles((0.6, 0.0, 0.03), 0.0, math.pi / 2), floor_only)
    assert not r.ok and r.status in (IkStatus.FLOOR_COLLISION, IkStatus.OUT_OF_REACH, IkStatus.SELF_COLLISION)


def test_pinned_lift_and_elbow(arm, floor_only):
    target = GripperTarget.from_angles((0.6, 0.0, 0.7), 0.0, 0.0)
    r = arm.solver.solve(target, floor_only, lift_range=(0.25, 0.25), elbow=1)
    assert r.ok and r.joints[0] == pytest.approx(0.25) and r.joints[3] > 0
    down = arm.solver.solve(target, floor_only, lift_range=(0.25, 0.25), elbow=-1)
    assert not down.ok or down.joints[3] < 0


def test_validated_solve_is_fast(arm, floor_only):
    """Loose regression bound; time_ik.py measures properly (target: median <= 20 ms)."""
    targets = [_target_of(arm, q) for q in _random_valid_configurations(arm, floor_only, 30, seed=8)]
    times = []
    for t in targets:
        start = time.perf_counter()
        arm.solver.solve(t, floor_only)
        times.append(time.perf_counter() - start)
    assert float(np.median(times)) < 0.060


def test_polish_absorbs_a_urdf_that_is_not_quite_planar(urdf_text):
    from arm_control.core.arm import make_arm
    bent = urdf_text.replace('<joint name="wrist_roll_joint" type="revolute">\n    <parent link="wrist_link"/>'
                             '<child link="gripper_base_link"/>\n    <origin xyz="0.05 0 0"',
                             '<joint name="wrist_roll_joint" type="revolute">\n    <parent link="wrist_link"/>'
                             '<child link="gripper_base_link"/>\n    <origin xyz="0.05 0.004 0"')
    assert bent != urdf_text
    arm = make_arm(bent)
    obstacles = make_obstacles(None, None)
    target = GripperTarget.from_angles((0.6, 0.05, 0.7), math.atan2(0.05, 0.46), 0.0)
    r = arm.solver.solve(target, obstacles)
    assert r.ok, r.reason
    assert r.validation.position_error < 1e-4  # the analytic seed alone is 4 mm off
    assert r.validation.orientation_error < math.radians(2.0)
