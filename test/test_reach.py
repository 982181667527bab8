"""Reach: from the approach pose beside the long edge nearest the cylinder, the gripper
reaches every spot where the cylinder can spawn (IK in its own DIRECT client)."""
import numpy as np
import pytest

from grasp_kinematics import POSITION_TOLERANCE, grasp_waypoints
from sim_bridge.core.sim import Simulation
from navgrasp_common.core.world_gen import (TARGET_OFFSET_RANGE, Pose2D, WorldSpec, approach_pose,
                                       generate_world, table_to_world)

GRID = 7  # per axis, over the whole spawn rectangle (edges included)


@pytest.fixture(scope="module")
def sim():
    s = Simulation()
    yield s
    s.close()


@pytest.mark.parametrize("table_yaw", [0.0, 2.2])
def test_every_spawn_spot_is_reachable(sim, table_yaw):
    base = generate_world(1)
    table = Pose2D(0.5, -0.3, table_yaw)
    failures = []
    for dx in np.linspace(-TARGET_OFFSET_RANGE[0], TARGET_OFFSET_RANGE[0], GRID):
        for dy in np.linspace(-TARGET_OFFSET_RANGE[1], TARGET_OFFSET_RANGE[1], GRID):
            spec = WorldSpec(seed=1, table=table, target_offset=(dx, dy), cubes=[],
                             approach=approach_pose(table, (dx, dy)))
            sim.build(spec, spawn=spec.approach)
            x, y = table_to_world(table, dx, dy)
            for name, res in grasp_waypoints(sim, (x, y, spec.target_z)).items():
                ok = (res.position_error < POSITION_TOLERANCE and res.within_limits
                      and not res.self_collision and not res.table_contact)
                if not ok:
                    failures.append((round(dx, 2), round(dy, 2), name, round(res.position_error, 4),
                                     res.within_limits, res.self_collision, res.table_contact))
    assert base.cubes, "world generator sanity"
    assert not failures, f"{len(failures)} unreachable (dx, dy, waypoint, err, limits, self, table): {failures[:8]}"
