"""Unit tests of navgrasp_cli's ROS-free core: messages built in memory, no ROS graph."""
import ast
import math
import pathlib
import sys

import pytest
import yaml
from geometry_msgs.msg import TwistStamped, Vector3
from nav_msgs.msg import Path
from sensor_msgs.msg import Image, Imu, JointState, LaserScan
from std_msgs.msg import Byte, Empty, Header, String
from trajectory_msgs.msg import JointTrajectory

from navgrasp_cli.core.graph_text import (is_hidden, node_info_text, node_lines,
                                          split_node_name, topic_lines)
from navgrasp_cli.core.interfaces import InterfaceError, import_message, parse_type_name
from navgrasp_cli.core.msg_yaml import (FULL_LENGTH, FieldError, RenderOptions, fill_message,
                                        message_to_ordereddict, message_to_yaml, parse_values,
                                        render_record, select_field, uses_clock)
from navgrasp_cli.core.rate import NS_PER_S, RateMonitor, RateReport

CORE = pathlib.Path(__file__).resolve().parents[1] / "navgrasp_cli" / "core"
FORBIDDEN = ("rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs", "ament_index_python")
CLOCK = (1700000000, 250)


def fixed_now():
    return CLOCK


def scan() -> LaserScan:
    msg = LaserScan(angle_min=-1.5, range_max=5.0, ranges=[1.0, 2.5, math.inf])
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 12, 5, "lidar_link"
    return msg


# ------------------------------------------------------------------ message -> YAML

def test_nested_fields_are_indented_and_sequences_are_dash_lines():
    text = message_to_yaml(scan())
    assert text.startswith("header:\n  stamp:\n    sec: 12\n    nanosec: 5\n  frame_id: lidar_link\n"
                           "angle_min: -1.5\n")
    assert "\nranges:\n- 1.0\n- 2.5\n- .inf\nintensities: []\n" in text
    assert yaml.safe_load(text)["header"]["frame_id"] == "lidar_link"


def test_exact_yaml_of_small_messages():
    assert message_to_yaml(Vector3(x=1.0, y=-2.0, z=0.5)) == "x: 1.0\ny: -2.0\nz: 0.5\n"
    assert message_to_yaml(String(data="")) == "data: ''\n"
    assert message_to_yaml(JointState(name=["a", "b"])).endswith(
        "name:\n- a\n- b\nposition: []\nvelocity: []\neffort: []\n")
    assert message_to_yaml(Empty()) == "{}\n"
    assert message_to_yaml(Byte(data=b"A")) == "data: A\n"


def test_fixed_arrays_become_plain_floats():
    msg = Imu()
    msg.orientation_covariance[0] = 0.25
    plain = message_to_ordereddict(msg)["orientation_covariance"]
    assert plain == [0.25] + [0.0] * 8 and all(type(v) is float for v in plain)


def test_long_sequences_and_strings_are_truncated_like_ros2cli():
    image = Image(height=1, width=300, encoding="mono8", data=bytes(range(256)) + bytes(44))
    plain = message_to_ordereddict(image, RenderOptions(truncate_length=128))
    assert len(plain["data"]) == 129 and plain["data"][-1] == "..." and plain["data"][:2] == [0, 1]
    assert len(message_to_ordereddict(image, FULL_LENGTH)["data"]) == 300
    assert "\n- '...'\n" in message_to_yaml(image)
    assert message_to_ordereddict(String(data="x" * 200))["data"] == "x" * 128 + "..."


def test_no_arr_and_no_str_abbreviate():
    image = Image(data=bytes(7))
    options = RenderOptions(no_arr=True, no_str=True)
    plain = message_to_ordereddict(image, options)
    assert plain["data"] == "<sequence type: uint8, length: 7>"
    assert plain["encoding"] == "<string length: <0>>"
    assert message_to_ordereddict(Imu(), options)["orientation_covariance"] == "<array type: double[9]>"
    joints = message_to_ordereddict(JointState(name=["a", "b", "c"]), options)
    assert joints["name"] == "<sequence type: string, length: 3>"


def test_flow_style_puts_sequences_on_one_line_like_ros2cli():
    # ros2cli's mapping representer keeps mappings in block style; only lists flow
    assert message_to_yaml(JointState(name=["a", "b"]), flow_style=True).endswith(
        "name: [a, b]\nposition: []\nvelocity: []\neffort: []\n")


