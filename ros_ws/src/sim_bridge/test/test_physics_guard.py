"""Issue 16 defect 1: a huge but finite /cmd_vel is scaled to the base's limits, and a
non-finite physics state is detected (the bridge stops on it instead of publishing NaN)."""

import pytest

from sim_bridge.core.commands import check_twist
from sim_bridge.core.sim import Simulation
from navgrasp_common.core.world_gen import Pose2D, WorldSpec

MAX_V, MAX_W = 1.2, 5.33


def test_a_twist_within_the_limits_is_unchanged():
    assert check_twist(0.3, -0.5, MAX_V, MAX_W) == (0.3, -0.5, "")
    assert check_twist(MAX_V, 0.0, MAX_V, MAX_W) == (MAX_V, 0.0, "")


@pytest.mark.parametrize("v, w", [(1e308, 0.0), (0.0, 1e308), (-1e308, 1e308), (3.0, 2.0), (1e9, 0.0)])
def test_a_twist_beyond_the_limits_is_scaled_with_its_curvature_and_said(v, w):
    v2, w2, note = check_twist(v, w, MAX_V, MAX_W)
    assert abs(v2) <= MAX_V * (1 + 1e-12) and abs(w2) <= MAX_W * (1 + 1e-12)
    assert max(abs(v2) / MAX_V, abs(w2) / MAX_W) == pytest.approx(1.0)
    if v and w:
        assert w2 / v2 == pytest.approx(w / v)
    assert "beyond the base's limits" in note and "scaled by" in note


@pytest.fixture(scope="module")
def sim():
    s = Simulation()
    s.build(WorldSpec(seed=4, table=Pose2D(-3.5, -3.5, 0.0), target_offset=(0.0, 0.0), cubes=[]))
    yield s
    s.close()


def test_the_clamped_command_keeps_the_physics_finite_and_the_raw_one_is_detected(sim):
    drive = sim.drive
    v, w, _ = check_twist(0.0, 1e308, drive.max_speed, drive.max_turn_rate)
    sim.set_base_velocity(v, w)
    sim.step(48)
    assert sim.state_problem() is None
    assert abs(sim.base_twist()[1][2]) > 0.5  # it turns, at its limit
    sim.set_base_velocity(0.0, 1e308)  # unchecked: inf x 0 = NaN wheel rates
    sim.step(2)
    problem = sim.state_problem()
    assert problem is not None and "not finite" in problem and "\n" not in problem
