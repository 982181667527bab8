"""Each verb of the `ros2` command, as a subprocess, against a live realtime sim bridge."""
import json
import re
import shutil
import signal
import stat
import subprocess
import time

import pytest
import yaml

from cli_testing import (BRIDGE_START_TIMEOUT_S, ROS2, Bridge, ros2, ros2_until, ros_env,
                         stop_daemon)

DISCOVERY_S = 20.0          # re-run a listing at most this long until it shows the bridge
IMU_RATE_HZ = 100.0
RATE_TOLERANCE = 0.15
MIN_DRIVE_M = 0.1           # 0.2 m/s for 1 s must move the base at least this far
ECHO_RECORDS = 3            # records to see before interrupting an endless echo
INTERRUPTED = 2             # exit code after Ctrl-C (signal.SIGINT, as ros2cli)


@pytest.fixture(scope="module")
def bridge(tmp_path_factory):
    """A running realtime bridge whose sensor topics are discovered."""
    proc = Bridge()
    try:
        listed = ros2_until(["topic", "list"], lambda r: "/imu\n" in r.stdout or
                            proc.proc.poll() is not None, BRIDGE_START_TIMEOUT_S)
        assert "/imu\n" in listed.stdout, f"bridge topics not seen\n{proc.log()[-3000:]}"
        yield proc
    finally:
        proc.stop()
        stop_daemon()


def records(text: str):
    """The YAML documents of an echo output."""
    return [yaml.safe_load(doc) for doc in text.split("---\n") if doc.strip()]


