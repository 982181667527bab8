"""The referee's judgement on synthetic ground truth."""
import math

from navgrasp_eval.referee_core import Referee, RefereeConfig

NS = 1_000_000_000
UP = (0.0, 0.0, 0.0, 1.0)
Z0 = 0.685


def feed(ref, t0, t1, z, tcp_offset=(0.0, 0.0, 0.03), drift=0.0, dt=0.1):
    """Cylinder at height z (map x, y = 0), TCP at the given offset from its centre; the
    cylinder drifts ``drift`` m/s along x relative to the TCP."""
    t = t0
    while t <= t1 + 1e-9:
        c = (drift * (t - t0), 0.0, z)
        tcp = (tcp_offset[0], tcp_offset[1], z + tcp_offset[2])  # the TCP stays put; the cylinder drifts
        ref.sample(int(round(t * NS)), c, UP, tcp, UP)
        t += dt


def test_a_lifted_held_cylinder_is_verified_after_the_hold_time():
    ref = Referee(RefereeConfig())
    feed(ref, 0.0, 1.0, Z0)  # on the table
    feed(ref, 1.1, 3.9, Z0 + 0.08)  # lifted, held 2.8 s: not yet
    assert not ref.verdict()["grasp"]
    feed(ref, 4.0, 4.2, Z0 + 0.08)
    v = ref.verdict()
    assert v["grasp"] and v["success"] and math.isclose(v["grasp_verified_s"], 4.1, abs_tol=0.051)
    assert math.isclose(v["lift_m"], 0.08, abs_tol=1e-9) and v["slip_m"] < 1e-9


def test_not_lifted_enough_or_not_between_the_pads_is_no_grasp():
    low = Referee(RefereeConfig())
    feed(low, 0.0, 0.5, Z0)
    feed(low, 0.6, 5.0, Z0 + 0.04)
    assert not low.verdict()["grasp"] and "no verified grasp" in low.verdict()["reasons"]
    beside = Referee(RefereeConfig())
    feed(beside, 0.0, 0.5, Z0)
    feed(beside, 0.6, 5.0, Z0 + 0.08, tcp_offset=(0.05, 0.0, 0.0))  # the TCP outside the cylinder
    assert not beside.verdict()["grasp"]


def test_slip_starts_the_hold_over():
    ref = Referee(RefereeConfig())
    feed(ref, 0.0, 0.5, Z0)
    feed(ref, 0.6, 4.0, Z0 + 0.08, tcp_offset=(0.0, 0.0, 0.0), drift=0.005)  # 5 mm/s: 1 cm in 2 s
    assert not ref.verdict()["grasp"]


def test_place_effort_contacts_and_a_disputed_claim():
    ref = Referee(RefereeConfig(), ignore_joints=("FL",))
    feed(ref, 0.0, 0.5, Z0)
    feed(ref, 0.6, 4.0, Z0 + 0.08)
    feed(ref, 4.1, 5.0, Z0, tcp_offset=(0.0, 0.0, 0.1))  # back down, the gripper above it
    v = ref.verdict()
    assert v["grasp"] and v["placed"]
    ref.efforts(int(6 * NS), {"FL": 1.2, "shoulder_joint": 0.7})  # wheels are not judged
    assert ref.verdict()["success"] and ref.verdict()["max_effort_ratio"] == 0.7
    ref.efforts(int(7 * NS), {"elbow_joint": 1.0})
    v = ref.verdict()
    assert not v["success"] and v["effort_limit_s"] == 7.0 and v["max_effort_joint"] == "elbow_joint"
    other = Referee(RefereeConfig(), ignore_joints=("FL",))
    other.contacts(int(2 * NS), False, False, ["obstacle1"])
    other.contacts(int(3 * NS), True, False, [])
    other.cubes({"blue": (1.0, 1.0)})
    other.cubes({"blue": (1.0, 1.02)})
    other.fsm("success", True)
    v = other.verdict()
    assert v["table_contact_s"] == 3.0 and v["cube_contacts"] == ["obstacle1"]
    assert v["cubes_pushed_m"] == {"blue": 0.02}
    assert v["fsm_claim_disputed"] and not v["success"]
    assert "touched the table" in v["reasons"]


def test_the_referee_ignores_exactly_the_wheels_of_the_simulated_robot():
    from navgrasp_eval.parameters import REFEREE
    from sim_bridge.core.robot_model import WHEEL_JOINTS
    assert list(REFEREE["ignore_effort_joints"].default) == list(WHEEL_JOINTS)
