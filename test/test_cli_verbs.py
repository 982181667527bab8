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

from cli_testing import BRIDGE_START_TIMEOUT_S, ROS2, Bridge, ros2, ros2_until, ros_env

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


def records(text: str):
    """The YAML documents of an echo output."""
    return [yaml.safe_load(doc) for doc in text.split("---\n") if doc.strip()]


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


def test_topic_echo_streams_until_ctrl_c(bridge, tmp_path):
    out = tmp_path / "echo.txt"
    with open(out, "w") as fh:
        proc = subprocess.Popen([ROS2, "topic", "echo", "/imu", "--field", "header.frame_id"],
                                env=ros_env(), stdout=fh, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + DISCOVERY_S
        while out.read_text().count("---") < ECHO_RECORDS and time.monotonic() < deadline:
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(10) == INTERRUPTED
    assert out.read_text().startswith("imu_link\n---\nimu_link\n---\n")


def test_topic_hz_of_imu_is_100_hz(bridge):
    result = ros2("topic", "hz", "/imu", "--count", "2")
    assert result.returncode == 0, result.stderr
    rates = [float(r) for r in re.findall(r"^average rate: ([\d.]+)$", result.stdout, re.M)]
    assert len(rates) == 2, result.stdout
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