def test_field_selection_and_records():
    msg = scan()
    assert select_field(msg, "header.frame_id") == "lidar_link"
    assert render_record(select_field(msg, "header.frame_id")) == "lidar_link\n---\n"
    assert render_record(select_field(msg, "header.stamp")) == "sec: 12\nnanosec: 5\n---\n"
    with pytest.raises(FieldError, match="Invalid field 'header.nope'"):
        select_field(msg, "header.nope")
    with pytest.raises(FieldError):
        select_field(msg, "..")


# ------------------------------------------------------------------ YAML -> message

def test_fill_nested_fields_from_yaml():
    msg = fill_message(TwistStamped(), parse_values("{twist: {linear: {x: 0.2}, angular: {z: 1}}}"))
    assert (msg.twist.linear.x, msg.twist.angular.z, msg.twist.linear.y) == (0.2, 1.0, 0.0)
    assert type(msg.twist.angular.z) is float


def test_fill_sequences_of_messages_and_numbers():
    path = fill_message(Path(), {"header": {"frame_id": "map"},
                                 "poses": [{"pose": {"position": {"x": 1}}}, {}]})
    assert [p.pose.position.x for p in path.poses] == [1.0, 0.0]
    traj = fill_message(JointTrajectory(), {"joint_names": ["lift"],
                                            "points": [{"positions": [0.1, 2],
                                                        "time_from_start": {"sec": 1}}]})
    assert list(traj.points[0].positions) == [0.1, 2.0] and traj.points[0].time_from_start.sec == 1


def test_now_and_auto_use_the_injected_clock():
    header = fill_message(Header(), {"stamp": "now"}, now=fixed_now)
    assert (header.stamp.sec, header.stamp.nanosec) == CLOCK
    msg = fill_message(TwistStamped(), {"header": "auto"}, now=fixed_now)
    assert (msg.header.stamp.sec, msg.header.frame_id) == (CLOCK[0], "")
    assert uses_clock({"header": "auto"}) and not uses_clock({"data": "hello"})


def test_yaml_round_trip_gives_an_equal_message():
    original = scan()
    assert fill_message(LaserScan(), yaml.safe_load(message_to_yaml(original, FULL_LENGTH))) == original


@pytest.mark.parametrize("values, fragment", [
    ({"twist": {"linear": {"q": 1}}}, "'twist.linear.q'"),
    ({"twist": {"linear": {"x": "fast"}}}, "not a number"),
    ({"twist": 3}, "expected a mapping"),
    ({"header": {"stamp": {"sec": 2.5}}}, "not an integer"),
])
def test_bad_values_name_the_field(values, fragment):
    with pytest.raises(FieldError, match=fragment):
        fill_message(TwistStamped(), values)


def test_out_of_range_values_and_wrong_lengths_are_refused():
    with pytest.raises(FieldError, match="'height'.*out of range for uint32"):
        fill_message(Image(), {"height": -1})
    with pytest.raises(FieldError, match="'orientation_covariance': expected 9 values"):
        fill_message(Imu(), {"orientation_covariance": [0.0, 1.0]})


def test_parse_values():
    assert parse_values("") == {} and parse_values("{}") == {}
    assert parse_values("data: Hello World") == {"data": "Hello World"}
    with pytest.raises(FieldError, match="dictionary"):
        parse_values("[1, 2]")
    with pytest.raises(FieldError, match="not valid YAML"):
        parse_values("{a: [")


# ------------------------------------------------------------------ type names

def test_type_names():
    assert parse_type_name("geometry_msgs/msg/Twist") == ("geometry_msgs", "msg", "Twist")
    assert parse_type_name("geometry_msgs/Twist") == ("geometry_msgs", "msg", "Twist")
    assert import_message("sensor_msgs/msg/LaserScan") is LaserScan
    for bad in ("Twist", "a/b/c/d", "std_srvs/srv/Trigger", "no_such_pkg/msg/X",
                "std_msgs/msg/NoSuchType", "/msg/X"):
        with pytest.raises(InterfaceError, match="The passed message type is invalid"):
            import_message(bad)


# ------------------------------------------------------------------ rates

