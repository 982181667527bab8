"""`ros2 interface list|package|show`, with ros2cli's arguments, output and exit codes,
from the ament index (resource type rosidl_interfaces) and the installed definition files."""
from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, Dict, List, Tuple

from ament_index_python.packages import get_package_share_directory
from ament_index_python.resources import get_resource, get_resources

from ..core.interface_text import show_text
from ..errors import CliError

RESOURCE = "rosidl_interfaces"
KINDS = (("msg", "Messages"), ("srv", "Services"), ("action", "Actions"))
INDENT = "    "


def interfaces(package: str) -> Dict[str, List[str]]:
    """{kind: sorted names} of a package's interfaces; CliError for an unknown package."""
    try:
        content, _ = get_resource(RESOURCE, package)
    except LookupError:
        raise CliError(f"Unknown package '{package}'") from None
    found: Dict[str, set] = {kind: set() for kind, _ in KINDS}
    for line in content.splitlines():
        kind, _, file_name = line.strip().partition("/")
        if kind in found and file_name:
            found[kind].add(os.path.splitext(file_name)[0])
    return {kind: sorted(names) for kind, names in found.items()}


def _kinds(args: argparse.Namespace) -> List[str]:
    chosen = [k for k, flag in (("msg", args.only_msgs), ("srv", args.only_srvs),
                                ("action", args.only_actions)) if flag]
    return chosen or [k for k, _ in KINDS]


def _add_only(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-m", "--only-msgs", action="store_true",
                        help="Print out only the message types")
    parser.add_argument("-s", "--only-srvs", action="store_true",
                        help="Print out only the service types")
    parser.add_argument("-a", "--only-actions", action="store_true",
                        help="Print out only the action types")


def add_list_arguments(parser: argparse.ArgumentParser) -> None:
    _add_only(parser)


def list_main(args: argparse.Namespace) -> int:
    """'Messages:' then '    pkg/msg/Name' lines, then services and actions."""
    index = {pkg: interfaces(pkg) for pkg in sorted(get_resources(RESOURCE))}
    lines = []
    for kind, title in KINDS:
        if kind in _kinds(args):
            lines.append(f"{title}:")
            lines += [f"{INDENT}{pkg}/{kind}/{name}" for pkg in index for name in index[pkg][kind]]
    sys.stdout.write("".join(line + "\n" for line in lines))
    return 0


def add_package_arguments(parser: argparse.ArgumentParser) -> None:
    _add_only(parser)
    parser.add_argument("package_name", help="Name of the ROS package (e.g. 'std_msgs')")


def package_main(args: argparse.Namespace) -> int:
    found = interfaces(args.package_name)
    sys.stdout.write("".join(f"{args.package_name}/{kind}/{name}\n"
                             for kind in _kinds(args) for name in found[kind]))
    return 0


def definition_text(type_name: str) -> str:
    """The text of 'pkg/kind/Name's definition file; LookupError when not installed."""
    package, kind, name = type_name.split("/")
    try:
        share = get_package_share_directory(package)
    except (LookupError, ValueError):
        raise LookupError(f"Unknown package '{package}'") from None
    path = os.path.join(share, kind, f"{name}.{kind}")
    if not os.path.isfile(path):
        raise LookupError(f"Could not find the interface '{path}'")
    with open(path, encoding="utf-8") as fh:
        return fh.read()


def add_show_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--all-comments", action="store_true",
                       help="Show all comments, including for nested interface definitions")
    group.add_argument("--no-comments", action="store_true",
                       help="Show no comments or whitespace")
    parser.add_argument("type", help="Show an interface definition (e.g. "
                        "'std_msgs/msg/String'); '-' reads it from stdin (e.g. "
                        "'ros2 topic type /scan | ros2 interface show -')")


def show_main(args: argparse.Namespace) -> int:
    """The definition, each nested message's definition indented under its field."""
    type_name = sys.stdin.readline().strip() if args.type == "-" else args.type
    if not type_name:
        raise CliError("the passed value is empty")
    try:
        sys.stdout.write(show_text(type_name, definition_text, comments=not args.no_comments,
                                   nested_comments=args.all_comments))
    except (ValueError, LookupError) as exc:
        raise CliError(str(exc)) from exc
    return 0


VERBS: Dict[str, Tuple[str, Callable, Callable]] = {
    "list": ("List all interface types available", add_list_arguments, list_main),
    "package": ("Output a list of available interface types within one package",
                add_package_arguments, package_main),
    "show": ("Output the interface definition", add_show_arguments, show_main),
}
