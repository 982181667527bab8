"""`ros2 node list|info`, with ros2cli's arguments and output."""
from __future__ import annotations

import argparse
import sys
from typing import Callable, Dict, List, Tuple

from rclpy.action.graph import (get_action_client_names_and_types_by_node,
                                get_action_server_names_and_types_by_node)
from rclpy.node import NodeNameNonExistentError

from ..core.graph_text import node_info_text, node_lines, split_node_name
from ..errors import CliError
from .graph import (DISCOVERY_TIMEOUT_S, CliNode, add_no_daemon, add_spin_time, cli_errors,
                    graph_listing)

DUPLICATE_WARNING = ("WARNING: Be aware that there are nodes in the graph that share an exact "
                     "name, which can have unintended side effects.")


def add_list_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 node list`."""
    parser.add_argument("-a", "--all", action="store_true",
                        help="Display all nodes even hidden ones")
    parser.add_argument("-c", "--count-nodes", action="store_true",
                        help="Only display the number of nodes discovered")
    add_spin_time(parser)
    add_no_daemon(parser)


def list_main(args: argparse.Namespace) -> int:
    """Print the full names of the nodes in the graph, sorted."""
    names = graph_listing("nodes", args)
    lines = node_lines(names, args.all)
    if len(set(names)) != len(names):
        print(DUPLICATE_WARNING, file=sys.stderr)
    sys.stdout.write(f"{len(lines)}\n" if args.count_nodes else "".join(f"{n}\n" for n in lines))
    return 0


def add_info_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 node info`."""
    parser.add_argument("node_name", help="Fully qualified node name to request information")
    parser.add_argument("--include-hidden", action="store_true",
                        help="Display hidden topics, services, and actions as well")


def _sections(cli: CliNode, name: str, namespace: str) -> List[Tuple[str, list]]:
    """The node's endpoints, section by section, as (title, [(name, types)])."""
    node = cli.node
    return [
        ("Subscribers", node.get_subscriber_names_and_types_by_node(name, namespace)),
        ("Publishers", node.get_publisher_names_and_types_by_node(name, namespace)),
        ("Service Servers", node.get_service_names_and_types_by_node(name, namespace)),
        ("Service Clients", node.get_client_names_and_types_by_node(name, namespace)),
        ("Action Servers", get_action_server_names_and_types_by_node(node, name, namespace)),
        ("Action Clients", get_action_client_names_and_types_by_node(node, name, namespace)),
    ]


def _frozen(sections: List[Tuple[str, list]]) -> tuple:
    return tuple((title, tuple((n, tuple(t)) for n, t in sorted(entries)))
                 for title, entries in sections)


def info_main(args: argparse.Namespace) -> int:
    """Print a node's subscribers, publishers, services and actions."""
    target = args.node_name if args.node_name.startswith("/") else "/" + args.node_name
    namespace, name = split_node_name(target)
    with CliNode() as cli:
        if not cli.spin_until(lambda: target in cli.node_names(), DISCOVERY_TIMEOUT_S):
            raise CliError(f"Unable to find node '{target}'")
        try:
            cli.settle(lambda: _frozen(_sections(cli, name, namespace)), min_s=0.0)
            sections = _sections(cli, name, namespace)
        except NodeNameNonExistentError:
            raise CliError(f"Unable to find node '{target}'") from None
        count = cli.node_names().count(target)
    if count > 1:
        print(f"There are {count} nodes in the graph with the exact name \"{target}\". "
              "You are seeing information about only one of them.", file=sys.stderr)
    sys.stdout.write(node_info_text(target, sections, args.include_hidden))
    return 0


VERBS: Dict[str, Tuple[str, Callable, Callable]] = {
    "info": ("Output information about a node", add_info_arguments, cli_errors(info_main)),
    "list": ("Output a list of available nodes", add_list_arguments, cli_errors(list_main)),
}
