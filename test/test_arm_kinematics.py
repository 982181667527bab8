"""arm_control's kinematics, IK and collision model against pybullet (the independent check).

- The package's fixture URDF equals what the simulator publishes (``build_urdf()``).
- Forward kinematics equals pybullet's link states for random configurations (1e-6).
- Validated IK solutions, set as the robot's joints in pybullet, put the TCP within 5 mm.
- Clearance verdicts agree with pybullet's distance queries (self and table) on sampled
  configurations: arm_control's clearances are lower bounds, so a pybullet distance below
  the required clearance where arm_control says "clear" (a false clear) is a defect; the
  other way round (a false collision) only costs margin, and its rate is reported.
"""
import math
import pathlib
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "ros_ws" / "src" / "arm_control"))

from arm_control.core.arm import make_arm  # noqa: E402
from arm_control.core.collision import SELF, TABLE  # noqa: E402
from arm_control.core.frames import base_to_map_matrix, map_to_base_point  # noqa: E402
from arm_control.core.ik import GripperTarget  # noqa: E402
from navgrasp_common.core.pose import Pose2D, quaternion_of_yaw  # noqa: E402
from sim_bridge.core import robot_model as rm  # noqa: E402
from sim_bridge.core.sim import Simulation  # noqa: E402
from navgrasp_common.core.world_gen import generate_world  # noqa: E402

FIXTURE = ROOT / "ros_ws" / "src" / "arm_control" / "test" / "data" / "robot.urdf"
FK_TOLERANCE = 1e-6  # m and rotation-matrix entries
TCP_TOLERANCE = 0.005  # m
PYBULLET_SLACK = 1e-4  # m, pybullet's own distance accuracy for boxes
SAMPLES = 400  # configurations compared for collisions
MAX_FALSE_COLLISION_RATE = 0.15  # conservative verdicts allowed (margin lost, never safety)


@pytest.fixture(scope="module")
def arm():
    return make_arm(FIXTURE.read_text())


@pytest.fixture(scope="module")
def kin():
    sim = Simulation()
    spec = generate_world(4)
    sim.build(spec, spawn=spec.approach)
    yield sim, spec
    sim.close()


def _set(sim, q, fingers=0.0):
    for name, v in zip(rm.TRAJECTORY_JOINTS, q):
        sim.client.resetJointState(sim.robot_id, sim.joint_index[name], float(v))
    for name in rm.FINGER_JOINTS:
        sim.client.resetJointState(sim.robot_id, sim.joint_index[name], float(fingers))


def _base(sim) -> Pose2D:
    pos, quat = sim.base_pose()
    return Pose2D(float(pos[0]), float(pos[1]), math.atan2(2 * (quat[3] * quat[2] + quat[0] * quat[1]),
                                                           1 - 2 * (quat[1] ** 2 + quat[2] ** 2)))


def test_fixture_urdf_is_what_the_simulator_publishes():
    assert FIXTURE.read_text() == rm.build_urdf()


