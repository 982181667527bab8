"""In-process helpers for driving a lockstep graph from a script (system tests, benchmarks).

A test or benchmark starts the nodes as processes (:mod:`navgrasp_common.launch`) and
takes part in the lockstep itself with a plain rclpy node in its own context: it sees
every message the graph publishes and publishes scripted commands each instant.
"""
from __future__ import annotations

import os
import time
from contextlib import contextmanager
from typing import Callable, Dict, Iterable, List, Optional, Sequence

import rclpy
from navgrasp_common.launch import NodeProcess, ros_env, scratch_path
from navgrasp_common.lockstep import LockstepParticipant
from navgrasp_common.node_support import use_fastdds_profile
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

DRIVER = "test_driver"  # the participant name of the in-process node
MATCH_SETTLE_S = 0.3  # wall s after a subscription matched, for its publisher to match it too
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)  # keep everything


def use_own_domain() -> None:
    """This process (its in-process nodes) on the same domain, loopback-only discovery and
    RMW as the node processes it starts (:func:`navgrasp_common.launch.ros_env`)."""
    os.environ.update({k: v for k, v in ros_env().items()
                       if k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "RMW_IMPLEMENTATION")})


class BridgeProcess(NodeProcess):
    """The sim bridge in its own process, its initial map in a temporary file."""

    def __init__(self, params: Dict[str, object], launcher: Optional[List[str]] = None,
                 env: Optional[Dict[str, str]] = None):
        self.map_path = scratch_path("initial_map_", ".json")
        super().__init__("sim_bridge", "sim_bridge_node", {"initial_map_path": self.map_path, **params},
                         env=env, launcher=launcher)


@contextmanager
def bridge(**params):
    """A sim bridge process with these parameters, stopped (SIGINT) on exit."""
    proc = BridgeProcess(params)
    try:
        yield proc
    finally:
        proc.stop()


class Recorder:
    """Keeps every message of the given topics, in arrival order."""

    def __init__(self, node: Node, topics: Dict[str, type], qos: QoSProfile = RELIABLE):
        self.messages: Dict[str, List] = {t: [] for t in topics}
        for topic, msg_type in topics.items():
            node.create_subscription(msg_type, topic, self.messages[topic].append, qos)


def stamp_s(header) -> float:
    """A header's stamp in seconds."""
    return header.stamp.sec + header.stamp.nanosec * 1e-9


@contextmanager
def ros_node(name: str = DRIVER):
    """(node, executor) in a context of their own, shut down on exit."""
    use_fastdds_profile()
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


def spin_until(executor: SingleThreadedExecutor, done: Callable[[], bool], timeout: float,
               proc: Optional[NodeProcess] = None, what: str = "condition") -> None:
    """Serve callbacks until ``done()``; TimeoutError (with the end of ``proc``'s log) after
    ``timeout`` wall seconds."""
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            extra = f"\n--- {proc.name} log ---\n{proc.log()[-3000:]}" if proc else ""
            raise TimeoutError(f"timed out after {timeout} s waiting for {what}{extra}")
        executor.spin_once(timeout_sec=0.05)


def wait_matched(executor: SingleThreadedExecutor, publishers: Iterable = (), subscriptions: Iterable = (),
                 timeout: float = 30.0, proc: Optional[NodeProcess] = None,
                 what: str = "the endpoints to match") -> None:
    """Serve callbacks until every one of ``publishers`` has a subscriber and every one of
    ``subscriptions`` a publisher (discovery is done); TimeoutError as :func:`spin_until`."""
    pubs, subs = list(publishers), list(subscriptions)
    spin_until(executor, lambda: all(p.get_subscription_count() for p in pubs)
               and all(s.get_publisher_count() for s in subs), timeout, proc, what)


def spin_for(executor: SingleThreadedExecutor, seconds: float) -> None:
    """Serve callbacks for ``seconds`` of wall time (lets in-flight messages arrive)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))


def run_lockstep(node: Node, executor: SingleThreadedExecutor, proc: NodeProcess,
                 on_instant: Callable[[int], None], timeout: float = 240.0,
                 matched: Sequence = (), upstream: Optional[Dict[str, int]] = None,
                 until: Optional[Callable[[], bool]] = None) -> None:
    """Take part in the bridge's lockstep (as ``node``'s name) until the bridge process
    ``proc`` exits (duration_s reached). The bridge steps once every participant is
    there, so subscriptions in ``matched`` are first waited for until each has a
    publisher: none of their messages is missed. ``upstream``: participants whose outputs
    the node reads, with their input delays (ns; see LockstepParticipant). ``until``:
    checked between callbacks; once true the bridge is stopped (SIGINT) and the run ends
    early. Raises AssertionError when the bridge exits with an error."""
    if matched:
        wait_matched(executor, subscriptions=matched, timeout=30.0, proc=proc,
                     what="the subscriptions to match their publishers")
        spin_for(executor, MATCH_SETTLE_S)  # the publishers' side of the match may lag a little
    LockstepParticipant(node, on_instant, inputs=list(node.subscriptions), upstream=upstream)
    stop = until or (lambda: False)
    spin_until(executor, lambda: not proc.alive() or stop(), timeout, proc, "the bridge to finish")
    if proc.alive():  # ended early
        proc.stop()
        return
    assert proc.proc.returncode == 0, f"bridge exited with {proc.proc.returncode}\n{proc.log()[-3000:]}"
