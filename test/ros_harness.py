"""System-test harness: the real bridge in its own process, a real rclpy node in the test.

Every pytest session gets its own ROS_DOMAIN_ID (unless one is set) and stays on
loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), so parallel runs never cross-talk.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import tempfile
import time
from contextlib import contextmanager
from typing import Callable, Dict, List, Optional, Sequence

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from sim_bridge.lockstep_participant import LockstepParticipant

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BRIDGE_EXE = os.path.join(ROOT, "ros_ws", "install", "sim_bridge", "lib", "sim_bridge",
                          "sim_bridge_node")
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
DRIVER = "test_driver"
MATCH_SETTLE_S = 0.3  # wall s after a subscription matched, for its publisher to match it too


def ros_env() -> Dict[str, str]:
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    return env


os.environ.update({k: v for k, v in ros_env().items()
                   if k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "RMW_IMPLEMENTATION")})


def _param(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_param(v) for v in value) + "]"
    if isinstance(value, str):
        return value if value else "''"
    return repr(value)


def interrupt(proc: subprocess.Popen, timeout: float) -> int:
    """SIGINT (a node's clean shutdown), then SIGKILL if it is not gone within
    ``timeout`` s; the exit code."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


class NodeProcess:
    """A node's executable in its own process, its output in a log file; ``params``
    become ``--ros-args -p``; ``launcher`` replaces the executable (for example
    ``[ros2, "run", "sim_bridge", "sim_bridge_node"]``), ``env`` adds variables."""

    def __init__(self, exe: str, params: Dict[str, object], launcher: Optional[List[str]] = None,
                 env: Optional[Dict[str, str]] = None):
        self.log_path = tempfile.mktemp(prefix=os.path.basename(exe) + "_", suffix=".log")
        args = list(launcher or [exe]) + ["--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={_param(v)}"]
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(args, env={**ros_env(), **(env or {})}, stdout=self._log,
                                     stderr=subprocess.STDOUT)

    def log(self) -> str:
        if not self._log.closed:
            self._log.flush()
        with open(self.log_path) as fh:
            return fh.read()

    def alive(self) -> bool:
        return self.proc.poll() is None

    def wait(self, timeout: float) -> int:
        return self.proc.wait(timeout)

    def stop(self, timeout: float = 10.0) -> int:
        code = interrupt(self.proc, timeout)
        self._log.close()
        return code


class BridgeProcess(NodeProcess):
    """The sim bridge in its own process, its initial map in a temporary file."""

    def __init__(self, params: Dict[str, object], launcher: Optional[List[str]] = None,
                 env: Optional[Dict[str, str]] = None):
        self.map_path = tempfile.mktemp(prefix="initial_map_", suffix=".json")
        super().__init__(BRIDGE_EXE, {"initial_map_path": self.map_path, **params}, launcher, env)


@contextmanager
def bridge(**params):
    proc = BridgeProcess(params)
    try:
        yield proc
    finally:
        proc.stop()


@contextmanager
def ros_node(name: str = DRIVER):
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


class Recorder:
    """Keeps every message of the given topics, in arrival order."""

    def __init__(self, node: Node, topics: Dict[str, type], qos: QoSProfile = RELIABLE):
        self.messages: Dict[str, List] = {t: [] for t in topics}
        for topic, msg_type in topics.items():
            node.create_subscription(msg_type, topic, self.messages[topic].append, qos)


def spin_until(executor: SingleThreadedExecutor, done: Callable[[], bool], timeout: float,
               proc: Optional[BridgeProcess] = None, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            extra = f"\n--- bridge log ---\n{proc.log()[-3000:]}" if proc else ""
            raise TimeoutError(f"timed out after {timeout} s waiting for {what}{extra}")
        executor.spin_once(timeout_sec=0.05)


def spin_for(executor: SingleThreadedExecutor, seconds: float) -> None:
    """Serve callbacks for ``seconds`` of wall time (lets in-flight messages arrive)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))


def run_lockstep(node: Node, executor: SingleThreadedExecutor, proc: BridgeProcess,
                 on_instant: Callable[[int], None], timeout: float = 240.0,
                 matched: Sequence = ()) -> None:
    """Take part in the bridge's lockstep until it exits (duration_s reached). The bridge
    steps once every participant is there, so subscriptions in ``matched`` are first
    waited for until each has a publisher: none of their messages is missed."""
    if matched:
        spin_until(executor, lambda: all(s.get_publisher_count() > 0 for s in matched), 30.0, proc,
                   "the subscriptions to match their publishers")
        spin_for(executor, MATCH_SETTLE_S)  # the publishers' side of the match may lag a little
    LockstepParticipant(node, on_instant)
    spin_until(executor, lambda: not proc.alive(), timeout, proc, "the bridge to finish")
    assert proc.proc.returncode == 0, f"bridge exited with {proc.proc.returncode}\n{proc.log()[-3000:]}"


def stamp_s(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def yaw_of(q) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
