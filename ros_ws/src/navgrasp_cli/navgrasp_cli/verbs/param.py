"""`ros2 param list|get|set|dump|describe|load`, with ros2cli's arguments, output and exit
codes, through the nodes' parameter services (rclpy's AsyncParameterClient).

Without a daemon, --timeout (ros2cli: seconds to wait for the node, default 1) is at least
graph.DISCOVERY_TIMEOUT_S here: discovery alone takes up to 3.3 s.
"""
from __future__ import annotations

import argparse
import re
import sys
from typing import Callable, Dict, List, Tuple

import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import (get_parameter_value, parameter_dict_from_yaml_file,
                             parameter_value_to_python)
from rclpy.parameter_client import AsyncParameterClient

from ..core.graph_text import is_hidden
from ..errors import CliError
from .graph import DEFAULT_SPIN_TIME_S, DISCOVERY_TIMEOUT_S, CliNode, cli_errors

SERVICE_TIMEOUT_S = 5.0   # ros2cli waits this long for a node's parameter services
NODE_NOT_FOUND = "Node not found"
SEPARATOR = "."           # nested parameter names, as in a params file
TYPE_NAMES = {
    ParameterType.PARAMETER_BOOL: "boolean", ParameterType.PARAMETER_INTEGER: "integer",
    ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_STRING: "string",
    ParameterType.PARAMETER_BYTE_ARRAY: "byte array",
    ParameterType.PARAMETER_BOOL_ARRAY: "boolean array",
    ParameterType.PARAMETER_INTEGER_ARRAY: "integer array",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double array",
    ParameterType.PARAMETER_STRING_ARRAY: "string array",
    ParameterType.PARAMETER_NOT_SET: "not set",
}
GET_LABELS = {
    ParameterType.PARAMETER_BOOL: "Boolean value is:",
    ParameterType.PARAMETER_INTEGER: "Integer value is:",
    ParameterType.PARAMETER_DOUBLE: "Double value is:",
    ParameterType.PARAMETER_STRING: "String value is:",
    ParameterType.PARAMETER_BYTE_ARRAY: "Byte values are:",
    ParameterType.PARAMETER_BOOL_ARRAY: "Boolean values are:",
    ParameterType.PARAMETER_INTEGER_ARRAY: "Integer values are:",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "Double values are:",
    ParameterType.PARAMETER_STRING_ARRAY: "String values are:",
}


