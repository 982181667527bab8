"""A small graph daemon, as ros2cli's: one long-lived hidden node per ROS environment
(domain, discovery range, RMW, ...) whose view of the graph is complete long after
discovery has settled, so that listings are complete even when a short-lived command would
miss a busy participant (with two CPU hogs, a listing's own discovery missed the whole
bridge in 1 of 20 runs).

    python -m navgrasp_cli.daemon      (started by the first listing; `ros2 daemon start`)

It serves graph snapshots over a local (abstract Unix) socket, answering only once it has
been up WARM_S and the graph has not changed for SETTLE_S (or MAX_WAIT_S has passed); the
graph cache is filled by the middleware's own threads, so no executor spins. It exits
IDLE_EXIT_S after the last request, or on `ros2 daemon stop`.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import threading
import time
from multiprocessing import AuthenticationError
from multiprocessing.connection import Client, Listener
from typing import Dict, Optional

AUTHKEY = b"navgrasp_cli_daemon"
# the environment that decides which graph a node sees: one daemon per combination
KEY_VARIABLES = ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS",
                 "ROS_LOCALHOST_ONLY", "RMW_IMPLEMENTATION", "ROS_DISCOVERY_SERVER",
                 "FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
WARM_S = 2.0          # a daemon younger than this has not discovered everything yet
SETTLE_S = 0.5        # ... nor one whose graph changed less than this ago
MAX_WAIT_S = 8.0      # a request waits at most this long for a warm, settled graph
POLL_S = 0.05         # graph snapshot period
IDLE_EXIT_S = 300.0   # exit after this long without a request
START_TIMEOUT_S = 10.0  # a client waits this long for a daemon it started to listen
CONNECT_RETRY_S = 0.1
GRAPH = "graph"
STOP = "stop"


def address() -> str:
    """The daemon's abstract socket name for this process's ROS environment."""
    key = "|".join(f"{v}={os.environ.get(v, '')}" for v in KEY_VARIABLES)
    return f"\0navgrasp_cli_daemon_{os.getuid()}_{hashlib.sha1(key.encode()).hexdigest()[:16]}"


def _connect():
    return Client(address(), authkey=AUTHKEY)


def request(what: str = GRAPH, timeout_s: float = MAX_WAIT_S + 5.0) -> Optional[Dict]:
    """The running daemon's answer (None when none runs or it does not answer in time)."""
    try:
        conn = _connect()
    except OSError:
        return None
    with conn:
        try:
            conn.send(what)
            return conn.recv() if conn.poll(timeout_s) else None
        except (OSError, EOFError):
            return None


def start() -> bool:
    """Start a daemon for this environment unless one runs; True once it answers."""
    if request("ping", timeout_s=1.0) is not None:
        return True
    subprocess.Popen([sys.executable, "-m", "navgrasp_cli.daemon"], env=dict(os.environ),
                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                     stderr=subprocess.DEVNULL, start_new_session=True, close_fds=True)
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        if request("ping", timeout_s=1.0) is not None:
            return True
        time.sleep(CONNECT_RETRY_S)
    return False


def graph(spawn: bool = True) -> Optional[Dict]:
    """{'topics', 'endpoints', 'nodes', 'services'} from the daemon (started when none runs and
    ``spawn``), or None when there is none to ask (then the caller discovers itself)."""
    answer = request(GRAPH)
    if answer is None and spawn and start():
        answer = request(GRAPH)
    return answer


class _Graph:
    """The daemon's node and the time its graph last changed (a polling thread)."""

    def __init__(self, node) -> None:
        self.node = node
        self.started = time.monotonic()
        self.changed = self.started
        self.last_request = self.started
        self.snapshot = self._take()
        self.lock = threading.Lock()

    def _take(self) -> Dict:
        node = self.node
        topics = node.get_topic_names_and_types()
        return {"topics": sorted((n, list(t)) for n, t in topics),
                # how many publishers and subscriptions each topic has: what a command that
                # discovers the graph itself must see before its view is complete
                "endpoints": {n: (node.count_publishers(n), node.count_subscribers(n))
                              for n, _ in topics},
                "services": sorted((n, list(t)) for n, t in node.get_service_names_and_types()),
                "nodes": sorted(ns.rstrip("/") + "/" + n
                                for n, ns in node.get_node_names_and_namespaces())}

    def poll(self, stop: threading.Event) -> None:
        while not stop.wait(POLL_S):
            current = self._take()
            with self.lock:
                if current != self.snapshot:
                    self.snapshot, self.changed = current, time.monotonic()

    def settled(self) -> Dict:
        """The snapshot once warm and settled (at most MAX_WAIT_S from now)."""
        deadline = time.monotonic() + MAX_WAIT_S
        while True:
            with self.lock:
                now = time.monotonic()
                self.last_request = now
                ready = now - self.started >= WARM_S and now - self.changed >= SETTLE_S
                if ready or now >= deadline:
                    return dict(self.snapshot)
            time.sleep(POLL_S)


def serve() -> None:
    """The daemon's main: serve requests until stopped or idle for IDLE_EXIT_S."""
    import rclpy
    from rclpy.node import Node
    try:
        listener = Listener(address(), authkey=AUTHKEY)
    except OSError:
        return  # another daemon of this environment won the race
    rclpy.init(args=[])
    node = Node(f"_navgrasp_cli_daemon_{os.getpid()}", start_parameter_services=False,
                enable_rosout=False)
    state, stop = _Graph(node), threading.Event()
    threading.Thread(target=state.poll, args=(stop,), daemon=True).start()

    def wake() -> None:
        try:
            _connect().close()   # accept() returns, and the loop sees stop
        except OSError:
            pass

    def idle_watch() -> None:
        while not stop.wait(1.0):
            if time.monotonic() - state.last_request > IDLE_EXIT_S:
                stop.set()
                wake()

    def answer(conn) -> None:
        with conn:
            try:
                what = conn.recv()
                if what == STOP:
                    conn.send({"stopped": True})
                    stop.set()
                    wake()
                elif what == GRAPH:
                    conn.send(state.settled())
                else:
                    conn.send({"pid": os.getpid()})
            except (OSError, EOFError):
                pass

    threading.Thread(target=idle_watch, daemon=True).start()
    try:
        while not stop.is_set():
            try:
                conn = listener.accept()
            except (OSError, EOFError, AuthenticationError):
                continue
            threading.Thread(target=answer, args=(conn,), daemon=True).start()
    finally:
        stop.set()
        listener.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    serve()
