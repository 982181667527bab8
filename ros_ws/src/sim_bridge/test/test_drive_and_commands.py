import pytest

from sim_bridge.core.commands import CommandError, check_opening, check_twist, parse_trajectory
from sim_bridge.core.drive import DiffDrive
from sim_bridge.core.lockstep import control_instant_step, rate_divisor
from sim_bridge.core.robot_model import DEFAULT_GEOMETRY, TRAJECTORY_JOINTS

LIMITS = {n: DEFAULT_GEOMETRY.joint_limits()[n] for n in TRAJECTORY_JOINTS}


def test_wheel_rates_round_trip_and_limit_keeps_curvature():
    d = DiffDrive(0.1, 0.45, 12.0)
    left, right = d.wheel_rates(0.3, 0.5)
    assert d.body_velocity(left, right) == pytest.approx((0.3, 0.5))
    left, right = d.wheel_rates(3.0, 2.0)  # far beyond the wheel limit
    assert max(abs(left), abs(right)) == pytest.approx(12.0)
    v, w = d.body_velocity(left, right)
    assert w / v == pytest.approx(2.0 / 3.0)


def test_bad_twist_and_gripper_values_are_rejected():
    with pytest.raises(CommandError):
        check_twist(float("nan"), 0.0, 1.2, 5.33)
    with pytest.raises(CommandError):
        check_twist(0.0, float("inf"), 1.2, 5.33)
    lo, hi = DEFAULT_GEOMETRY.opening_range
    assert check_opening((lo + hi) / 2, (lo, hi)) == (lo + hi) / 2
    for bad in (float("nan"), hi + 0.01, lo - 0.01):
        with pytest.raises(CommandError):
            check_opening(bad, (lo, hi))


@pytest.mark.parametrize("names, points, why", [
    ([], [([], 1.0)], "no joint names"),
    (["tail_joint"], [([0.0], 1.0)], "unknown joints"),
    (["elbow_joint", "elbow_joint"], [([0.0, 0.0], 1.0)], "repeats"),
    (["elbow_joint"], [], "no points"),
    (["elbow_joint"], [([0.0, 1.0], 1.0)], "2 positions for 1 joints"),
    (["elbow_joint"], [([float("nan")], 1.0)], "not finite"),
    (["elbow_joint"], [([9.0], 1.0)], "outside"),
    (["elbow_joint"], [([0.1], 1.0), ([0.2], 0.5)], "not after"),
])
def test_bad_trajectories_are_rejected_with_a_reason(names, points, why):
    with pytest.raises(CommandError, match=why):
        parse_trajectory(names, points, LIMITS)


def test_trajectory_interpolates_from_the_start_pose():
    traj = parse_trajectory(["lift_joint", "elbow_joint"], [([0.2, 1.0], 2.0), ([0.4, 0.0], 3.0)], LIMITS)
    start = {"lift_joint": 0.0, "elbow_joint": 0.0}
    assert traj.sample(1.0, start) == pytest.approx({"lift_joint": 0.1, "elbow_joint": 0.5})
    assert traj.sample(2.5, start) == pytest.approx({"lift_joint": 0.3, "elbow_joint": 0.5})
    assert traj.sample(10.0, start) == pytest.approx({"lift_joint": 0.4, "elbow_joint": 0.0})


def test_rates_must_divide_the_control_rate():
    assert rate_divisor(100, 20) == 5
    with pytest.raises(ValueError):
        rate_divisor(100, 30)
    with pytest.raises(ValueError):
        rate_divisor(100, 0)
    steps = [control_instant_step(i, 240, 100) for i in range(6)]
    assert steps == [0, 3, 5, 8, 10, 12]  # ceil(2.4 i)
    assert control_instant_step(100, 240, 100) == 240


def test_commands_wait_for_their_instant_plus_the_latency():
    from sim_bridge.core.commands import CommandSchedule
    q = CommandSchedule(latency_ns=20)
    assert not q.push("cmd_vel", "a", stamp_ns=100)  # computed at 100, due at 120
    assert not q.push("cmd_vel", "b", stamp_ns=110)
    assert q.pop_due(110) == [] and len(q) == 2
    assert q.pop_due(125) == [("cmd_vel", "a")]  # the first instant at or after 120
    assert q.pop_due(133) == [("cmd_vel", "b")]
    # due 130 <= 133, an instant already stepped from: late, applied at the next step
    assert q.push("gripper", 0.05, stamp_ns=110) and q.late == 1
    assert not q.push("cmd_vel", "c", stamp_ns=114)  # due 134: still on time
    assert q.pop_due(141) == [("gripper", 0.05), ("cmd_vel", "c")]
    # stamp 0: as soon as possible, never late; the same instant keeps arrival order
    assert not q.push("cmd_vel", "x", stamp_ns=0)
    assert not q.push("trajectory", "y", stamp_ns=130)
    assert q.pop_due(150) == [("cmd_vel", "x"), ("trajectory", "y")]
    q.clear()
    assert not q.push("cmd_vel", "z", stamp_ns=10)  # after a reset nothing is late
    with pytest.raises(ValueError):
        CommandSchedule(-1)
