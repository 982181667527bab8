"""`ros2 topic list|echo|hz|info|pub|type|find|bw|delay`, with ros2cli's arguments and output.

Own additions (documented in --help and README): `hz`, `bw` and `delay --count N` stop
after N reports.
"""
from __future__ import annotations

import argparse
import copy
import sys
import time
from typing import Callable, Dict, Optional, Tuple

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSPresetProfiles, QoSProfile,
                       ReliabilityPolicy, qos_profile_sensor_data)

from ..core.graph_text import topic_lines
from ..core.interfaces import import_message
from ..core.msg_yaml import (DEFAULT_TRUNCATE_LENGTH, RenderOptions, fill_message,
                             parse_values, render_record, select_field, uses_clock)
from ..core.rate import DEFAULT_WINDOW_SIZE, RateMonitor
from ..core.stats import DEFAULT_WINDOW_SIZE as STATS_WINDOW_SIZE
from ..core.stats import Bandwidth, Delay
from ..errors import CliError
from .graph import (DISCOVERY_TIMEOUT_S, CliNode, add_no_daemon, add_spin_time, cli_errors,
                    graph_listing)

HZ_POLL_S = 0.1              # how often hz checks whether a report is due
REPORT_PERIOD_S = 1.0        # bw and delay report once a wall second, as ros2cli
DEFAULT_PUB_RATE_HZ = 1.0    # ros2cli's pub default
DEFAULT_KEEP_ALIVE_S = 0.1   # pub: keep the publisher this long after the last message
WAIT_LOG_PERIOD_S = 1.0      # pub: repeat the 'Waiting for ...' line this often
RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE,
               "best_effort": ReliabilityPolicy.BEST_EFFORT,
               "system_default": ReliabilityPolicy.SYSTEM_DEFAULT}
DURABILITY = {"transient_local": DurabilityPolicy.TRANSIENT_LOCAL,
              "volatile": DurabilityPolicy.VOLATILE,
              "system_default": DurabilityPolicy.SYSTEM_DEFAULT}
HISTORY = {"keep_last": HistoryPolicy.KEEP_LAST, "keep_all": HistoryPolicy.KEEP_ALL,
           "system_default": HistoryPolicy.SYSTEM_DEFAULT}
PRESETS = tuple(k for k in QoSPresetProfiles.short_keys() if k != "unknown")


def _write(text: str) -> None:
    sys.stdout.write(text)
    sys.stdout.flush()


def _non_negative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError("must be a non-negative integer")
    return value


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError("must be a positive integer")
    return value


def _positive_float(text: str) -> float:
    value = float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError("must be greater than zero")
    return value


def _add_qos(parser: argparse.ArgumentParser, preset: str) -> None:
    parser.add_argument("--qos-profile", choices=PRESETS, default=preset,
                        help=f"Quality of service preset profile (default: {preset})")
    parser.add_argument("--qos-depth", type=_non_negative_int, help="Queue size setting")
    parser.add_argument("--qos-history", choices=sorted(HISTORY), help="History setting")
    parser.add_argument("--qos-reliability", choices=sorted(RELIABILITY),
                        help="Reliability setting")
    parser.add_argument("--qos-durability", choices=sorted(DURABILITY),
                        help="Durability setting")


def _explicit_qos(args: argparse.Namespace) -> bool:
    return any(getattr(args, name) is not None for name in
               ("qos_depth", "qos_history", "qos_reliability", "qos_durability"))


def _qos_from_args(args: argparse.Namespace) -> QoSProfile:
    """The preset, with each --qos-* option given on the command line applied."""
    # a copy: the presets are rclpy's module-level profiles
    profile = copy.copy(QoSPresetProfiles.get_from_short_key(args.qos_profile))
    if args.qos_history is not None:
        profile.history = HISTORY[args.qos_history]
    if args.qos_depth is not None:
        profile.depth = args.qos_depth
    if args.qos_reliability is not None:
        profile.reliability = RELIABILITY[args.qos_reliability]
    if args.qos_durability is not None:
        profile.durability = DURABILITY[args.qos_durability]
    return profile


