"""The graph split across two hosts, as two network namespaces on this machine.

Namespace A (the "simulator host") runs the sim bridge and the recorder, namespace B (the
"robot host") the particle filter and the scripted /cmd_vel driver (``two_hosts_drive.py``).
The two are joined only by a veth pair with addresses on a /30 that exist in these two
namespaces alone (no route out, nothing connected to any interface of the machine), and
are deleted with the namespaces at the end, pass or fail. Each side has its own loopback,
so loopback discovery (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, this suite's default)
cannot join them. The processes run with the same ``ROS_DOMAIN_ID`` and Fast DDS's UDP
transport only (its shared-memory transport would carry the data between processes of
one machine past the veth, which real hosts cannot), and find each other either by
multicast with the discovery range set for the subnet, or (as where multicast is blocked)
by ``ROS_STATIC_PEERS`` alone, the automatic range kept to each side's loopback.

Passes when the lockstep drive with the filter runs to its end across the link (the
bridge steps only once the filter, the driver and the recorder acked each instant), the
filter's estimate stays within 5 cm of /ground_truth/odom, and the bag recorded in A has
every instant's /clock and /scan and every pose the filter in B published. Skipped, with
the reason, where network namespaces cannot be created (not root, no CAP_NET_ADMIN, no
``ip``, no veth).
"""
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from typing import Sequence

import pytest
from navgrasp_common.core.pose import yaw_of_quaternion
from navgrasp_common.launch import NodeProcess, executable
from navgrasp_common.stamps import ns_of
from regression import load
from navgrasp_eval.drive_scripts import MIXED
from navgrasp_eval.harness import DRIVER
from sim_bridge.core.lockstep import control_instant_step
from sim_bridge.core.sim import SimConfig

HERE = os.path.dirname(os.path.abspath(__file__))
TAG = str(os.getpid())
NS_A, NS_B = f"navgraspA{TAG}", f"navgraspB{TAG}"
VETH_A, VETH_B = f"ngA{TAG}"[:15], f"ngB{TAG}"[:15]  # interface names: at most 15 characters
ADDR_A, ADDR_B, PREFIX = "10.213.7.1", "10.213.7.2", 30  # private, and only inside NS_A / NS_B
DOMAIN_ID = str(191 + os.getpid() % 9)  # 191-199: the suite's own domains are 1-100
ACROSS = {  # the environment of every process of the split graph
    "ROS_DOMAIN_ID": DOMAIN_ID,
    "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",  # no shared memory past the veth
}
# How the two sides find each other (README, "Across two hosts"): multicast on the subnet,
# or (where multicast does not cross) each side's static peer, the other's address; the
# range is then LOCALHOST, so that nothing but the peer can cross
DISCOVERY = {
    "multicast": lambda other: {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},
    "static_peers": lambda other: {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": other},
}
SEED = 5
DURATION_S = 6.0  # sim s of MIXED: straight, turn in place, arc
CONTROL_HZ, SCAN_HZ = 100, 20  # the bridge's defaults (instants, /scan)
# the bridge's lockstep_settle_s across hosts (README, "Across two hosts"): a node in B may
# learn of the recorder's subscriptions in A only ~1 s after A sees them all matched (a
# lost discovery packet waits for the next heartbeat), and publishes to them only from then
SETTLE_S = 3.0
MAX_ERROR_M = 0.05
RUN_TIMEOUT_S = 90.0  # wall s for the bridge to finish the drive
STOP_TIMEOUT_S = 20.0
LINK_UP_TIMEOUT_S = 10.0  # wall s for the veth pair to be running (measured: 0 to 0.9 s)
LINK_POLL_S = 0.02
TOPICS = ["/clock", "/scan", "/localization/pose", "/ground_truth/odom", "/cmd_vel"]


def _ip(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=30)


def _delete_namespaces() -> None:
    for ns in (NS_A, NS_B):
        _ip("netns", "delete", ns)  # takes its end of the veth, and so the pair, with it


def _link_states(ends) -> dict:
    """{device: operstate} of each (namespace, device): "UP" is the kernel's IFF_RUNNING."""
    states = {}
    for ns, dev in ends:
        out = _ip("-n", ns, "-j", "link", "show", "dev", dev)
        assert out.returncode == 0, f"ip -n {ns} link show dev {dev}: {out.stderr}"
        states[dev] = json.loads(out.stdout)[0].get("operstate", "?")
    return states


def _wait_running(ends) -> None:
    """Return once every (namespace, device) is running (operstate UP, IFF_RUNNING).

    ``ip link set up`` returns before the kernel's link watch has marked the veth running:
    measured here, getifaddrs inside a freshly made namespace found it not running in 3 of
    6 tries, once for 0.87 s. Fast DDS takes the interfaces that are running when a
    participant is created and does not add one later, so a node started in that window
    announces and listens on loopback only and is never found across the link: the bridge
    then discovers none of its participants, not even the recorder beside it (it waits for
    the other side's topics), and exits 3. How often depends on how fast the first nodes
    start: without this wait the test failed so in both runs at load 4-5 and passed in
    both at load 18-20. On this kernel (6.18) the query below answered UP the first time
    in every try, getifaddrs agreeing after it (a single-device query seems to bring the
    state up to date); the loop is for kernels where it does not."""
    deadline = time.monotonic() + LINK_UP_TIMEOUT_S
    while True:
        states = _link_states(ends)
        if all(state == "UP" for state in states.values()):
            return
        if time.monotonic() > deadline:
            pytest.fail(f"the veth pair is not running {LINK_UP_TIMEOUT_S} s after it was set up: {states}")
        time.sleep(LINK_POLL_S)


def _veth_bytes(ns: str, dev: str) -> int:
    """Bytes received on ``dev`` inside ``ns`` (the veth's own counter)."""
    out = _ip("-n", ns, "-s", "-j", "link", "show", "dev", dev)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)[0]["stats64"]["rx"]["bytes"]


