"""The scripted /cmd_vel driver of ``test_two_hosts.py`` as a process of its own, so that it
can run in the second network namespace (``ip netns exec B python two_hosts_drive.py``).

It takes part in the bridge's lockstep as :data:`~navgrasp_eval.harness.DRIVER`, like the
in-process driver of the other system tests, and publishes
:data:`~navgrasp_eval.drive_scripts.MIXED` (or the segments given as JSON). It waits for
the bridge to subscribe to its /cmd_vel before joining, so no command is lost, and runs
until SIGINT/SIGTERM; then it prints one JSON line (the instants it handled, the first and
last stamp in ns) and exits 0. ROS arguments (``--ros-args ...``) are ignored.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
from typing import List, Optional, Sequence

from navgrasp_common.lockstep import LockstepParticipant
from rclpy.utilities import remove_ros_args
from navgrasp_eval.drive_scripts import MIXED, cmd_vel_driver
from navgrasp_eval.harness import DRIVER, ros_node, spin_until

MATCH_TIMEOUT_S = 30.0  # wall s for the bridge to subscribe to /cmd_vel


def main(argv: Optional[Sequence[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--segments", type=json.loads, default=MIXED,
                        help="JSON list of [t_start, t_end, v, omega] (sim s, m/s, rad/s)")
    opts = parser.parse_args(remove_ros_args(sys.argv)[1:] if argv is None else argv)
    stamps: List[int] = []
    stop = []
    with ros_node(DRIVER) as (node, executor):
        for sig in (signal.SIGINT, signal.SIGTERM):  # after rclpy.init: ours, not rclpy's
            signal.signal(sig, lambda *_: stop.append(True))
        drive = cmd_vel_driver(node, [tuple(s) for s in opts.segments])
        cmd_vel = next(p for p in node.publishers if p.topic_name == "/cmd_vel")
        spin_until(executor, lambda: stop or cmd_vel.get_subscription_count() > 0, MATCH_TIMEOUT_S,
                   what="the bridge to subscribe to /cmd_vel")

        def on_instant(stamp_ns: int) -> None:
            stamps.append(stamp_ns)
            drive(stamp_ns)

        LockstepParticipant(node, on_instant)
        while not stop:
            executor.spin_once(timeout_sec=0.05)
    print(json.dumps({"instants": len(stamps), "first_ns": stamps[0] if stamps else None,
                      "last_ns": stamps[-1] if stamps else None}), flush=True)


if __name__ == "__main__":
    main()