def absolute(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def _add_node(parser: argparse.ArgumentParser, optional: bool = False) -> None:
    parser.add_argument("node_name", nargs="?" if optional else None,
                        help="Name of the ROS node")
    parser.add_argument("--include-hidden-nodes", action="store_true",
                        help="Consider hidden nodes as well")


def _add_timeout(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--timeout", metavar="N", type=int, default=1,
                        help="Wait for N seconds until node becomes available (default "
                             f"%(default)s sec; at least {DISCOVERY_TIMEOUT_S:g} s here, "
                             "without a daemon)")


def _find_node(cli: CliNode, name: str, timeout_s: float) -> None:
    if not cli.spin_until(lambda: name in cli.node_names(), max(timeout_s, DISCOVERY_TIMEOUT_S)):
        raise CliError(NODE_NOT_FOUND)


def _call(cli: CliNode, node_name: str, request: Callable[[AsyncParameterClient], object]):
    """The response of one parameter service call to node_name; CliError when its services
    do not answer."""
    client = AsyncParameterClient(cli.node, node_name)
    if not client.wait_for_services(timeout_sec=SERVICE_TIMEOUT_S):
        raise CliError("Wait for service timed out waiting for parameter services for node "
                       f"{node_name}")
    future = request(client)
    cli.spin_until(future.done, SERVICE_TIMEOUT_S)
    if not future.done() or future.result() is None:
        raise CliError(f"Exception while calling service of node '{node_name}': "
                       f"{future.exception() if future.done() else 'no answer'}")
    return future.result()


def _python_value(value) -> object:
    return parameter_value_to_python(value)


# ------------------------------------------------------------------------- list

def add_list_arguments(parser: argparse.ArgumentParser) -> None:
    _add_node(parser, optional=True)
    parser.add_argument("--spin-time", type=float, default=DEFAULT_SPIN_TIME_S,
                        help="Spin time to wait for discovery, in seconds")
    parser.add_argument("--filter", help="Only parameters matching the regex expression")
    parser.add_argument("--param-prefixes", nargs="+", default=[],
                        help="Only list parameters with the provided prefixes")
    parser.add_argument("--param-type", action="store_true",
                        help="Print parameter types with parameter names")


def list_main(args: argparse.Namespace) -> int:
    """'  name' per parameter, sorted; without a node, each node's list under '/node:'."""
    pattern = re.compile(args.filter) if args.filter else None
    out: List[str] = []
    with CliNode() as cli:
        if args.node_name:
            target = absolute(args.node_name)
            _find_node(cli, target, DISCOVERY_TIMEOUT_S)
            nodes = [target]
        else:
            cli.settle(lambda: tuple(sorted(cli.node_names())), min_s=args.spin_time)
            nodes = sorted({n for n in cli.node_names()
                            if args.include_hidden_nodes or not is_hidden(n)})
        for node in nodes:
            try:
                names = sorted(_call(cli, node, lambda c: c.list_parameters(
                    args.param_prefixes)).result.names)
            except CliError as exc:
                print(exc, file=sys.stderr)
                continue
            if pattern is not None:
                names = [n for n in names if pattern.match(n)]
            if not args.node_name and names:
                out.append(f"{node}:")
            types: Dict[str, str] = {}
            if args.param_type and names:
                described = _call(cli, node, lambda c: c.describe_parameters(names))
                types = {d.name: TYPE_NAMES[d.type] for d in described.descriptors}
            out += [f"  {n} (type: {types[n]})" if args.param_type else f"  {n}" for n in names]
    sys.stdout.write("".join(line + "\n" for line in out))
    return 0


# -------------------------------------------------------------------------- get

def add_get_arguments(parser: argparse.ArgumentParser) -> None:
    _add_node(parser)
    parser.add_argument("parameter_name", help="Name of the parameter")
    parser.add_argument("--hide-type", action="store_true", help="Hide the type information")
    _add_timeout(parser)


def get_main(args: argparse.Namespace) -> int:
    """'<Type> value is: <value>' (or the bare value with --hide-type)."""
    target = absolute(args.node_name)
    with CliNode() as cli:
        _find_node(cli, target, args.timeout)
        values = _call(cli, target, lambda c: c.get_parameters([args.parameter_name])).values
    if not values:
        raise CliError("Parameter not set")
    value = values[0]
    if value.type == ParameterType.PARAMETER_NOT_SET:
        print("Parameter not set.")
        return 0
    python = _python_value(value)
    if value.type == ParameterType.PARAMETER_BYTE_ARRAY:
        python = list(value.byte_array_value)
    print(python if args.hide_type else f"{GET_LABELS[value.type]} {python}")
    return 0


# -------------------------------------------------------------------------- set

def add_set_arguments(parser: argparse.ArgumentParser) -> None:
    _add_node(parser)
    parser.add_argument("parameter_name", help="Name of the parameter")
    parser.add_argument("value", help="Value of the parameter (YAML)")
    _add_timeout(parser)


def set_main(args: argparse.Namespace) -> int:
    """'Set parameter successful', or 'Setting parameter failed: <reason>' on stderr (exit
    0 either way, as ros2cli)."""
    target = absolute(args.node_name)
    parameter = ParameterMsg(name=args.parameter_name, value=get_parameter_value(args.value))
    with CliNode() as cli:
        _find_node(cli, target, args.timeout)
        (result,) = _call(cli, target, lambda c: c.set_parameters([parameter])).results
    if result.successful:
        print("Set parameter successful" + (f": {result.reason}" if result.reason else ""))
    else:
        print("Setting parameter failed" + (f": {result.reason}" if result.reason else ""),
              file=sys.stderr)
    return 0


# ------------------------------------------------------------------------- dump

def add_dump_arguments(parser: argparse.ArgumentParser) -> None:
    _add_node(parser)
    _add_timeout(parser)


def _insert(tree: dict, name: str, value) -> None:
    head, dot, rest = name.partition(SEPARATOR)
    if dot:
        _insert(tree.setdefault(head, {}), rest, value)
    else:
        tree[name] = value


def dump_text(node_name: str, names: List[str], values: List) -> str:
    """The YAML of `ros2 param dump`: {node: {ros__parameters: {...}}}, keys sorted, as
    --params-file reads it back."""
    params: dict = {}
    for name, value in zip(names, values):
        _insert(params, name, _python_value(value))
    return yaml.dump({node_name: {"ros__parameters": params}}, default_flow_style=False) + "\n"


def dump_main(args: argparse.Namespace) -> int:
    """Every parameter of a node as a params file on stdout."""
    target = absolute(args.node_name)
    with CliNode() as cli:
        _find_node(cli, target, args.timeout)
        names = sorted(_call(cli, target, lambda c: c.list_parameters()).result.names)
        values = _call(cli, target, lambda c: c.get_parameters(names)).values
    sys.stdout.write(dump_text(target, names, values))
    return 0


# --------------------------------------------------------------------- describe

def add_describe_arguments(parser: argparse.ArgumentParser) -> None:
    _add_node(parser)
    parser.add_argument("parameter_names", nargs="+", help="Names of the parameters")
    _add_timeout(parser)


def describe_text(descriptor) -> str:
    """ros2cli's lines of one parameter descriptor."""
    lines = [f"Parameter name: {descriptor.name}",
             f"  Type: {TYPE_NAMES[descriptor.type]}"]
    if descriptor.description:
        lines.append(f"  Description: {descriptor.description}")
    lines.append("  Constraints:")
    if descriptor.read_only:
        lines.append("    Read only: true")
    ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
    if ranges:
        lines += [f"    Min value: {ranges[0].from_value}", f"    Max value: {ranges[0].to_value}"]
        if ranges[0].step:
            lines.append(f"    Step: {ranges[0].step}")
    if descriptor.additional_constraints:
        lines.append(f"    Additional constraints: {descriptor.additional_constraints}")
    return "".join(line + "\n" for line in lines)


def describe_main(args: argparse.Namespace) -> int:
    target = absolute(args.node_name)
    with CliNode() as cli:
        _find_node(cli, target, args.timeout)
        response = _call(cli, target, lambda c: c.describe_parameters(args.parameter_names))
    sys.stdout.write("".join(describe_text(d) for d in response.descriptors))
    return 0


# ------------------------------------------------------------------------- load

def add_load_arguments(parser: argparse.ArgumentParser) -> None:
    _add_node(parser)
    parser.add_argument("parameter_file", help="Parameter file")
    parser.add_argument("--no-use-wildcard", action="store_true",
                        help="Do not load parameters in the '/**' namespace into the node")
    _add_timeout(parser)


def load_main(args: argparse.Namespace) -> int:
    """Set each parameter of the file: 'Set parameter X successful' or '... failed: why'
    on stderr, one line each (exit 0, as ros2cli)."""
    target = absolute(args.node_name)
    wildcard = not args.no_use_wildcard
    try:
        parameters = list(parameter_dict_from_yaml_file(args.parameter_file, wildcard,
                                                        target_nodes=[target]).values())
    except (OSError, RuntimeError, yaml.YAMLError) as exc:
        raise CliError(str(exc)) from exc
    with CliNode() as cli:
        _find_node(cli, target, args.timeout)
        results = _call(cli, target, lambda c: c.set_parameters(parameters)).results
    for parameter, result in zip(parameters, results):
        ok = "successful" if result.successful else "failed"
        text = f"Set parameter {parameter.name} {ok}" + (f": {result.reason}" if result.reason else "")
        print(text, file=sys.stdout if result.successful else sys.stderr)
    return 0


VERBS: Dict[str, Tuple[str, Callable, Callable]] = {
    "describe": ("Show descriptive information about declared parameters",
                 add_describe_arguments, cli_errors(describe_main)),
    "dump": ("Show all of the parameters of a node in a YAML file format",
             add_dump_arguments, cli_errors(dump_main)),
    "get": ("Get parameter", add_get_arguments, cli_errors(get_main)),
    "list": ("Output a list of available parameters", add_list_arguments, cli_errors(list_main)),
    "load": ("Load parameter file for a node", add_load_arguments, cli_errors(load_main)),
    "set": ("Set parameter", add_set_arguments, cli_errors(set_main)),
}