def _adapted_qos(cli: CliNode, topic: str, profile: QoSProfile) -> QoSProfile:
    """profile made reliable / transient_local where every publisher offers it (as ros2cli)."""
    infos = cli.node.get_publishers_info_by_topic(topic)
    if not infos:
        return profile
    reliable = [i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos]
    latched = [i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos]
    profile.reliability = ReliabilityPolicy.RELIABLE if all(reliable) \
        else ReliabilityPolicy.BEST_EFFORT
    profile.durability = DurabilityPolicy.TRANSIENT_LOCAL if all(latched) \
        else DurabilityPolicy.VOLATILE
    if any(reliable) and not all(reliable):
        print("Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE. "
              "Falling back to QoSReliabilityPolicy.BEST_EFFORT as it will connect to all "
              "publishers", file=sys.stderr)
    if any(latched) and not all(latched):
        print("Some, but not all, publishers are offering QoSDurabilityPolicy.TRANSIENT_LOCAL. "
              "Falling back to QoSDurabilityPolicy.VOLATILE as it will connect to all "
              "publishers", file=sys.stderr)
    return profile


def _single_type(topic: str, types) -> str:
    if len(types) != 1:
        raise CliError(f"Topic '{topic}' has more than one type ({', '.join(types)}): "
                       "pass the message type")
    return types[0]


# ------------------------------------------------------------------------- list

def add_list_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic list`."""
    add_spin_time(parser)
    add_no_daemon(parser)
    parser.add_argument("-t", "--show-types", action="store_true",
                        help="Additionally show the topic type")
    parser.add_argument("-c", "--count-topics", action="store_true",
                        help="Only display the number of topics discovered")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="Consider hidden topics as well")


def list_main(args: argparse.Namespace) -> int:
    """Print the topic names (and types), sorted."""
    lines = topic_lines(graph_listing("topics", args), args.show_types, args.include_hidden_topics)
    _write(f"{len(lines)}\n" if args.count_topics else "".join(f"{line}\n" for line in lines))
    return 0


# ------------------------------------------------------------------------- echo

def add_echo_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic echo`."""
    parser.add_argument("topic_name", help="Name of the ROS topic to listen to (e.g. '/chatter')")
    parser.add_argument("message_type", nargs="?",
                        help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    _add_qos(parser, "sensor_data")
    parser.add_argument("--field", help="Echo a selected field of a message. Use '.' to select "
                        "sub-fields (e.g. 'header.frame_id')")
    parser.add_argument("--full-length", "-f", action="store_true",
                        help="Output all elements of arrays, bytes and strings longer than "
                             "--truncate-length")
    parser.add_argument("--truncate-length", "-l", type=_non_negative_int,
                        default=DEFAULT_TRUNCATE_LENGTH,
                        help="The length to truncate arrays, bytes and strings to "
                             f"(default: {DEFAULT_TRUNCATE_LENGTH})")
    parser.add_argument("--no-arr", action="store_true",
                        help="Don't print array fields of messages")
    parser.add_argument("--no-str", action="store_true",
                        help="Don't print string fields of messages")
    parser.add_argument("--flow-style", action="store_true",
                        help="Print collections in the flow style")
    parser.add_argument("--once", action="store_true",
                        help="Print the first message received and then exit")
    parser.add_argument("--timeout", type=_positive_float,
                        help="Stop after this many seconds (exit 0)")


def echo_main(args: argparse.Namespace) -> int:
    """Print each message as YAML followed by '---' until Ctrl-C, --once or --timeout."""
    if args.field is not None and not [p for p in args.field.split(".") if p]:
        raise CliError(f"Invalid field value '{args.field}'")
    options = RenderOptions(truncate_length=None if args.full_length else args.truncate_length,
                            no_arr=args.no_arr, no_str=args.no_str)
    with CliNode() as cli:
        if args.message_type:
            msg_type = import_message(args.message_type)
        else:
            if not cli.spin_until(lambda: cli.topic_types(args.topic_name), DISCOVERY_TIMEOUT_S):
                raise CliError(f"Could not determine the type for the passed topic "
                               f"'{args.topic_name}' (not seen in {DISCOVERY_TIMEOUT_S:g} s)")
            msg_type = import_message(_single_type(args.topic_name,
                                                   cli.topic_types(args.topic_name)))
        if _explicit_qos(args):
            qos = _qos_from_args(args)
        else:
            cli.spin_until(lambda: cli.node.count_publishers(args.topic_name) > 0,
                           DISCOVERY_TIMEOUT_S if args.message_type else 0.0)
            qos = _adapted_qos(cli, args.topic_name, _qos_from_args(args))
        received = []

        def on_message(msg) -> None:
            value = select_field(msg, args.field) if args.field else msg
            if args.once and received:
                return
            _write(render_record(value, options, args.flow_style))
            received.append(True)

        cli.node.create_subscription(msg_type, args.topic_name, on_message, qos)
        deadline = None if args.timeout is None else time.monotonic() + args.timeout
        while not (args.once and received):
            if deadline is not None and time.monotonic() >= deadline:
                break
            cli.spin_once()
    return 0


# --------------------------------------------------------------------------- hz

def add_hz_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic hz` (plus --count, our own)."""
    parser.add_argument("topic_name", help="Name of the ROS topic to listen to (e.g. '/chatter')")
    parser.add_argument("--window", "-w", dest="window_size", type=_positive_int,
                        default=DEFAULT_WINDOW_SIZE,
                        help="window size, in # of messages, for calculating rate "
                             f"(default: {DEFAULT_WINDOW_SIZE})")
    parser.add_argument("--wall-time", action="store_true",
                        help="accepted for ros2cli compatibility: rates always use the "
                             "monotonic wall clock here")
    parser.add_argument("--count", "-n", type=_positive_int,
                        help="(navgrasp_cli) stop after this many reports; default: until Ctrl-C")


