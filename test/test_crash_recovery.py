"""Crash recovery in lockstep (issue 16, defect 7): real bridge and filter processes over DDS.

The particle filter is killed with SIGKILL in the middle of a lockstep drive and started
again, as the mission's supervisor does. Before, the bridge went FATAL after
lockstep_timeout_s, or (a restart within the timeout) the new filter rejoined without a
word and started again at (0, 0, 0), 1.3-1.5 m off. Now the bridge pauses while the filter
is gone (and says so), steps on when it is back, and the new filter resumes from the last
pose the old one published (its resume file): within 5 cm of the truth at every pose.
Two restarts: at once (the graph still lists the dead filter: the bridge sees a new ack
publisher) and only once the bridge has seen the filter leave the graph (the 4 s lease).
And the two ways it still ends loudly (exit 3): a participant gone for longer than the
respawn window, and one present in the graph that stops acking (slow, not gone: the ack
timeout applies as before).
"""
import math
import os
import signal
import tempfile

import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry

from navgrasp_common.core.pose import yaw_of_quaternion
from navgrasp_common.stamps import ns_of
from navgrasp_eval.drive_scripts import MIXED, cmd_vel_driver
from navgrasp_common.lockstep import LockstepParticipant
from navgrasp_eval.harness import DRIVER, RELIABLE, bridge, ros_node, run_lockstep, spin_until
from regression import start_filter

SEED = 3
DURATION = 9.0  # sim s: the MIXED drive (straight 1-3 s, turn 3-5 s, arc 5-7 s), then at rest
KILL_AT_S = 2.5  # sim s: driving straight at 0.3 m/s
ERROR_MAX = 0.05  # m, every pose of the restarted filter vs the truth


@pytest.mark.parametrize("restart", ["at_once", "after_it_left"])
def test_a_killed_filter_is_waited_for_and_resumes_near_its_last_pose(restart):
    resume = tempfile.mktemp(prefix="pf_resume_", suffix=".json")
    params = dict(resume_path=resume, warn_throttle_s=0.0)
    filters = [start_filter(**params)]
    truth, poses = {}, []  # stamp -> (x, y); (stamp, x, y, yaw, which filter)
    killed = {}
    try:
        with ros_node() as (node, executor), bridge(
                seed=SEED, duration_s=DURATION, camera_rate_hz=1.0, ground_truth_rate_hz=100.0,
                lockstep_participants=[DRIVER, "particle_filter"],
                lockstep_followers=["particle_filter"]) as proc:
            drive = cmd_vel_driver(node, MIXED)

            def on_instant(stamp_ns):
                drive(stamp_ns)
                if not killed and stamp_ns >= KILL_AT_S * 1e9:
                    os.kill(filters[0].pid, signal.SIGKILL)
                    killed["at_ns"] = stamp_ns
                    killed["last_pose_ns"] = poses[-1][0] if poses else None
                    if restart == "at_once":
                        filters.append(start_filter(**params))  # the supervisor's restart

            def restart_once_left():  # between callbacks: start the new filter once the bridge saw it go
                if killed and len(filters) == 1 and "'particle_filter' left the graph" in proc.log():
                    filters.append(start_filter(**params))
                return False

            def on_truth(m):
                truth[ns_of(m.header.stamp)] = (m.pose.pose.position.x, m.pose.pose.position.y)

            def on_pose(m):
                q = m.pose.pose.orientation
                poses.append((ns_of(m.header.stamp), m.pose.pose.position.x, m.pose.pose.position.y,
                              yaw_of_quaternion(q.x, q.y, q.z, q.w), len(filters)))

            subs = [node.create_subscription(Odometry, "/ground_truth/odom", on_truth, RELIABLE),
                    node.create_subscription(PoseWithCovarianceStamped, "/localization/pose", on_pose, RELIABLE)]
            run_lockstep(node, executor, proc, on_instant, matched=subs, until=restart_once_left)
            executor.spin_once(timeout_sec=0.2)
            bridge_log = proc.log()
    finally:
        codes = [f.stop(20.0) for f in filters]
        if os.path.exists(resume):
            os.remove(resume)
    assert killed and codes[0] == -signal.SIGKILL and len(filters) == 2
    new_log = filters[1].log()
    assert codes[1] == 0, f"restarted filter exited with {codes[1]}\n{new_log[-3000:]}"
    # the bridge paused for the filter (it left the graph, or a new one replaced it) and went on
    if restart == "after_it_left":
        assert "participant 'particle_filter' left the graph" in bridge_log, bridge_log[-3000:]
        assert "participant 'particle_filter' back after" in bridge_log, bridge_log[-3000:]
    else:
        assert ("participant 'particle_filter' left the graph" in bridge_log
                or "participant 'particle_filter' restarted" in bridge_log), bridge_log[-3000:]
    assert "lockstep resumed at" in bridge_log and "FATAL" not in bridge_log, bridge_log[-3000:]
    # the new filter started from the last pose the old one published
    assert "resuming from the last pose published before a restart" in new_log, new_log[-3000:]

    after = [p for p in poses if p[4] == 2]
    assert len(after) >= (DURATION - KILL_AT_S - 1.0) * 20, len(after)
    errors = [(t, math.hypot(x - truth[t][0], y - truth[t][1])) for t, x, y, _, _ in after if t in truth]
    assert len(errors) >= len(after) - 2
    worst_t, worst = max(errors, key=lambda e: e[1])
    first_t, first = errors[0]
    print(f"killed at t={killed['at_ns'] / 1e9:.2f} s (last pose t={killed['last_pose_ns'] / 1e9:.2f} s); "
          f"restarted filter's first pose t={first_t / 1e9:.2f} s, error {100 * first:.1f} cm; "
          f"worst {100 * worst:.1f} cm at t={worst_t / 1e9:.2f} s; {len(after)} poses after the restart")
    assert worst < ERROR_MAX, f"error {100 * worst:.1f} cm at t={worst_t / 1e9:.2f} s"