@pytest.fixture
def namespaces():
    """NS_A and NS_B joined by a veth pair, addressed and running (:func:`_wait_running`),
    loopback up in each; both deleted afterwards, whatever happened. Skips when namespaces
    cannot be made here."""
    if shutil.which("ip") is None:
        pytest.skip("no 'ip' command (iproute2): scripts/setup.sh installs it as root")
    made = _ip("netns", "add", NS_A)
    if made.returncode != 0:
        pytest.skip("cannot create a network namespace here (needs root, or CAP_NET_ADMIN and "
                    f"CAP_SYS_ADMIN; uid {os.geteuid()}): {made.stderr.strip()}")
    try:
        steps = [("netns", "add", NS_B),
                 ("link", "add", VETH_A, "netns", NS_A, "type", "veth", "peer", "name", VETH_B, "netns", NS_B)]
        for step in steps:
            out = _ip(*step)
            if out.returncode != 0:
                pytest.skip(f"cannot create the namespaces' veth pair ({' '.join(step)}): {out.stderr.strip()}")
        for ns, dev, addr in ((NS_A, VETH_A, ADDR_A), (NS_B, VETH_B, ADDR_B)):
            for step in (("addr", "add", f"{addr}/{PREFIX}", "dev", dev), ("link", "set", "lo", "up"),
                         ("link", "set", dev, "up")):
                out = _ip("-n", ns, *step)
                assert out.returncode == 0, f"ip -n {ns} {' '.join(step)}: {out.stderr}"
        _wait_running([(NS_A, VETH_A), (NS_B, VETH_B)])  # before any node starts
        yield
    finally:
        _delete_namespaces()
    left = _ip("netns", "list").stdout
    assert NS_A not in left and NS_B not in left, f"namespaces left behind:\n{left}"


def in_ns(ns: str, discovery: dict, package: str, name: str, params: dict = None,
          command: Sequence[str] = (), **kwargs) -> NodeProcess:
    """A node of ``package`` (``command``: instead of its executable) in network namespace
    ``ns``, with the split graph's environment and ``discovery``'s variables: every other
    discovery variable of the caller's (ROS_LOCALHOST_ONLY, ROS_STATIC_PEERS) unset."""
    launcher = ["ip", "netns", "exec", ns, "env", "-u", "ROS_LOCALHOST_ONLY", "-u", "ROS_STATIC_PEERS",
                *(f"{k}={v}" for k, v in {**ACROSS, **discovery}.items()),
                *(command or [executable(package, name)])]
    return NodeProcess(package, name, params, launcher=launcher, **kwargs)


def yaw_of(q) -> float:
    return yaw_of_quaternion(q.x, q.y, q.z, q.w)


def stop(proc: NodeProcess, sig: int = signal.SIGINT) -> int:
    return proc.stop(STOP_TIMEOUT_S, sig)