def hz_main(args: argparse.Namespace) -> int:
    """Print the rate statistics once a second (of arrivals) until Ctrl-C or --count."""
    with CliNode() as cli:
        msg_type = import_message(_single_type(args.topic_name,
                                               cli.wait_for_topic(args.topic_name)))
        monitor = RateMonitor(args.window_size)
        # raw: only the arrival time matters, so nothing is deserialized
        cli.node.create_subscription(msg_type, args.topic_name,
                                     lambda _data: monitor.add(time.monotonic_ns()),
                                     qos_profile_sensor_data, raw=True)
        reports = 0
        while args.count is None or reports < args.count:
            cli.spin_once(HZ_POLL_S)
            report = monitor.due_report()
            if report is not None:
                _write(report.format() + "\n")
                reports += 1
    return 0


# ------------------------------------------------------------------------- info

def add_info_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic info`."""
    parser.add_argument("topic_name", help="Name of the ROS topic to get info (e.g. '/chatter')")
    parser.add_argument("--verbose", "-v", action="store_true",
                        help="Prints detailed information like the node name, node namespace, "
                             "topic type, GUID and QoS Profile of the publishers and "
                             "subscribers to this topic")
    add_spin_time(parser)


def info_main(args: argparse.Namespace) -> int:
    """Type and endpoint counts of a topic (-v: every endpoint with its QoS)."""
    topic = args.topic_name
    with CliNode() as cli:
        cli.wait_for_topic(topic)
        cli.settle(lambda: cli.endpoint_snapshot(topic), min_s=args.spin_time)
        types = cli.topic_types(topic) or []
        pubs = cli.node.get_publishers_info_by_topic(topic)
        subs = cli.node.get_subscriptions_info_by_topic(topic)
    end = "\n\n" if args.verbose else "\n"
    out = [f"Type: {types[0] if len(types) == 1 else types}{end}",
           f"Publisher count: {len(pubs)}{end}"]
    if args.verbose:
        out += [f"{info}{end}" for info in pubs]
    out.append(f"Subscription count: {len(subs)}{end}")
    if args.verbose:
        out += [f"{info}{end}" for info in subs]
    _write("".join(out))
    return 0


# -------------------------------------------------------------------------- pub

def add_pub_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic pub`."""
    parser.add_argument("topic_name", help="Name of the ROS topic to publish to (e.g. '/chatter')")
    parser.add_argument("message_type", help="Type of the ROS message (e.g. 'std_msgs/String')")
    parser.add_argument("values", nargs="?", default="{}",
                        help="Values to fill the message with in YAML format (e.g. 'data: "
                             "Hello World'), otherwise the message is published with default "
                             "values; 'now' fills a Time field, 'auto' a Header")
    parser.add_argument("-r", "--rate", metavar="N", type=float, default=DEFAULT_PUB_RATE_HZ,
                        help=f"Publishing rate in Hz (default: {DEFAULT_PUB_RATE_HZ:g})")
    parser.add_argument("-p", "--print", metavar="N", dest="print_nth", type=_non_negative_int,
                        default=1, help="Only print every N-th published message (0: never)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-1", "--once", action="store_true", help="Publish one message and exit")
    group.add_argument("-t", "--times", type=_non_negative_int, default=0,
                       help="Publish this number of times and then exit (0: until Ctrl-C)")
    parser.add_argument("-w", "--wait-matching-subscriptions", type=_non_negative_int,
                        help="Wait until this many matching subscriptions; default 1 with "
                             "--once / --times, otherwise 0")
    parser.add_argument("--max-wait-time-secs", type=_positive_float,
                        help="Give up waiting for subscriptions after this many seconds")
    parser.add_argument("--keep-alive", metavar="N", type=float, default=DEFAULT_KEEP_ALIVE_S,
                        help="Keep the publisher alive N seconds after the last message "
                             f"(default: {DEFAULT_KEEP_ALIVE_S:g})")
    parser.add_argument("-n", "--node-name", help="Name of the created publishing node")
    _add_qos(parser, "default")


def _now() -> Tuple[int, int]:
    """(sec, nanosec) of the system clock (what a node's clock reads without sim time)."""
    return divmod(time.time_ns(), 1_000_000_000)


def pub_main(args: argparse.Namespace) -> int:
    """Publish the message built from the YAML at --rate, --times / --once or until Ctrl-C."""
    if args.rate <= 0:
        raise CliError("rate must be greater than zero")
    msg_type = import_message(args.message_type)
    values = parse_values(args.values)

    def build() -> object:
        return fill_message(msg_type(), values, now=_now)

    msg = build()   # field errors before anything joins the graph
    times = 1 if args.once else args.times
    wait_for = args.wait_matching_subscriptions
    if wait_for is None:
        wait_for = 1 if times else 0
    qos = _qos_from_args(args)
    with CliNode(args.node_name) as cli:
        pub = cli.node.create_publisher(msg_type, args.topic_name, qos)
        _wait_for_subscriptions(cli, pub, wait_for, args.max_wait_time_secs)
        _write("publisher: beginning loop\n")
        period = 1.0 / args.rate
        count, next_at = 0, time.monotonic()
        restamp = uses_clock(values)
        while times == 0 or count < times:
            if restamp and count:
                msg = build()
            pub.publish(msg)
            count += 1
            if args.print_nth and count % args.print_nth == 0:
                _write(f"publishing #{count}: {msg!r}\n\n")
            if times and count >= times:
                break
            next_at += period
            cli.spin_for(max(0.0, next_at - time.monotonic()))
        cli.spin_for(args.keep_alive)
    return 0


def _wait_for_subscriptions(cli: CliNode, pub, wanted: int, max_wait_s: Optional[float]) -> None:
    """Poll until pub matches `wanted` subscriptions, printing a line each second."""
    start = time.monotonic()
    last_log: Optional[float] = None
    while pub.get_subscription_count() < wanted:
        now = time.monotonic()
        if max_wait_s is not None and now - start > max_wait_s:
            raise CliError(f"Timed out waiting for subscribers: Expected {wanted} subscribers "
                           f"but only got {pub.get_subscription_count()} subscribers")
        if last_log is None or now - last_log >= WAIT_LOG_PERIOD_S:
            _write(f"Waiting for at least {wanted} matching subscription(s)...\n")
            last_log = now
        cli.spin_once()


# ------------------------------------------------------------------- type, find

def add_type_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic type`."""
    parser.add_argument("topic_name", help="Name of the ROS topic to get type (e.g. '/chatter')")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="Consider hidden topics as well")


def type_main(args: argparse.Namespace) -> int:
    """The topic's type(s); exit 1 without a word when it is not in the graph (ros2cli)."""
    with CliNode() as cli:
        cli.spin_until(lambda: cli.topic_types(args.topic_name) is not None, DISCOVERY_TIMEOUT_S)
        types = cli.topic_types(args.topic_name)
    if types is None:
        return 1
    _write("".join(f"{t}\n" for t in types))
    return 0


def add_find_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic find`."""
    add_spin_time(parser)
    add_no_daemon(parser)
    parser.add_argument("topic_type", help="Name of the ROS topic type to filter for (e.g. "
                        "'std_msgs/msg/String')")
    parser.add_argument("-c", "--count-topics", action="store_true",
                        help="Only display the number of topics discovered")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="Consider hidden topics as well")


def find_main(args: argparse.Namespace) -> int:
    """The topics of that type, sorted."""
    topics = graph_listing("topics", args)
    names = topic_lines(topics, False, args.include_hidden_topics)
    found = [n for n in names if args.topic_type in dict(topics).get(n, [])]
    _write(f"{len(found)}\n" if args.count_topics else "".join(f"{n}\n" for n in found))
    return 0


# ---------------------------------------------------------------- bw and delay

def _add_window_and_count(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--window", "-w", type=_positive_int, default=STATS_WINDOW_SIZE,
                        help="maximum window size, in # of messages, for calculating rate "
                             f"(default: {STATS_WINDOW_SIZE})")
    parser.add_argument("--count", "-n", type=_positive_int,
                        help="(navgrasp_cli) stop after this many reports; default: until Ctrl-C")
    parser.add_argument("-s", "--use-sim-time", action="store_true",
                        help="Enable ROS simulation time (/clock)")


def add_bw_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic bw`."""
    parser.add_argument("topic", help="Topic name to monitor for bandwidth utilization")
    _add_window_and_count(parser)


def _report_each_second(cli: CliNode, report: Callable[[], Optional[str]],
                        count: Optional[int]) -> None:
    """Print report() (when not None) once a second of wall time until count reports."""
    reports = 0
    next_at = time.monotonic() + REPORT_PERIOD_S
    while count is None or reports < count:
        cli.spin_once(HZ_POLL_S)
        if time.monotonic() >= next_at:
            next_at += REPORT_PERIOD_S
            text = report()
            if text is not None:
                _write(text + "\n")
                reports += 1


def bw_main(args: argparse.Namespace) -> int:
    """'Subscribed to [topic]', then each second the bytes per second of the last window."""
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        msg_type = import_message(_single_type(args.topic, cli.wait_for_topic(args.topic)))
        stats = Bandwidth(args.window)
        clock = cli.node.get_clock()
        cli.node.create_subscription(msg_type, args.topic,
                                     lambda data: stats.add(clock.now().nanoseconds, len(data)),
                                     qos_profile_sensor_data, raw=True)
        _write(f"Subscribed to [{args.topic}]\n")
        _report_each_second(cli, lambda: stats.report(clock.now().nanoseconds), args.count)
    return 0


def add_delay_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 topic delay`."""
    parser.add_argument("topic", help="Topic name to calculate the delay for")
    _add_window_and_count(parser)


def delay_main(args: argparse.Namespace) -> int:
    """Each second, the receive time (the node's clock: --use-sim-time for /clock) minus the
    header stamps of the last window."""
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        msg_type = import_message(_single_type(args.topic, cli.wait_for_topic(args.topic)))
        if "header" not in msg_type.get_fields_and_field_types():
            raise CliError("msg does not have header")
        stats = Delay(args.window)
        clock = cli.node.get_clock()

        def on_message(msg) -> None:
            now = clock.now().nanoseconds
            if now:   # before the first /clock, sim time reads 0
                stats.add(now, msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)

        cli.node.create_subscription(msg_type, args.topic, on_message, qos_profile_sensor_data)
        _report_each_second(cli, stats.report, args.count)
    return 0


# ----------------------------------------------------------------------- wiring

VERBS: Dict[str, Tuple[str, Callable, Callable]] = {
    "bw": ("Display bandwidth used by topic", add_bw_arguments, cli_errors(bw_main)),
    "delay": ("Display delay of topic from timestamp in header", add_delay_arguments,
              cli_errors(delay_main)),
    "find": ("Output a list of available topics of a given type", add_find_arguments,
             cli_errors(find_main)),
    "type": ("Print a topic's type", add_type_arguments, cli_errors(type_main)),
    "echo": ("Output messages from a topic", add_echo_arguments, cli_errors(echo_main)),
    "hz": ("Print the average publishing rate to screen", add_hz_arguments, cli_errors(hz_main)),
    "info": ("Print information about a topic", add_info_arguments, cli_errors(info_main)),
    "list": ("Output a list of available topics", add_list_arguments, cli_errors(list_main)),
    "pub": ("Publish a message to a topic", add_pub_arguments, cli_errors(pub_main)),
}
