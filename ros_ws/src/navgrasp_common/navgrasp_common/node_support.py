"""The edge every navgrasp node shares: its base class, main loop, warnings, QoS events,
the exit flush and the lockstep leaders' Fast DDS profile.

A node subclasses :class:`NavgraspNode` (parameters declared from its table, optional
lockstep join) and its ``main`` is ``spin_node(MyNode, args)``. A process whose main does
more than spin (the sim bridge, the bag player and recorder, the observer) runs it with
:func:`run_node`, which gives every navgrasp process the same start and exit handling.
"""
from __future__ import annotations

import functools
import math
import os
import signal
import sys
import time
from typing import Any, Callable, Dict, Iterable, List, Optional

import rclpy
from ament_index_python.packages import get_package_share_directory
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .core.params import ParamTable
from .lockstep import LockstepJoin, LockstepTimeout
from .params import declare_parameters, watch_runtime_parameters

JOIN_PERIOD_S = 0.05  # wall s between join checks while a node is joining the lockstep
IDLE_SPIN_S = 0.5  # wall s an idle spin waits for work
EXIT_LOCKSTEP_TIMEOUT = 3  # exit status of a process whose lockstep timed out
EXIT_FATAL = 4  # exit status of a process stopped by a NodeFatal (its state cannot go on)


class NodeFatal(RuntimeError):
    """A state the node cannot go on from (the physics went non-finite): :func:`run_node`
    logs it as FATAL, in one line, and the process exits with status ``EXIT_FATAL``."""


class ThrottledWarnings:
    """``warn(key, text)`` logs a warning, at most once per ``period_s`` wall seconds per key."""

    def __init__(self, node: Node, period_s: float) -> None:
        self._logger = node.get_logger()
        self._period_s = period_s
        self._last: Dict[str, float] = {}

    def warn(self, key: str, text: str) -> None:
        now = time.monotonic()
        if now - self._last.get(key, -math.inf) >= self._period_s:
            self._last[key] = now
            self._logger.warning(text)


class NavgraspNode(Node):
    """A node whose parameters come from a :class:`ParamTable` (declared with their
    descriptions; effective values in ``self.p``). Parameters are read-only unless their
    row says ``runtime=True``: a set of one of those is checked, stored in ``self.p`` and
    announced to :meth:`parameters_changed`. A node that takes part in lockstep
    sets ``self.lockstep_join`` (a :class:`~navgrasp_common.lockstep.LockstepJoin`)
    before :func:`spin_node` starts spinning it."""

    def __init__(self, table: ParamTable, **kwargs: Any) -> None:
        super().__init__(table.node_name, **kwargs)
        self.params_table = table
        self.p: Dict[str, Any] = declare_parameters(self, table)
        watch_runtime_parameters(self, table, self.p, self.parameters_changed)
        self.lockstep_join: Optional[LockstepJoin] = None

    def parameters_changed(self, names: List[str]) -> None:
        """Runtime parameters ``names`` were set (``self.p`` holds the new values); a node
        whose runtime parameters feed derived state rebuilds it here."""

    def create_subscription(self, msg_type, topic, callback, *args: Any, **kwargs: Any):
        return super().create_subscription(msg_type, topic, self._quiet_at_shutdown(callback), *args, **kwargs)

    def create_timer(self, timer_period_sec, callback, *args: Any, **kwargs: Any):
        return super().create_timer(timer_period_sec, self._quiet_at_shutdown(callback), *args, **kwargs)

    def _quiet_at_shutdown(self, callback: Callable) -> Callable:
        """``callback`` for the executor, except that what it raises once the context is
        shut down (Ctrl-C in the middle of it: a publish then fails with "publisher's
        context is invalid") is dropped instead of logged as fatal. While the context is
        up every exception passes. The wrapper has the callback's signature (rclpy reads
        it to pass the message info or not)."""
        context = self.context

        @functools.wraps(callback)
        def call(*args: Any) -> Any:
            try:
                return callback(*args)
            except Exception:
                if context.ok():
                    raise
                return None
        return call