def test_rate_reports_once_a_second_in_ros2cli_format():
    monitor = RateMonitor(window_size=1000)
    period = NS_PER_S // 100
    reports = []
    for i in range(301):
        monitor.add(i * period)
        report = monitor.due_report()
        if report:
            reports.append(report)
    # the first interval starts the period: reports at 1.01 s and 2.01 s of arrivals
    assert [r.window for r in reports] == [101, 201]
    assert reports[-1].format() == ("average rate: 100.000\n"
                                    "\tmin: 0.010s max: 0.010s std dev: 0.00000s window: 201")


def test_rate_window_and_clock_reset():
    monitor = RateMonitor(window_size=3)
    for t in (0, 10, 30, 60, 100):
        monitor.add(t)
    stats = monitor.statistics()
    assert stats.window == 3 and (stats.min_s, stats.max_s) == (20e-9, 40e-9)
    monitor.add(5)   # clock went back: start over
    assert monitor.statistics() is None
    assert RateReport(0.5, 1.0, 3.0, 1.0, 2).format().startswith("average rate: 0.500\n\tmin: 1.000s")


# ------------------------------------------------------------------ graph text

def test_topic_and_node_lists():
    topics = [("/scan", ["sensor_msgs/msg/LaserScan"]), ("/_hidden/x", ["std_msgs/msg/Bool"]),
              ("/clock", ["rosgraph_msgs/msg/Clock"])]
    assert topic_lines(topics, False, False) == ["/clock", "/scan"]
    assert topic_lines(topics, True, True)[0] == "/_hidden/x [std_msgs/msg/Bool]"
    assert node_lines(["/sim_bridge", "/_cli_1", "/sim_bridge"], False) == ["/sim_bridge"]
    assert is_hidden("/a/_b") and not is_hidden("/a/b_")
    assert split_node_name("/ns/sub/node") == ("/ns/sub", "node")
    assert split_node_name("sim_bridge") == ("/", "sim_bridge")


def test_node_info_text_matches_ros2cli_layout():
    sections = [("Subscribers", [("/cmd_vel", ["geometry_msgs/msg/TwistStamped"])]),
                ("Publishers", [("/scan", ["sensor_msgs/msg/LaserScan"]), ("/_x", ["a/msg/B"])]),
                ("Service Clients", [])]
    assert node_info_text("/sim_bridge", sections, False) == (
        "/sim_bridge\n  Subscribers:\n    /cmd_vel: geometry_msgs/msg/TwistStamped\n"
        "  Publishers:\n    /scan: sensor_msgs/msg/LaserScan\n  Service Clients:\n\n")


# ------------------------------------------------------------------ boundaries

def test_core_modules_do_not_import_ros():
    offenders = []
    for path in sorted(CORE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module] if isinstance(node, ast.ImportFrom) and node.module else []
            offenders += [f"{path.name}: {n}" for n in names if n.split(".")[0] in FORBIDDEN]
    assert not offenders, offenders


