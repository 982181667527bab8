"""`ros2 service list|type|call`, with ros2cli's arguments, output and exit codes."""
from __future__ import annotations

import argparse
import sys
import time
from typing import Callable, Dict, Tuple

from ..core.graph_text import topic_lines
from ..core.interfaces import import_service
from ..core.msg_yaml import fill_message, parse_values
from ..errors import CliError
from .graph import (DISCOVERY_TIMEOUT_S, CliNode, add_no_daemon, add_spin_time, cli_errors,
                    graph_listing)


def _write(text: str) -> None:
    sys.stdout.write(text)
    sys.stdout.flush()


def _services(cli: CliNode):
    return cli.node.get_service_names_and_types()


def add_list_arguments(parser: argparse.ArgumentParser) -> None:
    add_spin_time(parser)
    add_no_daemon(parser)
    parser.add_argument("-t", "--show-types", action="store_true",
                        help="Additionally show the service type")
    parser.add_argument("-c", "--count-services", action="store_true",
                        help="Only display the number of services discovered")
    parser.add_argument("--include-hidden-services", action="store_true",
                        help="Consider hidden services as well")


def list_main(args: argparse.Namespace) -> int:
    """The service names (and types), sorted."""
    lines = topic_lines(graph_listing("services", args), args.show_types,
                        args.include_hidden_services)
    _write(f"{len(lines)}\n" if args.count_services else "".join(f"{x}\n" for x in lines))
    return 0


def add_type_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("service_name",
                        help="Name of the ROS service to get type (e.g. '/talker/list_parameters')")
    parser.add_argument("--include-hidden-services", action="store_true",
                        help="Consider hidden services as well")


def type_main(args: argparse.Namespace) -> int:
    """The service's type(s); exit 1 without a word when it is not in the graph (ros2cli)."""
    with CliNode() as cli:
        cli.spin_until(lambda: args.service_name in dict(_services(cli)), DISCOVERY_TIMEOUT_S)
        types = dict(_services(cli)).get(args.service_name)
    if types is None:
        return 1
    _write("".join(f"{t}\n" for t in types))
    return 0


def add_call_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("service_name", help="Name of the ROS service to call to (e.g. "
                        "'/add_two_ints')")
    parser.add_argument("service_type", help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
    parser.add_argument("values", nargs="?", default="{}",
                        help="Values to fill the service request with in YAML format (e.g. "
                             "'{a: 1, b: 2}'), otherwise the service request will be "
                             "published with default values")
    parser.add_argument("-r", "--rate", metavar="N", type=float,
                        help="Repeat the call at a specific rate in Hz")


def call_main(args: argparse.Namespace) -> int:
    """'requester: making request: <repr>' then 'response:' and the response's repr, once
    (or at --rate until Ctrl-C)."""
    if args.rate is not None and args.rate <= 0:
        raise CliError("rate must be greater than zero")
    srv = import_service(args.service_type)
    request = srv.Request()
    try:
        fill_message(request, parse_values(args.values))
    except ValueError as exc:
        raise CliError(f"Failed to populate field: {exc}") from exc
    with CliNode() as cli:
        client = cli.node.create_client(srv, args.service_name)
        if not client.service_is_ready():
            _write("waiting for service to become available...\n")
            cli.spin_until(client.service_is_ready, float("inf"))
        while True:
            _write(f"requester: making request: {request!r}\n\n")
            started = time.monotonic()
            future = client.call_async(request)
            cli.spin_until(future.done, float("inf"))
            if future.result() is None:
                raise CliError(f"Exception while calling service: {future.exception()!r}")
            _write(f"response:\n{future.result()!r}\n\n")
            if args.rate is None:
                return 0
            cli.spin_for(max(0.0, started + 1.0 / args.rate - time.monotonic()))


VERBS: Dict[str, Tuple[str, Callable, Callable]] = {
    "call": ("Call a service", add_call_arguments, cli_errors(call_main)),
    "list": ("Output a list of available services", add_list_arguments, cli_errors(list_main)),
    "type": ("Output a service's type", add_type_arguments, cli_errors(type_main)),
}
