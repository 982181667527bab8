"""The particle filter while the base is held against a wall: real bridge and filter
processes over DDS, in lockstep.

The base is spawned square to a wall and driven into it at 0.3 m/s; its front wheels
climb the wall (it bounces, then stands 10 degrees nose-up) and for about three seconds
its wheels turn while it stands still. Before the filter knew free space and
stalls, its estimate ran on through the wall (1.3-1.6 m outside the room in the
localization benchmark's wall drive). Now it must stay within a few centimetres of the
truth and inside the room.
"""
import math

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from localization.core.localizer import wheel_velocity
from localization.parameters import PARAMS
from navgrasp_common.core.pose import yaw_of_quaternion
from navgrasp_common.stamps import ns_of
from navgrasp_eval.drive_scripts import WALL_PRESS, WALL_PRESS_GAP, cmd_vel_driver
from navgrasp_eval.harness import DRIVER, RELIABLE, bridge, ros_node, run_lockstep
from regression import start_filter
from navgrasp_common.core.world_gen import ROBOT_HALF_LENGTH, ROOM_HALF, generate_world

SEED = 13
SPAWN = (ROOM_HALF - ROBOT_HALF_LENGTH - WALL_PRESS_GAP, 1.0, 0.0)  # facing the +x wall
DURATION = 10.0
ERROR_MAX = 0.06  # m, estimate vs truth at every pose (the worst is the bounce at the impact)
HELD_FROM, HELD_TO = 4.0, 6.5  # sim s: the base is against the wall, the wheels turning
HELD_ERROR_MAX = 0.015  # m, while held: the base stands 10 degrees nose-up on the wall, its scan levelled


def test_spawn_is_clear_and_square_to_the_wall():
    spec = generate_world(SEED)
    for cube in spec.cubes:
        assert math.hypot(cube.pose.x - SPAWN[0], cube.pose.y - SPAWN[1]) > 1.0, cube
    assert math.hypot(spec.table.x - SPAWN[0], spec.table.y - SPAWN[1]) > 1.5


def test_estimate_stays_with_the_base_held_against_a_wall():
    pf = start_filter(initial_pose=list(SPAWN))
    truth, poses, wheels = {}, [], []
    try:
        with ros_node() as (node, executor), bridge(
                seed=SEED, duration_s=DURATION, camera_rate_hz=1.0, ground_truth_rate_hz=100.0,
                spawn_x=SPAWN[0], spawn_y=SPAWN[1], spawn_yaw=SPAWN[2],
                lockstep_participants=[DRIVER, "particle_filter"]) as proc:
            def on_truth(m):
                q = m.pose.pose.orientation
                truth[ns_of(m.header.stamp)] = (m.pose.pose.position.x, m.pose.pose.position.y,
                                                yaw_of_quaternion(q.x, q.y, q.z, q.w))

            def on_pose(m):
                q = m.pose.pose.orientation
                poses.append((ns_of(m.header.stamp), m.pose.pose.position.x, m.pose.pose.position.y,
                              yaw_of_quaternion(q.x, q.y, q.z, q.w)))

            def on_joints(m):
                rates = [m.velocity[list(m.name).index(n)] for n in ("FL", "FR", "BL", "BR")]
                wheels.append((ns_of(m.header.stamp), wheel_velocity(rates, 0.1, 0.45)[0]))

            subs = [node.create_subscription(Odometry, "/ground_truth/odom", on_truth, RELIABLE),
                    node.create_subscription(PoseWithCovarianceStamped, "/localization/pose", on_pose, RELIABLE),
                    node.create_subscription(JointState, "/joint_states", on_joints, RELIABLE)]
            run_lockstep(node, executor, proc, cmd_vel_driver(node, WALL_PRESS), matched=subs)
            executor.spin_once(timeout_sec=0.2)
    finally:
        code = pf.stop(20.0)
    log = pf.log()
    assert code == 0, f"particle_filter_node exited with {code}\n{log[-3000:]}"
    assert len(poses) >= DURATION * 20 - 2

    # the drive really held the base against the wall with its wheels turning
    held = np.array([p for t, p in sorted(truth.items()) if HELD_FROM * 1e9 <= t <= HELD_TO * 1e9])
    assert np.ptp(held[:, 0]) < 0.01 and np.all(held[:, 0] > ROOM_HALF - ROBOT_HALF_LENGTH - 0.02), held[[0, -1]]
    turning = [v for t, v in wheels if HELD_FROM * 1e9 <= t <= HELD_TO * 1e9]
    assert min(turning) > 0.25, min(turning)

    errors, held_errors = [], []
    front = PARAMS.defaults()["footprint_front"]
    for t, x, y, yaw in poses:
        if t in truth:
            tx, ty, tyaw = truth[t]
            errors.append(math.hypot(x - tx, y - ty))
            if HELD_FROM * 1e9 <= t <= HELD_TO * 1e9:
                held_errors.append(errors[-1])
            assert abs(math.atan2(math.sin(yaw - tyaw), math.cos(yaw - tyaw))) < math.radians(1.0)
        assert x + front <= ROOM_HALF + 0.02, f"estimate in the wall at {t / 1e9:.2f} s: x = {x:.3f}"
    assert len(errors) >= len(poses) - 2
    assert max(errors) < ERROR_MAX, f"max error {100 * max(errors):.1f} cm"
    assert len(held_errors) >= 45 and max(held_errors) < HELD_ERROR_MAX, f"held: {100 * max(held_errors):.1f} cm"
    assert "wheel travel not trusted" in log  # the stall was detected, not only cut off by the wall
