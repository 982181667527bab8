"""The hidden rclpy node the topic and node verbs use, and how it waits for discovery.

Listings (topic list / find, node list, service list) ask the graph daemon
(navgrasp_cli.daemon, started by the first of them), whose view is complete; with
--no-daemon, or when no daemon answers, they discover the graph themselves: discovery takes
0.02-3.3 s at random (DESIGN.md section 1), so they spin at least --spin-time and then
until the graph has not changed for GRAPH_SETTLE_S. Commands about one topic or node poll
for it up to DISCOVERY_TIMEOUT_S.
"""
from __future__ import annotations

import argparse
import functools
import os
import time
from typing import Callable, Hashable, List, Optional, Sequence, Tuple

import rclpy
from rclpy.context import Context
from rclpy.exceptions import NameValidationException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from .. import daemon
from ..core.graph_text import HIDDEN_PREFIX
from ..core.interfaces import InterfaceError
from ..core.msg_yaml import FieldError
from ..errors import CliError

DEFAULT_SPIN_TIME_S = 0.5   # ros2cli's --spin-time default
GRAPH_SETTLE_S = 0.5        # the graph is taken as discovered once unchanged this long
MAX_DISCOVERY_S = 5.0       # listings never wait longer than this in all
DISCOVERY_TIMEOUT_S = 5.0   # a named topic or node must show up within this
SPIN_STEP_S = 0.05          # executor wait per poll


Verb = Callable[[argparse.Namespace], int]


def cli_errors(verb: Verb) -> Verb:
    """verb with bad fields, type names and ROS names turned into one-line CliErrors."""
    @functools.wraps(verb)
    def wrapped(args: argparse.Namespace) -> int:
        try:
            return verb(args)
        except (FieldError, InterfaceError) as exc:
            raise CliError(str(exc)) from exc
        except NameValidationException as exc:
            # rclpy's message is the reason, then the name and a caret line under it
            reason, *rest = str(exc).splitlines()
            name = rest[0].strip() if rest else ""
            raise CliError(f"{reason} {name}".strip()) from exc
    return wrapped


class CliNode:
    """A hidden node in its own context with an executor; use it as a context manager."""

    def __init__(self, name: Optional[str] = None, use_sim_time: bool = False) -> None:
        self.context = Context()
        rclpy.init(args=[], context=self.context)
        node_name = name or f"{HIDDEN_PREFIX}navgrasp_cli_{os.getpid()}"
        self.node = Node(node_name, context=self.context, start_parameter_services=False,
                         enable_rosout=False,
                         parameter_overrides=[Parameter("use_sim_time", value=use_sim_time)])
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def __enter__(self) -> "CliNode":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """Destroy the node and shut its context down (safe after a Ctrl-C shutdown)."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def spin_once(self, timeout_s: float = SPIN_STEP_S) -> None:
        """Run callbacks that are ready, waiting at most timeout_s for one.

        A shutdown from outside (rclpy's SIGINT handler) is raised as KeyboardInterrupt.
        """
        try:
            self.executor.spin_once(timeout_sec=timeout_s)
        except ExternalShutdownException:
            raise KeyboardInterrupt from None

    def spin_for(self, duration_s: float) -> None:
        """Spin for duration_s of wall time."""
        deadline = time.monotonic() + duration_s
        while (left := deadline - time.monotonic()) > 0:
            self.spin_once(min(SPIN_STEP_S, left))

    def spin_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Spin until done() is true (returns True) or timeout_s passes (returns False)."""
        deadline = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() > deadline:
                return False
            self.spin_once()
        return True

    def catch_up_with_daemon(self, timeout_s: float = MAX_DISCOVERY_S) -> bool:
        """Spin until this node sees at least the endpoints the graph daemon counts on each
        topic (its view is complete; ours, a moment old, may not be); False when no daemon
        answers or timeout_s passes first."""
        answer = daemon.graph()
        if answer is None:
            return False
        expected = answer["endpoints"]
        node = self.node
        return self.spin_until(lambda: all(
            node.count_publishers(t) >= pubs and node.count_subscribers(t) >= subs
            for t, (pubs, subs) in expected.items()), timeout_s)

    def settle(self, snapshot: Callable[[], Hashable], min_s: float,
               settle_s: float = GRAPH_SETTLE_S, max_s: float = MAX_DISCOVERY_S) -> None:
        """Spin at least min_s, then until snapshot() stays the same for settle_s (<= max_s)."""
        start = time.monotonic()
        self.spin_for(min_s)
        last, since = snapshot(), time.monotonic()
        while time.monotonic() - since < settle_s and time.monotonic() - start < max_s:
            self.spin_once()
            current = snapshot()
            if current != last:
                last, since = current, time.monotonic()

    # ------------------------------------------------------------ graph queries

    def topics(self) -> List[Tuple[str, List[str]]]:
        """(name, types) of every topic in the graph, hidden ones included."""
        return self.node.get_topic_names_and_types()

    def topic_types(self, topic: str) -> Optional[List[str]]:
        """The types of a topic, or None while it is not in the graph."""
        return dict(self.topics()).get(topic)

    def wait_for_topic(self, topic: str, timeout_s: float = DISCOVERY_TIMEOUT_S) -> List[str]:
        """The types of a topic once it is discovered; CliError when it is not in time."""
        if not self.spin_until(lambda: self.topic_types(topic) is not None, timeout_s):
            raise CliError(f"Unknown topic '{topic}'")
        return self.topic_types(topic)

    def node_names(self) -> List[str]:
        """Full names ('/ns/name') of every node in the graph, hidden ones included."""
        return [ns.rstrip("/") + "/" + name
                for name, ns in self.node.get_node_names_and_namespaces()]

    def endpoint_snapshot(self, topic: str) -> Tuple[Sequence, Sequence]:
        """Comparable summary of a topic's endpoints (to wait until it settles)."""
        pubs = self.node.get_publishers_info_by_topic(topic)
        subs = self.node.get_subscriptions_info_by_topic(topic)
        return (tuple(sorted(bytes(i.endpoint_gid) for i in pubs)),
                tuple(sorted(bytes(i.endpoint_gid) for i in subs)))


def add_spin_time(parser: argparse.ArgumentParser) -> None:
    """``--spin-time`` of the listing verbs (ros2cli's option; here a minimum, then until
    the graph stops changing)."""
    parser.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S,
                        help="Spin time to wait for discovery, in seconds (then until the "
                             "graph stops changing)")


def add_no_daemon(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-daemon", action="store_true",
                        help="Do not spawn nor use an already running daemon")


def graph_listing(kind: str, args: argparse.Namespace) -> list:
    """The graph's 'topics' or 'services' ([(name, types)]) or 'nodes' (full names): from
    the daemon, else (--no-daemon, or none answers) discovered here, settled."""
    if not getattr(args, "no_daemon", False):
        answer = daemon.graph()
        if answer is not None:
            return [tuple(x) for x in answer[kind]] if kind != "nodes" else list(answer[kind])
    with CliNode() as cli:
        query = {"topics": cli.topics, "nodes": cli.node_names,
                 "services": cli.node.get_service_names_and_types}[kind]
        cli.settle(lambda: repr(sorted(query())), min_s=args.spin_time)
        return query()