def quiet_publisher() -> PublisherEventCallbacks:
    """No QoS-event handlers: each is a waitable that every executor wait walks
    (measured: the largest CPU cost of the particle filter node)."""
    return PublisherEventCallbacks(use_default_callbacks=False)


def warn_incompatible_qos(node: Node) -> SubscriptionEventCallbacks:
    """Only the incompatible-QoS handler: a warning that names the policy."""
    def on_incompatible(event) -> None:
        node.get_logger().warning(f"a publisher offers QoS incompatible with ours "
                                  f"(policy {event.last_policy_kind}): no data from it")
    return SubscriptionEventCallbacks(incompatible_qos=on_incompatible, use_default_callbacks=False)


def flush_publishers(node: Node, publishers: Iterable, timeout_s: float) -> None:
    """Wait until every matched reliable reader has acknowledged every sample of these
    publishers (at most ``timeout_s`` wall seconds in all), warning with the topics still
    waiting. A process that exits takes its unacknowledged samples with it, and a sample
    lost on the way reaches its reader only after the writer's next heartbeat (50 ms with
    the leaders' profile: the flush takes tens of milliseconds)."""
    deadline = time.monotonic() + timeout_s
    late = [pub.topic_name for pub in publishers
            if not pub.wait_for_all_acked(Duration(nanoseconds=max(0, int((deadline - time.monotonic()) * 1e9))))]
    if late:
        node.get_logger().warning(f"samples not acknowledged within {timeout_s} s on {late}")


PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def _profile_path(leader: bool) -> str:
    return os.path.join(get_package_share_directory("navgrasp_common"), "config",
                        "fastdds_leader.xml" if leader else "fastdds.xml")


def use_fastdds_profile(leader: bool = False) -> None:
    """Before rclpy.init: load navgrasp_common's Fast DDS profile (fast discovery; for a
    lockstep leader also writer heartbeats every 50 ms), unless the environment names a
    profile of someone else's."""
    ours = {_profile_path(False), _profile_path(True)}
    current = os.environ.get(PROFILE_VARIABLE)
    if current is None or current in ours:
        os.environ[PROFILE_VARIABLE] = _profile_path(leader)


HELP_FLAGS = ("-h", "--help")
ROS_ARGS_FLAG = "--ros-args"


def usage_text(program: str, tables: Iterable[ParamTable] = ()) -> str:
    """A node executable's --help: how to start it and, per node, its parameters."""
    lines = [f"usage: {program} [-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE] ...]",
             "", "A navgrasp ROS 2 node: it runs until Ctrl-C. Parameters are set with",
             "--ros-args -p NAME:=VALUE or --params-file FILE (`ros2 param dump` writes one);",
             "(runtime) marks those that may also change while the node runs.", "",
             "options:", "  -h, --help  show this help message and exit"]
    for table in tables:
        lines += ["", f"parameters of node '{table.node_name}' (default):"]
        for p in table:
            flag = " (runtime)" if p.runtime else ""
            lines.append(f"  {p.name} ({table.default_of(p)!r}){flag}: {p.full_description}")
    return "\n".join(lines) + "\n"


def exit_on_help(args: Optional[List[str]] = None, tables: Iterable[ParamTable] = ()) -> None:
    """Print :func:`usage_text` and exit 0 when ``-h`` or ``--help`` comes before any
    ``--ros-args`` (``args`` includes the program name, as rclpy.init takes it; None:
    ``sys.argv``). Every node executable's main calls it before rclpy.init."""
    argv = list(sys.argv if args is None else args)
    own = argv[1:argv.index(ROS_ARGS_FLAG)] if ROS_ARGS_FLAG in argv else argv[1:]
    if any(a in HELP_FLAGS for a in own):
        sys.stdout.write(usage_text(os.path.basename(argv[0]) if argv else "node", tables))
        sys.stdout.flush()
        raise SystemExit(0)


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


_stop_signalled = [False]