def run_until_the_bridge_exits(node, executor, proc, on_instant=None):
    """Take part as the driver until the bridge exits by itself; its exit code and log."""
    drive = cmd_vel_driver(node, MIXED)

    def instant(ns):
        drive(ns)
        return on_instant(ns) if on_instant else None

    LockstepParticipant(node, instant)
    spin_until(executor, lambda: not proc.alive(), 240.0, proc, "the bridge to exit")
    return proc.proc.returncode, proc.log()


def test_a_participant_gone_past_the_respawn_window_stops_the_bridge():
    pf = start_filter()
    with ros_node() as (node, executor), bridge(
            seed=SEED, duration_s=DURATION, camera_rate_hz=1.0, lockstep_respawn_window_s=2.0,
            lockstep_participants=[DRIVER, "particle_filter"], lockstep_followers=["particle_filter"]) as proc:
        def kill_once(ns):
            if ns >= KILL_AT_S * 1e9 and pf.alive():
                os.kill(pf.pid, signal.SIGKILL)
        code, log = run_until_the_bridge_exits(node, executor, proc, kill_once)
    pf.stop(5.0)
    assert code == 3, log[-3000:]
    assert "participant 'particle_filter' left the graph" in log, log[-3000:]
    assert "['particle_filter'] left the graph and did not come back within lockstep_respawn_window_s (2 s)" in log


def test_a_participant_present_but_silent_still_times_out():
    with ros_node() as (node, executor), bridge(
            seed=SEED, duration_s=DURATION, camera_rate_hz=1.0, lockstep_timeout_s=2.0,
            lockstep_participants=[DRIVER]) as proc:
        stuck = int(KILL_AT_S * 1e9)
        code, log = run_until_the_bridge_exits(node, executor, proc, lambda ns: min(ns, stuck))
    assert code == 3, log[-3000:]
    assert f"from ['{DRIVER}'] within 2.0 s" in log and "left the graph" not in log, log[-3000:]
