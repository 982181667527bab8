"""Keep one node running: restart it when it crashes, a bounded number of times.

``python -m navgrasp_common.supervise --name NAME --log FILE [--max-restarts N] [--kill-at T] -- CMD...``
runs ``CMD`` (a node executable with its ``--ros-args``) with its output appended to
``FILE``, and:

- forwards SIGINT and SIGTERM to it (a clean stop: the supervisor then exits with the
  node's code and does not restart it);
- when the node exits by itself with a non-zero code or a signal (a crash, kill -9),
  logs it on stdout and in ``FILE`` and starts it again, at most ``--max-restarts`` times
  (then it exits with the node's code); a node that exits 0 by itself is not restarted;
- ``--kill-at T`` (fault injection for tests and benchmarks): sends SIGKILL to the node
  once the simulation's ``/clock`` reaches T sim seconds (the supervisor listens to
  ``/clock`` only until then).

The restarted node resumes from what survives it (see each package README: the particle
filter and the FSM read their resume files; the planner and arm_control get the FSM's
goal again). The scripts use it for every autonomy node, never for the sim bridge or the
recorder, whose crash ends a run.
"""
from __future__ import annotations

import argparse
import logging
import signal
import subprocess
import sys
import time
from typing import List, Optional, Sequence

POLL_S = 0.1  # wall s between looks at the node's process

log = logging.getLogger("supervise")


def exit_text(code: int) -> str:
    """A Popen return code in words: 'code 3' or 'signal 9 (SIGKILL)'."""
    if code < 0:
        try:
            return f"signal {-code} ({signal.Signals(-code).name})"
        except ValueError:
            return f"signal {-code}"
    return f"code {code}"


class ClockWatch:
    """The latest /clock (sim s), in a ROS context of its own, until :meth:`close`."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock

        from . import qos
        from .node_support import use_fastdds_profile
        use_fastdds_profile()
        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(f"supervise_{name}", context=self.context)
        self.now_s = 0.0

        def on_clock(msg) -> None:
            self.now_s = max(self.now_s, msg.clock.sec + msg.clock.nanosec * 1e-9)

        self.node.create_subscription(Clock, "/clock", on_clock, qos.CLOCK)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin(self, timeout_s: float) -> None:
        self.executor.spin_once(timeout_sec=timeout_s)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


class Supervisor:
    """``cmd`` in a child process, restarted after a crash at most ``max_restarts`` times."""

    def __init__(self, name: str, cmd: Sequence[str], log_path: str, max_restarts: int,
                 kill_at_s: Optional[float] = None) -> None:
        if max_restarts < 0:
            raise ValueError(f"max_restarts must be >= 0, got {max_restarts}")
        self.name, self.cmd, self.log_path = name, list(cmd), log_path
        self.max_restarts = max_restarts
        self.kill_at_s = kill_at_s
        self.restarts = 0
        self.stopping: Optional[int] = None  # the signal that stops us
        self.proc: Optional[subprocess.Popen] = None
        self.inherited_sigint = signal.getsignal(signal.SIGINT)  # before main() installs ours

    def _note(self, text: str, level: int = logging.WARNING) -> None:
        log.log(level, f"[supervise] {self.name}: {text}")
        with open(self.log_path, "a", encoding="utf-8") as fh:
            fh.write(f"[supervise] {time.strftime('%H:%M:%S')} {text}\n")

    def _start(self) -> None:
        # the node gets SIGINT the way we got it: a shell's background job starts with it
        # ignored (rclpy's own handler then stops the node between callbacks), and our
        # handler would not survive the exec anyway
        ours = signal.getsignal(signal.SIGINT)
        if self.inherited_sigint == signal.SIG_IGN:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            with open(self.log_path, "a", encoding="utf-8") as out:
                self.proc = subprocess.Popen(self.cmd, stdout=out, stderr=subprocess.STDOUT)
        finally:
            signal.signal(signal.SIGINT, ours)
            if self.stopping is not None:  # a signal came while we started it: pass it on
                self.proc.send_signal(self.stopping)

    def on_signal(self, signum, _frame) -> None:
        self.stopping = signum
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signum)

    def run(self) -> int:
        """Until the node stops for good; its last exit code (as a shell would: 128 + signal)."""
        watch = ClockWatch(self.name) if self.kill_at_s is not None else None
        self._start()
        try:
            while True:
                if watch is not None:
                    watch.spin(POLL_S)
                    if watch.now_s >= self.kill_at_s and self.proc.poll() is None and self.stopping is None:
                        self.proc.kill()
                        self._note(f"kill -9 (pid {self.proc.pid}) at t={watch.now_s:.2f} s sim (--kill-at "
                                   f"{self.kill_at_s:g})")
                        watch.close()
                        watch = None
                else:
                    time.sleep(POLL_S)  # the supervisor's own loop, not a ROS callback
                code = self.proc.poll()
                if code is None:
                    continue
                if self.stopping is not None or code == 0:
                    return code if code >= 0 else 128 - code
                if self.restarts >= self.max_restarts:
                    self._note(f"exited with {exit_text(code)}; no restart left (max {self.max_restarts})",
                               logging.ERROR)
                    return code if code >= 0 else 128 - code
                self.restarts += 1
                self._note(f"exited with {exit_text(code)}; restart {self.restarts} of {self.max_restarts}")
                self._start()
        finally:
            if watch is not None:
                watch.close()


def parse_args(argv: List[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m navgrasp_common.supervise", description=__doc__.split("\n")[0])
    parser.add_argument("--name", required=True, help="the node's name, for the log lines")
    parser.add_argument("--log", required=True, help="file the node's output is appended to")
    parser.add_argument("--max-restarts", type=int, default=3, help="restarts after a crash (default 3)")
    parser.add_argument("--kill-at", type=float, default=None, metavar="SIM_S",
                        help="SIGKILL the node once /clock reaches SIM_S (fault injection)")
    parser.add_argument("cmd", nargs=argparse.REMAINDER, help="-- then the node's command line")
    args = parser.parse_args(argv)
    if args.cmd[:1] == ["--"]:
        args.cmd = args.cmd[1:]
    if not args.cmd:
        parser.error("no command after --")
    if args.max_restarts < 0:
        parser.error("--max-restarts must be >= 0")
    return args


def main(argv: Optional[List[str]] = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stdout)
    sup = Supervisor(args.name, args.cmd, args.log, args.max_restarts, args.kill_at)
    signal.signal(signal.SIGINT, sup.on_signal)
    signal.signal(signal.SIGTERM, sup.on_signal)
    return sup.run()


if __name__ == "__main__":
    sys.exit(main())
