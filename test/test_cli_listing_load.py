"""`ros2 topic list` and `ros2 node list` are complete under load: 20 runs of each, with two
processes busy-looping on the two cores beside a realtime bridge and a particle filter; every
run must list what the union of all runs (and a long reference listing without the daemon)
lists. The listings ask the graph daemon (the first run of the module starts it: no daemon
runs before, the fixture stops it after); without it, a run missed the whole bridge in 1 of
20 (and 5 of 10 in the issue's measurement)."""
import subprocess
import sys

import pytest
from navgrasp_common.launch import NodeProcess

from cli_testing import (BRIDGE_START_TIMEOUT_S, OWN_VERBS, ROS2, Bridge, ros2, ros2_until,
                         stop_daemon)

RUNS = 20
HOGS = 2
REFERENCE_SPIN_S = "5"       # the reference listing spins this long before it settles
HOG = "while True:\n    pass\n"


@pytest.fixture(scope="module")
def graph():
    """A realtime bridge and a particle filter (not in lockstep), both discovered."""
    bridge = Bridge()
    pf = NodeProcess("localization", "particle_filter_node", {"lockstep": False}, env=OWN_VERBS,
                     launcher=[ROS2, "run", "localization", "particle_filter_node"])
    try:
        seen = ros2_until(["topic", "list", "--no-daemon"], lambda r: "/localization/pose\n" in r.stdout and
                          "/imu\n" in r.stdout, BRIDGE_START_TIMEOUT_S)
        assert "/localization/pose\n" in seen.stdout, pf.log()[-3000:]
        yield
    finally:
        pf.stop()
        bridge.stop()
        stop_daemon()


def _listings(verb: str):
    stop_daemon()   # the first run, under load, starts it
    hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(HOGS)]
    try:
        runs = [ros2(verb, "list") for _ in range(RUNS)]
        reference = ros2(verb, "list", "--no-daemon", "--spin-time", REFERENCE_SPIN_S)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    for result in runs + [reference]:
        assert result.returncode == 0, result.stderr
    union = set().union(*(set(r.stdout.splitlines()) for r in runs + [reference]))
    complete = [r for r in runs if set(r.stdout.splitlines()) == union]
    missing = [sorted(union - set(r.stdout.splitlines())) for r in runs]
    return len(complete), missing, union


def test_topic_list_is_complete_under_load(graph):
    complete, missing, union = _listings("topic")
    assert {"/localization/pose", "/imu", "/rosout", "/parameter_events"} <= union
    assert complete == RUNS, f"complete in {complete} of {RUNS} runs; missing: {missing}"


def test_node_list_is_complete_under_load(graph):
    complete, missing, union = _listings("node")
    assert {"/sim_bridge", "/particle_filter"} <= union
    assert complete == RUNS, f"complete in {complete} of {RUNS} runs; missing: {missing}"