def stop(proc) -> None:
    """End a CLI process the test started, whatever happened: SIGINT, then SIGKILL after
    10 s (a process left behind would publish into the next test's graph)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


# ------------------------------------------------------------------ without a graph

def test_run_errors_are_ros2cli_messages():
    result = ros2("run", "no_such_package_xyz", "exe")
    assert (result.returncode, result.stderr) == (1, "Package 'no_such_package_xyz' not found\n")
    result = ros2("run", "sim_bridge", "no_such_exe")
    assert (result.returncode, result.stderr) == (1, "No executable found\n")


def test_run_passes_arguments_and_exit_code(tmp_path):
    prefix = _fake_package(tmp_path, "fake_pkg", "show_args")
    result = ros2("run", "fake_pkg", "show_args", "a b", "--ros-args", "-p", "x:=1",
                  env={**ros_env(), "AMENT_PREFIX_PATH": str(prefix)})
    assert result.returncode == 7, result.stderr
    assert json.loads(result.stdout) == ["a b", "--ros-args", "-p", "x:=1"]


def test_bag_verbs_forward_to_navgrasp_bag(tmp_path):
    prefix = _fake_package(tmp_path, "navgrasp_bag", "ros2_bag_record")
    env = {**ros_env(), "AMENT_PREFIX_PATH": str(prefix)}
    result = ros2("bag", "record", "-a", "-o", "out dir", env=env)
    assert json.loads(result.stdout) == ["-a", "-o", "out dir"], result.stderr
    result = ros2("bag", "play", "bags/x", env=env)
    assert result.returncode == 1 and result.stderr.startswith("navgrasp_bag is not installed")
    empty = tmp_path / "empty"
    empty.mkdir()
    result = ros2("bag", "info", "x", env={**ros_env(), "AMENT_PREFIX_PATH": str(empty)})
    assert (result.returncode, result.stderr) == (1, "navgrasp_bag is not installed\n")


@pytest.mark.skipif(subprocess.run(["python", "-c", "import ros2cli"],
                                   capture_output=True).returncode == 0,
                    reason="the real ros2cli is installed: `ros2` on PATH is ros2cli's")
def test_ros2_on_path_is_this_command():
    path = shutil.which("ros2")
    assert path, "no ros2 on PATH (scripts/setup.sh writes .venv/bin/ros2)"
    result = subprocess.run([path, "run", "no_such_package_xyz", "exe"], capture_output=True,
                            text=True, env=ros_env())
    assert (result.returncode, result.stderr) == (1, "Package 'no_such_package_xyz' not found\n")


def test_bad_type_and_values_fail_fast():
    result = ros2("topic", "pub", "/cli_test", "no_such_pkg/msg/X", "{}")
    assert result.returncode == 1 and result.stderr.startswith("The passed message type is invalid")
    result = ros2("topic", "pub", "/cli_test", "geometry_msgs/Twist", "{linear: {q: 1}}")
    assert (result.returncode, result.stderr.count("\n")) == (1, 1)
    assert "'linear.q'" in result.stderr


def _fake_package(root, package, executable):
    """An ament prefix holding package with one executable that prints its args as JSON
    and exits 7."""
    index = root / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True, exist_ok=True)
    (index / package).write_text("")
    lib = root / "lib" / package
    lib.mkdir(parents=True, exist_ok=True)
    exe = lib / executable
    exe.write_text("#!/usr/bin/env python3\nimport json, sys\n"
                   "print(json.dumps(sys.argv[1:]))\nsys.exit(7)\n")
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return root


# ------------------------------------------------------------------ against the bridge

def test_topic_list_with_types(bridge):
    result = ros2_until(["topic", "list", "-t"],
                        lambda r: "/cmd_vel [geometry_msgs/msg/TwistStamped]" in r.stdout,
                        DISCOVERY_S)
    lines = result.stdout.splitlines()
    assert "/scan [sensor_msgs/msg/LaserScan]" in lines
    assert "/cmd_vel [geometry_msgs/msg/TwistStamped]" in lines
    assert lines == sorted(lines)


def test_topic_echo_once_and_field(bridge):
    result = ros2("topic", "echo", "/scan", "--once")
    assert result.returncode == 0, result.stderr
    assert result.stdout.endswith("\n---\n")
    (scan,) = records(result.stdout)
    assert scan["header"]["frame_id"] == "lidar_link" and len(scan["ranges"]) == 36
    assert "\n  frame_id: lidar_link\n" in result.stdout
    result = ros2("topic", "echo", "/scan", "--once", "--field", "header.frame_id")
    assert result.stdout == "lidar_link\n---\n"
    result = ros2("topic", "echo", "/joint_states", "--once", "--no-arr")
    assert re.search(r"^name: '<sequence type: string, length: \d+>'$", result.stdout, re.M)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize("inherited", ["default", "ignored"])
def test_topic_echo_streams_until_ctrl_c(bridge, tmp_path, inherited):
    """Ctrl-C ends it, also when it was started with SIGINT ignored, as a script's
    background job is (``ros2 topic echo /imu &``)."""
    out = tmp_path / "echo.txt"
    with open(out, "w") as fh:
        proc = subprocess.Popen([ROS2, "topic", "echo", "/imu", "--field", "header.frame_id"],
                                env=ros_env(), stdout=fh, stderr=subprocess.STDOUT,
                                preexec_fn=_ignore_sigint if inherited == "ignored" else None)
        deadline = time.monotonic() + DISCOVERY_S
        while out.read_text().count("---") < ECHO_RECORDS and time.monotonic() < deadline:
            time.sleep(0.1)
        records = out.read_text().count("---")
        try:
            assert records >= ECHO_RECORDS, f"{records} records in {DISCOVERY_S} s"
            proc.send_signal(signal.SIGINT)
            assert proc.wait(10) == INTERRUPTED
        finally:
            stop(proc)
    assert out.read_text().startswith("imu_link\n---\nimu_link\n---\n")


def test_topic_hz_of_imu_is_100_hz(bridge):
    """Four reports, the last (the average over ~4 s of arrivals) against 100 Hz: the
    realtime bridge catches up after a stall, so the first second can run fast (measured
    once under load: 133 Hz, then 117 Hz over two seconds)."""
    result = ros2("topic", "hz", "/imu", "--count", "4")
    assert result.returncode == 0, result.stderr
    rates = [float(r) for r in re.findall(r"^average rate: ([\d.]+)$", result.stdout, re.M)]
    assert len(rates) == 4, result.stdout
    assert re.search(r"^\tmin: [\d.]+s max: [\d.]+s std dev: [\d.]+s window: \d+$",
                     result.stdout, re.M)
    assert abs(rates[-1] - IMU_RATE_HZ) <= RATE_TOLERANCE * IMU_RATE_HZ, result.stdout


def test_topic_info_verbose_shows_the_bridge_subscription(bridge):
    result = ros2("topic", "info", "/cmd_vel")
    assert result.stdout.startswith("Type: geometry_msgs/msg/TwistStamped\nPublisher count: ")
    result = ros2("topic", "info", "/cmd_vel", "-v")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("Type: geometry_msgs/msg/TwistStamped\n\n")
    endpoint = result.stdout.split("Subscription count: ")[1]
    assert "Node name: sim_bridge\nNode namespace: /\n" in endpoint
    assert "Endpoint type: SUBSCRIPTION\nGID: " in endpoint
    assert "QoS profile:\n  Reliability: RELIABLE\n" in endpoint


def test_topic_pub_drives_the_robot(bridge):
    def x_position() -> float:
        result = ros2("topic", "echo", "/ground_truth/odom", "--once",
                      "--field", "pose.pose.position.x")
        assert result.returncode == 0, result.stderr
        return float(result.stdout.split("\n")[0])

    before = x_position()
    result = ros2("topic", "pub", "/cmd_vel", "geometry_msgs/msg/TwistStamped",
                  "{twist: {linear: {x: 0.2}}}", "-r", "10", "-t", "10", "-p", "5")
    assert result.returncode == 0, result.stderr
    assert "publisher: beginning loop\n" in result.stdout
    assert "publishing #10: geometry_msgs.msg.TwistStamped(" in result.stdout
    assert x_position() - before > MIN_DRIVE_M


def test_node_list_and_info(bridge):
    result = ros2_until(["node", "list"], lambda r: "/sim_bridge\n" in r.stdout, DISCOVERY_S)
    assert "/sim_bridge" in result.stdout.splitlines()
    assert not [n for n in result.stdout.splitlines() if "/_" in n], "hidden nodes listed"
    result = ros2("node", "info", "/sim_bridge")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("/sim_bridge\n  Subscribers:\n")
    subscribers = result.stdout.split("  Subscribers:\n")[1].split("  Publishers:\n")[0]
    assert "    /cmd_vel: geometry_msgs/msg/TwistStamped\n" in subscribers
    assert "    /sim/reset: std_srvs/srv/Trigger\n" in result.stdout.split("  Service Servers:\n")[1]


def test_unknown_topic_and_node_are_one_line_errors(bridge):
    commands = {"info": ["topic", "info", "/no_such_topic"],
                "echo": ["topic", "echo", "/no_such_topic"],
                "node": ["node", "info", "/no_such_node"]}
    procs = {k: subprocess.Popen([ROS2, *c], env=ros_env(), stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True) for k, c in commands.items()}
    results = {k: (p.wait(30), p.stderr.read()) for k, p in procs.items()}
    assert results["info"] == (1, "Unknown topic '/no_such_topic'\n")
    assert results["echo"][0] == 1 and results["echo"][1].startswith(
        "Could not determine the type for the passed topic")
    assert results["node"] == (1, "Unable to find node '/no_such_node'\n")
    for proc in procs.values():
        proc.stdout.close()
        proc.stderr.close()


# ------------------------------------------------------------- param, service, doctor

def test_param_list_get_and_describe(bridge):
    result = ros2("param", "list", "/sim_bridge")
    assert result.returncode == 0, result.stderr
    names = result.stdout.splitlines()
    assert "  seed" in names and "  lockstep_participants" in names and names == sorted(names)
    result = ros2("param", "list", "/sim_bridge", "--param-type", "--filter", "seed")
    assert result.stdout == "  seed (type: integer)\n"
    result = ros2("param", "get", "/sim_bridge", "mode")
    assert (result.returncode, result.stdout) == (0, "String value is: realtime\n")
    # an empty-list default has a value (it used to answer 'Parameter not set')
    result = ros2("param", "get", "/sim_bridge", "lockstep_participants")
    assert (result.returncode, result.stdout) == (0, "String values are: []\n"), result.stderr
    result = ros2("param", "get", "/sim_bridge", "control_rate_hz", "--hide-type")
    assert result.stdout == "100\n"
    result = ros2("param", "get", "/sim_bridge", "no_such_parameter")
    assert (result.returncode, result.stderr) == (1, "Parameter not set\n")
    result = ros2("param", "describe", "/sim_bridge", "scan_rate_hz")
    assert result.stdout == ("Parameter name: scan_rate_hz\n  Type: double\n"
                             "  Description: LaserScan rate. [Hz]\n  Constraints:\n"
                             "    Read only: true\n")


def test_param_set_of_a_start_only_parameter_is_refused(bridge):
    for name, value in (("scan_rate_hz", "5.0"), ("mode", "bogus")):
        result = ros2("param", "set", "/sim_bridge", name, value)
        assert result.returncode == 0 and result.stdout == ""   # ros2cli: exit 0, stderr
        assert result.stderr == ("Setting parameter failed: Trying to set a read-only "
                                 f"parameter: {name}.\n")
    assert ros2("param", "get", "/sim_bridge", "mode").stdout == "String value is: realtime\n"


def test_param_dump_and_load(bridge, tmp_path):
    result = ros2("param", "dump", "/sim_bridge")
    assert result.returncode == 0, result.stderr
    dumped = yaml.safe_load(result.stdout)["/sim_bridge"]["ros__parameters"]
    assert dumped["mode"] == "realtime" and dumped["lockstep_participants"] == []
    assert dumped["initial_arm"] == [0.10, 0.0, -1.5, 2.5, 0.0, 0.0]
    path = tmp_path / "p.yaml"
    # seed is a runtime parameter (read by /sim/reset), scan_rate_hz only read at start
    path.write_text("/sim_bridge:\n  ros__parameters:\n    seed: 0\n    scan_rate_hz: 5.0\n")
    result = ros2("param", "load", "/sim_bridge", str(path))
    assert (result.returncode, result.stdout) == (0, "Set parameter seed successful\n")
    assert result.stderr == ("Set parameter scan_rate_hz failed: Trying to set a read-only "
                             "parameter: scan_rate_hz.\n")
    result = ros2("param", "set", "/sim_bridge", "seed", "-1")
    assert result.stderr == "Setting parameter failed: seed: must be >= 0\n"
    result = ros2("param", "get", "/nowhere", "seed")
    assert (result.returncode, result.stderr) == (1, "Node not found\n")


def test_service_list_type_and_call(bridge):
    result = ros2_until(["service", "list", "-t"],
                        lambda r: "/sim/reset [std_srvs/srv/Trigger]" in r.stdout, DISCOVERY_S)
    lines = result.stdout.splitlines()
    assert "/sim/reset [std_srvs/srv/Trigger]" in lines and lines == sorted(lines)
    assert "/sim_bridge/get_parameters [rcl_interfaces/srv/GetParameters]" in lines
    assert ros2("service", "type", "/sim/reset").stdout == "std_srvs/srv/Trigger\n"
    result = ros2("service", "type", "/no_such_service")
    assert (result.returncode, result.stdout, result.stderr) == (1, "", "")
    result = ros2("service", "call", "/sim/reset", "std_srvs/srv/Trigger")
    assert result.returncode == 0, result.stderr
    assert "requester: making request: std_srvs.srv.Trigger_Request()\n\n" in result.stdout
    assert re.search(r"^response:\nstd_srvs\.srv\.Trigger_Response\(success=True, ",
                     result.stdout, re.M), result.stdout
    result = ros2("service", "call", "/sim/reset", "std_srvs/srv/NoSuch")
    assert (result.returncode, result.stderr) == (1, "The passed service type is invalid\n")


def test_doctor_checks_and_reports(bridge):
    result = ros2("doctor")
    assert result.returncode == 0, result.stderr
    assert result.stdout == "\nAll 2 checks passed\n\n"
    assert "UserWarning: Publisher without subscriber detected on /scan.\n" in result.stderr
    result = ros2("doctor", "--report")
    assert "\n   QOS COMPATIBILITY LIST\n" in result.stdout
    nodes = result.stdout.split("\n   NODE LIST\n")[1]
    assert "node    : /sim_bridge\n" in nodes
    topics = result.stdout.split("\n   TOPIC LIST\n")[1]
    assert "topic               : /scan\npublisher count     : 1\n" in topics


def test_doctor_reports_a_qos_incompatible_pair(bridge):
    # a reliable subscriber to a best-effort publisher: the pair never connects
    pub = subprocess.Popen([ROS2, "topic", "pub", "/cli_doctor", "std_msgs/msg/Bool", "{}",
                            "--qos-reliability", "best_effort", "-r", "5"], env=ros_env(),
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sub = subprocess.Popen([ROS2, "topic", "echo", "/cli_doctor", "std_msgs/msg/Bool",
                            "--qos-reliability", "reliable"], env=ros_env(),
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        ros2_until(["topic", "info", "/cli_doctor"], lambda r: "Publisher count: 1\n" in
                   r.stdout and "Subscription count: 1\n" in r.stdout, BRIDGE_START_TIMEOUT_S)
        result = ros2_until(["doctor"], lambda r: "check(s) failed" in r.stdout, DISCOVERY_S)
        assert result.stdout == "\n1/2 check(s) failed\n\nFailed modules: middleware\n"
        assert ("UserWarning: ERROR: QoS compatibility error found on topic '/cli_doctor': "
                in result.stderr), result.stderr
        result = ros2_until(["doctor", "--report"], lambda r: "/cli_doctor" in r.stdout,
                            DISCOVERY_S)
        pairs = result.stdout.split("\n   QOS COMPATIBILITY LIST\n")[1]
        assert "topic [type]            : /cli_doctor [std_msgs/msg/Bool]\n" in pairs
    finally:
        for proc in (pub, sub):
            stop(proc)


# ----------------------------------------------------- topic type, find, bw, delay

def test_topic_type_and_find(bridge):
    assert ros2("topic", "type", "/scan").stdout == "sensor_msgs/msg/LaserScan\n"
    result = ros2("topic", "type", "/no_such_topic")
    assert (result.returncode, result.stdout) == (1, "")
    result = ros2_until(["topic", "find", "sensor_msgs/msg/Image"],
                        lambda r: r.stdout.count("\n") >= 2, DISCOVERY_S)
    assert result.stdout == "/camera/color/image_raw\n/camera/depth/image_raw\n"
    assert ros2("topic", "find", "sensor_msgs/msg/LaserScan", "-c").stdout == "1\n"


def test_topic_bw_of_scan(bridge):
    result = ros2("topic", "bw", "/scan", "--count", "2")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("Subscribed to [/scan]\n")
    found = re.findall(r"^([\d.]+) (B|KB|MB)/s from (\d+) messages\n\tMessage size mean: "
                       r"[\d.]+ \2 min: [\d.]+ \2 max: [\d.]+ \2$", result.stdout, re.M)
    assert len(found) == 2, result.stdout


def test_topic_delay_of_scan_in_sim_time(bridge):
    result = ros2("topic", "delay", "/scan", "--use-sim-time", "--count", "2")
    assert result.returncode == 0, result.stderr
    delays = [float(d) for d in re.findall(r"^average delay: (-?[\d.]+)$", result.stdout, re.M)]
    assert len(delays) == 2, result.stdout
    assert re.search(r"^\tmin: -?[\d.]+s max: -?[\d.]+s std dev: [\d.]+s window: \d+$",
                     result.stdout, re.M)
    assert abs(delays[-1]) < 1.0   # a scan is stamped with the sim time it was taken at


# ------------------------------------------------------------- pkg and interface

def test_pkg_list_executables_and_prefix():
    packages = ros2("pkg", "list").stdout.splitlines()
    assert "sim_bridge" in packages and "std_msgs" in packages and packages == sorted(packages)
    assert ros2("pkg", "executables", "sim_bridge").stdout == "sim_bridge sim_bridge_node\n"
    result = ros2("pkg", "executables", "navgrasp_bag", "--full-path")
    assert result.stdout.splitlines()[0].endswith("/lib/navgrasp_bag/recorder_node")
    result = ros2("pkg", "prefix", "sim_bridge")
    assert result.stdout.rstrip("\n").endswith("/install/sim_bridge")
    assert ros2("pkg", "prefix", "--share", "sim_bridge").stdout.rstrip().endswith(
        "/install/sim_bridge/share/sim_bridge")
    result = ros2("pkg", "prefix", "no_such_package_xyz")
    assert (result.returncode, result.stderr) == (1, "Package not found\n")
    result = ros2("pkg", "executables", "no_such_package_xyz")
    assert (result.returncode, result.stderr) == (1, "Package 'no_such_package_xyz' not found\n")


def test_interface_list_package_and_show():
    listing = ros2("interface", "list").stdout.splitlines()
    assert listing[0] == "Messages:" and "    sensor_msgs/msg/LaserScan" in listing
    assert "Services:" in listing and "    std_srvs/srv/Trigger" in listing
    assert ros2("interface", "package", "std_srvs").stdout == \
        "std_srvs/srv/Empty\nstd_srvs/srv/SetBool\nstd_srvs/srv/Trigger\n"
    result = ros2("interface", "package", "no_such_package_xyz")
    assert (result.returncode, result.stderr) == (1, "Unknown package 'no_such_package_xyz'\n")
    shown = ros2("interface", "show", "geometry_msgs/msg/PoseStamped").stdout
    assert shown.startswith("# A Pose with reference coordinate frame and timestamp\n\n"
                            "std_msgs/Header header\n\tbuiltin_interfaces/Time stamp\n"
                            "\t\tint32 sec\n\t\tuint32 nanosec\n\tstring frame_id\nPose pose\n"
                            "\tPoint position\n\t\tfloat64 x\n")
    assert ros2("interface", "show", "std_srvs/srv/SetBool", "--no-comments").stdout == \
        "bool data\n---\nbool success\nstring message\n"
    result = ros2("interface", "show", "std_msgs/msg/NoSuch")
    assert result.returncode == 1 and result.stderr.startswith("Could not find the interface")


def test_daemon_serves_listings_and_stops(bridge):
    ros2_until(["topic", "list"], lambda r: "/imu\n" in r.stdout, DISCOVERY_S)   # starts it
    assert ros2("daemon", "status").stdout == "The daemon is running\n"
    result = ros2("node", "list", "-a")
    assert [n for n in result.stdout.splitlines() if n.startswith("/_navgrasp_cli_daemon_")]
    assert ros2("daemon", "stop").stdout == "The daemon has been stopped\n"
    assert ros2("daemon", "status").stdout == "The daemon is not running\n"
    assert ros2("daemon", "stop").stdout == "The daemon is not running\n"
    result = ros2_until(["topic", "list", "--no-daemon"], lambda r: "/imu\n" in r.stdout,
                        DISCOVERY_S)
    assert "/imu" in result.stdout.splitlines()
    assert ros2("daemon", "status").stdout == "The daemon is not running\n"
    assert ros2("daemon", "start").stdout == "The daemon has been started\n"
    assert ros2("daemon", "start").stdout == "The daemon is already running\n"