def test_defers_to_a_real_ros2cli_when_importable(tmp_path, monkeypatch):
    from navgrasp_cli import main as cli_main
    package = tmp_path / "ros2cli"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "cli.py").write_text("def main():\n    return 'real ros2cli'\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv(cli_main.OWN_ENV, raising=False)
    monkeypatch.delitem(sys.modules, "ros2cli", raising=False)
    assert cli_main.main() == "real ros2cli"
    monkeypatch.setenv(cli_main.OWN_ENV, "1")
    assert cli_main.real_ros2cli_main() is None


def test_errors_are_one_line_on_stderr(capsys):
    from navgrasp_cli.main import run
    assert run(["run", "no_such_package_xyz", "exe"]) == 1
    assert capsys.readouterr().err == "Package 'no_such_package_xyz' not found\n"
    assert run(["run", "sim_bridge", "no_such_exe"]) == 1
    assert capsys.readouterr().err == "No executable found\n"
    assert run(["topic", "pub", "/x", "no_such_pkg/msg/X", "{}"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("The passed message type is invalid") and err.count("\n") == 1


def test_a_command_whose_ros2cli_package_is_missing_stays_ours(tmp_path, monkeypatch):
    # ros2cli importable, rosbag2's ros2bag not (no wheel): `ros2 bag` must still work
    from navgrasp_cli import main as cli_main
    for package, text in (("ros2cli", "def main():\n    return 'real ros2cli'\n"),
                          ("ros2topic", "")):
        (tmp_path / package).mkdir()
        (tmp_path / package / "__init__.py").write_text("")
        if text:
            (tmp_path / package / "cli.py").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv(cli_main.OWN_ENV, raising=False)
    for name in ("ros2cli", "ros2topic", "ros2bag"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    assert cli_main.real_ros2cli_main(["bag", "info", "x"]) is None
    assert cli_main.real_ros2cli_main(["param", "list"]) is None
    assert cli_main.real_ros2cli_main(["topic", "list"])() == "real ros2cli"
    monkeypatch.setattr(sys, "argv", ["ros2", "bag", "info", "/no/such/bag"])
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))   # no navgrasp_bag here
    assert cli_main.main() == 1   # ours: "navgrasp_bag is not installed", not ros2cli's


def test_bandwidth_report_units_and_window():
    from navgrasp_cli.core.stats import Bandwidth
    bw = Bandwidth(window=3)
    assert bw.report(0) is None
    for i in range(4):   # one every 0.1 s; the window keeps the last three: 306 B in 0.3 s
        bw.add(i * 100_000_000, 100 + i)
    assert bw.report(400_000_000) == ("1.02 KB/s from 3 messages\n"
                                      "\tMessage size mean: 0.10 KB min: 0.10 KB max: 0.10 KB")
    small = Bandwidth()
    small.add(0, 10)
    small.add(1_000_000_000, 10)
    assert small.report(2_000_000_000).startswith("10 B/s from 2 messages\n\tMessage size mean: 10 B")


def test_delay_report_and_no_new_messages():
    from navgrasp_cli.core.stats import Delay
    delay = Delay(window=2)
    assert delay.report() is None
    for receive, stamp in ((10, 0), (30, 0), (1_000_000_050, 1_000_000_000)):
        delay.add(receive, stamp)
    assert delay.report() == ("average delay: 0.000\n\tmin: 0.000s max: 0.000s "
                              "std dev: 0.00000s window: 2")
    assert delay.report() == "no new messages"


def test_doctor_report_padding_and_summary():
    from navgrasp_cli.core.report import checks_summary, report_text
    assert report_text("NODE LIST", [("node", "/a")]) == "\n   NODE LIST\nnode    : /a\n"
    assert report_text("X", [("subscriber count", 1), ("topic", "/t")]) == \
        "\n   X\nsubscriber count    : 1\ntopic               : /t\n"
    assert checks_summary([], 2) == "\nAll 2 checks passed\n\n"
    assert checks_summary(["middleware"], 2) == \
        "\n1/2 check(s) failed\n\nFailed modules: middleware\n"


def test_interface_show_nests_and_strips_comments():
    from navgrasp_cli.core.interface_text import show_text
    files = {"p/msg/Outer": "# top comment\n\nInner inner # trailing\nint32 n\n",
             "p/msg/Inner": "# inner comment\nfloat64 x # metres\n"}
    assert show_text("p/msg/Outer", files.__getitem__) == \
        "# top comment\n\nInner inner # trailing\n\tfloat64 x\nint32 n\n"
    assert show_text("p/msg/Outer", files.__getitem__, comments=False) == \
        "Inner inner\n\tfloat64 x\nint32 n\n"
    assert show_text("p/msg/Outer", files.__getitem__, nested_comments=True) == \
        "# top comment\n\nInner inner # trailing\n\t# inner comment\n\tfloat64 x # metres\nint32 n\n"
    with pytest.raises(ValueError, match="three parts"):
        show_text("p/Outer", files.__getitem__)


def test_tab_completion_of_commands_verbs_and_packages():
    import os
    import subprocess

    def complete(line: str) -> list:
        env = {**os.environ, "NAVGRASP_CLI_OWN": "1", "COMP_LINE": line,
               "COMP_POINT": str(len(line)), "_ARGCOMPLETE": "1", "_ARGCOMPLETE_IFS": "\n"}
        result = subprocess.run([sys.executable, "-c", "import os, sys\n"
                                 "from navgrasp_cli.main import run\n"
                                 "os.dup2(1, 8)\nsys.exit(run([]))"],
                                env=env, capture_output=True, text=True, timeout=60)
        return result.stdout.split()

    assert complete("ros2 pa") == ["param"]
    assert complete("ros2 param ") == ["describe", "dump", "get", "list", "load", "set"]
    assert complete("ros2 pkg executables sim_b") == ["sim_bridge"]