def _interrupt_once(signum, frame) -> None:
    """The first SIGINT/SIGTERM: KeyboardInterrupt in the main thread; later ones are ignored
    (the clean-up is under way). Raised while rclpy's C++ converts a message it takes (the
    handler runs in that call back into Python), it comes out as pybind11's RuntimeError
    "Unable to convert call argument": :func:`run_node` takes that for the stop it is."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    _stop_signalled[0] = True
    raise KeyboardInterrupt


def run_node(factory: Callable[[], Node], body: Callable[[Any], None], args: Optional[List[str]] = None, *,
             leader: bool = False, close: Optional[Callable[[Any], None]] = None,
             own_signals: bool = False, params: Optional[ParamTable] = None,
             **init_kwargs: Any) -> None:
    """A navgrasp process's main: ``-h`` / ``--help`` prints the usage (with ``params``'
    parameters) and exits 0 (:func:`exit_on_help`); else load the Fast DDS profile
    (``leader``: the lockstep
    leaders'), ``rclpy.init(args=args, **init_kwargs)``, ``node = factory()`` and
    ``body(node)``; then, however that ended, ``close(node)`` (when given), destroy the node
    and shut rclpy down.

    Ctrl-C is a clean exit (status 0): a KeyboardInterrupt, the context shut down from
    rclpy's signal handler, or a RuntimeError raised once it is down (a message being
    taken at that moment fails with "Unable to convert call argument"). A
    :class:`~navgrasp_common.lockstep.LockstepTimeout` is logged as fatal and the process
    exits with status 3 (``EXIT_LOCKSTEP_TIMEOUT``), a :class:`NodeFatal` likewise with
    status 4 (``EXIT_FATAL``). Any other exception propagates, after
    the clean-up.

    ``own_signals`` (a process whose main loop is its own, on a single-threaded executor:
    the bridge, the player): rclpy installs no signal handler, so SIGINT/SIGTERM never
    shut the context down under a running loop (a publish, a flush or the executor's
    timeout timer then failed with RCLError, and the KeyboardInterrupt came later, in the
    clean-up); instead the first one is a KeyboardInterrupt in the main thread, and from
    the clean-up on both are ignored, so it runs to the end."""
    exit_on_help(args, [params] if params is not None else [])
    use_fastdds_profile(leader)
    node = None
    code = 0
    try:
        if own_signals:
            init_kwargs["signal_handler_options"] = SignalHandlerOptions.NO
            for sig in STOP_SIGNALS:
                signal.signal(sig, _interrupt_once)
        rclpy.init(args=args, **init_kwargs)
        node = factory()
        body(node)
    except (LockstepTimeout, NodeFatal) as exc:
        (node.get_logger() if node is not None else get_logger("navgrasp")).fatal(str(exc))
        code = EXIT_LOCKSTEP_TIMEOUT if isinstance(exc, LockstepTimeout) else EXIT_FATAL
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # anything while the context is up, before a stop signal, is a real error
        if rclpy.ok() and not _stop_signalled[0]:
            raise
    finally:
        if own_signals:
            for sig in STOP_SIGNALS:
                signal.signal(sig, signal.SIG_IGN)
        if node is not None:
            if close is not None:
                close(node)
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        raise SystemExit(code)


def spin(node: NavgraspNode, stop: Callable[[], bool] = lambda: False, idle_s: float = IDLE_SPIN_S) -> None:
    """Serve ``node`` in rclpy's EventsExecutor, which does not rebuild a wait set for
    every message (the particle filter in realtime: 21 % of a core with the
    single-threaded executor, 13-15 % with this one), until the context shuts down or
    ``stop()``; its spin() busy-loops, hence spin_once (waiting up to ``idle_s`` wall
    seconds for work). A node that takes part in lockstep (``lockstep_join`` set) has its
    join polled between spins until it has joined."""
    join = node.lockstep_join
    executor = EventsExecutor()
    executor.add_node(node)
    while rclpy.ok() and not stop():
        joining = join is not None and not join.joined
        executor.spin_once(timeout_sec=JOIN_PERIOD_S if joining else idle_s)
        if joining:
            join.poll()


def spin_node(factory: Callable[[], NavgraspNode], args: Optional[List[str]] = None,
              params: Optional[ParamTable] = None) -> None:
    """A node's whole main: :func:`spin` the node ``factory()`` makes until SIGINT, with
    :func:`run_node`'s start and exit handling (``params``: the table --help lists)."""
    run_node(factory, spin, args, params=params)