@pytest.mark.parametrize("discovery", sorted(DISCOVERY))
def test_lockstep_drive_with_the_filter_across_two_namespaces(namespaces, tmp_path, discovery):
    bag, stats_path = str(tmp_path / "bag"), str(tmp_path / "bridge_stats.json")
    env_a, env_b = DISCOVERY[discovery](ADDR_B), DISCOVERY[discovery](ADDR_A)
    procs = []
    try:
        # B, the robot: the filter and the driver, waiting for the bridge across the link
        pf = in_ns(NS_B, env_b, "localization", "particle_filter_node", {"use_sim_time": True})
        drive_log = str(tmp_path / "drive.log")
        drive = in_ns(NS_B, env_b, "navgrasp_eval", "two_hosts_drive", log_path=drive_log,
                      command=[sys.executable, os.path.join(HERE, "two_hosts_drive.py"),
                               "--segments", json.dumps(MIXED)])
        procs += [pf, drive]
        # A, the simulator: the recorder and the bridge
        rec = in_ns(NS_A, env_a, "navgrasp_bag", "recorder_node", {"output": bag, "lockstep": True,
                                                                    "use_sim_time": True, "topics": TOPICS})
        procs.append(rec)
        bridge = in_ns(NS_A, env_a, "sim_bridge", "sim_bridge_node", {
            "seed": SEED, "duration_s": DURATION_S, "camera_rate_hz": 1.0, "ground_truth_rate_hz": 100.0,
            "lockstep_settle_s": SETTLE_S, "stats_path": stats_path, "initial_map_path": str(tmp_path / "initial_map.json"),
            "lockstep_participants": [DRIVER, "recorder", "particle_filter"]})
        procs.append(bridge)
        try:
            code = bridge.wait(RUN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            code = None
        logs = "\n".join(f"--- {p.name} ---\n{p.log()[-2500:]}" for p in procs)
        assert code == 0, f"the bridge did not finish the drive (exit {code})\n{logs}"
        assert stop(pf) == 0, logs
        assert stop(drive) == 0, logs
        assert stop(rec, signal.SIGTERM) == 0, logs
        driven = json.loads(open(drive_log).read().strip().splitlines()[-1])
        rx_a, rx_b = _veth_bytes(NS_A, VETH_A), _veth_bytes(NS_B, VETH_B)
    finally:
        for proc in procs:
            if proc.alive():
                stop(proc, signal.SIGKILL)

    # the bridge stepped to the end of the drive, each instant acked from across the link
    stats = json.load(open(stats_path))
    instants = stats["instants"]
    assert instants == round(DURATION_S * CONTROL_HZ), stats
    physics_hz = int(SimConfig().physics.rate_hz)  # an instant is the first physics step at or after k / CONTROL_HZ
    stepped = [control_instant_step(k, physics_hz, CONTROL_HZ) * 1_000_000_000 // physics_hz
               for k in range(1, instants + 1)]
    assert driven["instants"] == instants and driven["last_ns"] == stepped[-1], driven
    # the data went over the veth, both ways (scans out to B, poses and acks back to A)
    assert rx_b > 100_000 and rx_a > 50_000, (rx_a, rx_b)

    # the bag recorded in A is complete: every instant's /clock and /scan, every pose from B
    got = load(bag, TOPICS)
    # (an instant's /clock is sent again when an ack is CLOCK_RESEND_S late, as under load;
    # the recorder keeps every message on the topic, the repeats too, each right after its
    # instant's first: exactly as many as the bridge counted)
    clocks = [ns_of(m.clock) for m in got["/clock"]]
    distinct = [t for i, t in enumerate(clocks) if i == 0 or t != clocks[i - 1]]
    assert distinct == stepped, f"/clock: {len(distinct)} instants recorded, {instants} stepped"
    assert len(clocks) - len(distinct) == stats["clock_resends"], (len(clocks), stats["clock_resends"])
    scan_stamps = [ns_of(m.header.stamp) for m in got["/scan"]]
    assert scan_stamps == stepped[CONTROL_HZ // SCAN_HZ - 1::CONTROL_HZ // SCAN_HZ], scan_stamps
    pose_stamps = [ns_of(m.header.stamp) for m in got["/localization/pose"]]
    assert pose_stamps == scan_stamps, (f"/localization/pose stamps {pose_stamps[:3]}..{pose_stamps[-3:]} "
                                        f"({len(pose_stamps)}) vs /scan ({len(scan_stamps)})")
    cmd_stamps = [ns_of(m.header.stamp) for m in got["/cmd_vel"]]
    assert cmd_stamps == stepped, f"/cmd_vel from {NS_B}: {len(cmd_stamps)} recorded, {instants} stepped"

    # the filter in B tracked the robot: within 5 cm of the ground truth at every pose
    truth = {ns_of(m.header.stamp): m.pose.pose for m in got["/ground_truth/odom"]}
    assert sorted(truth) == stepped, f"/ground_truth/odom: {len(truth)} recorded (100 Hz), {instants} stepped"
    worst, moved = 0.0, 0.0
    start = truth[min(truth)].position
    for msg in got["/localization/pose"]:
        t = ns_of(msg.header.stamp)
        est, gt = msg.pose.pose, truth[t]
        worst = max(worst, math.hypot(est.position.x - gt.position.x, est.position.y - gt.position.y))
        moved = max(moved, math.hypot(gt.position.x - start.x, gt.position.y - start.y))
        dyaw = yaw_of(est.orientation) - yaw_of(gt.orientation)
        assert abs(math.atan2(math.sin(dyaw), math.cos(dyaw))) < 0.05, (t, dyaw)
    assert moved > 0.5, f"the robot hardly moved ({moved:.2f} m): no drive to localize"
    assert worst < MAX_ERROR_M, f"filter position error up to {worst * 100:.1f} cm"
    print(f"[two hosts, {discovery}] {instants} instants acked across the veth ({rx_b} B to {NS_B}, {rx_a} B back); "
          f"bag: {len(clocks)} /clock ({stats['clock_resends']} sent again), {len(scan_stamps)} /scan, "
          f"{len(pose_stamps)} poses; "
          f"driven {moved:.2f} m, filter error <= {worst * 100:.2f} cm")