def test_fk_equals_pybullet(arm, kin):
    sim, _ = kin
    rng = np.random.default_rng(21)
    chain = arm.chain
    worst = 0.0
    for _ in range(40):
        yaw = float(rng.uniform(-math.pi, math.pi))
        base = Pose2D(float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), yaw)
        sim.place_base((base.x, base.y, 0.0), quaternion_of_yaw(yaw))
        q = rng.uniform(chain.limits.lower, chain.limits.upper)
        fingers = float(rng.uniform(0.0, 0.04))
        _set(sim, q, fingers)
        frames = chain.link_frames(q, {n: fingers for n in chain.finger_joints})
        T_map_base = base_to_map_matrix(base)
        for link in chain.links:
            pos, quat = sim.link_pose(link)
            R = np.array(sim.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
            T = T_map_base @ frames[link]
            worst = max(worst, float(np.abs(T[:3, 3] - pos).max()), float(np.abs(T[:3, :3] - R).max()))
    assert worst <= FK_TOLERANCE, f"FK differs from pybullet by {worst:.2e}"


def test_validated_ik_puts_the_tcp_there_in_pybullet(arm, kin):
    sim, spec = kin
    sim.place_base((spec.approach.x, spec.approach.y, 0.0), quaternion_of_yaw(spec.approach.yaw))
    base = _base(sim)
    obstacles = arm.planner.obstacles(base, spec.semantic_map().table, None)
    rng = np.random.default_rng(22)
    solved = tried = 0
    worst = 0.0
    while tried < 200:
        q = rng.uniform(arm.chain.limits.lower, arm.chain.limits.upper)
        if not arm.solver.validate(q, None, obstacles).ok:
            continue
        tried += 1
        T = arm.chain.tcp_pose(q)
        result = arm.solver.solve(GripperTarget(T[:3, 3], T[:3, 0], T[:3, 1]), obstacles)
        if not result.ok:
            continue
        solved += 1
        _set(sim, result.joints)
        tcp, _ = sim.link_pose(rm.TCP_LINK)
        worst = max(worst, float(np.linalg.norm(map_to_base_point(base, tcp) - T[:3, 3])))
    print(f"\nIK: {solved}/{tried} reachable targets solved and validated; worst TCP error in pybullet "
          f"{worst * 1000:.3f} mm")
    assert solved >= 0.97 * tried
    assert worst <= TCP_TOLERANCE


def _pybullet_clearances(sim, moving_ids, cap):
    """(self, table) least distances (m, capped) pybullet reports for the moving links."""
    c, rid = sim.client, sim.robot_id
    parent = {j: c.getJointInfo(rid, j)[16] for j in range(c.getNumJoints(rid))}
    c.performCollisionDetection()
    self_d = cap
    for cp in c.getClosestPoints(rid, rid, cap):
        a, b = cp[3], cp[4]
        if a == b or parent.get(a) == b or parent.get(b) == a:
            continue
        if a not in moving_ids and b not in moving_ids:
            continue
        self_d = min(self_d, cp[8])
    table_d = cap
    for cp in c.getClosestPoints(rid, sim.table_id, cap):
        if cp[3] in moving_ids:
            table_d = min(table_d, cp[8])
    return self_d, table_d


def test_collision_verdicts_agree_with_pybullet(arm, kin):
    sim, spec = kin
    sim.place_base((spec.approach.x, spec.approach.y, 0.0), quaternion_of_yaw(spec.approach.yaw))
    base = _base(sim)
    table = spec.semantic_map().table
    obstacles = arm.planner.obstacles(base, table, None)
    moving_ids = {sim.link_index[n] for n in arm.chain.moving_links}
    cap = arm.solver.checker.config.cap
    cfg = arm.solver.config
    rng = np.random.default_rng(23)
    # a mix: random configurations, and the arm reaching over and into the table
    x, y = spec.target_xy
    centre = map_to_base_point(base, (x, y, spec.target_z))
    Q = [rng.uniform(arm.chain.limits.lower, arm.chain.limits.upper) for _ in range(SAMPLES // 2)]
    while len(Q) < SAMPLES:
        goal = centre + rng.uniform((-0.3, -0.4, -0.12), (0.3, 0.4, 0.15))
        r = arm.solver.solve(GripperTarget.from_angles(goal, math.atan2(goal[1], goal[0] - 0.14),
                                                       float(rng.uniform(0, math.pi / 2))), obstacles)
        if r.joints is not None:
            Q.append(r.joints + rng.normal(0.0, 0.03, 6))
    Q = np.clip(np.array(Q), arm.chain.limits.lower, arm.chain.limits.upper)
    mine = arm.solver.checker.clearances(Q, obstacles, arm.chain.finger_positions_for(cfg.finger_opening))
    counts = {SELF: [0, 0, 0], TABLE: [0, 0, 0]}  # agree, false clear, false collision
    false_clears = []
    contacts = {SELF: 0, TABLE: 0}
    for k, q in enumerate(Q):
        _set(sim, q)
        theirs = dict(zip((SELF, TABLE), _pybullet_clearances(sim, moving_ids, cap)))
        for cat in (SELF, TABLE):
            need = cfg.required(cat)
            mine_clear = mine.of(cat)[k] >= need
            their_clear = theirs[cat] >= need - PYBULLET_SLACK
            contacts[cat] += theirs[cat] <= 0.0
            if mine_clear == their_clear:
                counts[cat][0] += 1
            elif mine_clear:
                counts[cat][1] += 1
                false_clears.append((cat, k, float(mine.of(cat)[k]), float(theirs[cat]), mine.closest[cat][k]))
            else:
                counts[cat][2] += 1
    report = {cat: f"agree {c[0] / len(Q):.1%}, false clear {c[1]}, false collision {c[2] / len(Q):.1%} "
                   f"({contacts[cat]} pybullet contacts)" for cat, c in counts.items()}
    print(f"\ncollision verdicts vs pybullet over {len(Q)} configurations: {report}")
    assert not false_clears, f"false clears (a defect): {false_clears[:5]}; {report}"
    for cat, c in counts.items():
        assert c[2] / len(Q) <= MAX_FALSE_COLLISION_RATE, report


def test_clearance_is_a_lower_bound_of_pybullets_distance(arm, kin):
    """Where both report a clearance below the cap, arm_control's is never larger."""
    sim, spec = kin
    base = _base(sim)
    obstacles = arm.planner.obstacles(base, spec.semantic_map().table, None)
    moving_ids = {sim.link_index[n] for n in arm.chain.moving_links}
    cap = arm.solver.checker.config.cap
    rng = np.random.default_rng(24)
    Q = rng.uniform(arm.chain.limits.lower, arm.chain.limits.upper, (150, 6))
    mine = arm.solver.checker.clearances(Q, obstacles, arm.chain.finger_positions_for(0.11))
    worst = -math.inf
    for k, q in enumerate(Q):
        _set(sim, q)
        self_d, table_d = _pybullet_clearances(sim, moving_ids, cap)
        if mine.of(TABLE)[k] < cap:
            worst = max(worst, float(mine.of(TABLE)[k] - max(table_d, 0.0)))
        if mine.of(SELF)[k] < cap:
            worst = max(worst, float(mine.of(SELF)[k] - max(self_d, 0.0)))
    assert worst <= PYBULLET_SLACK, f"arm_control's clearance exceeds pybullet's by {worst * 1000:.2f} mm"
