"""`ros2 bag record|play|info|recover ...`: forwarded unchanged to the navgrasp_bag executables."""
from __future__ import annotations

import argparse
import os

from ament_index_python.packages import PackageNotFoundError, get_package_prefix

from ..errors import CliError
from .run import exec_executable

BAG_PACKAGE = "navgrasp_bag"
BAG_VERBS = ("record", "play", "info", "recover")
EXECUTABLE_PREFIX = "ros2_bag_"
NOT_INSTALLED = f"{BAG_PACKAGE} is not installed"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """`ros2 bag <verb> [args...]`; everything after the verb goes to the executable."""
    parser.add_argument("verb", choices=BAG_VERBS, help="record, play, info or recover")
    parser.add_argument("argv", nargs=argparse.REMAINDER,
                        help="Arguments for the navgrasp_bag executable")


def bag_executable(verb: str) -> str:
    """Path of lib/navgrasp_bag/ros2_bag_<verb>; CliError when it is not installed."""
    try:
        prefix = get_package_prefix(BAG_PACKAGE)
    except (PackageNotFoundError, ValueError):
        raise CliError(NOT_INSTALLED) from None
    path = os.path.join(prefix, "lib", BAG_PACKAGE, EXECUTABLE_PREFIX + verb)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise CliError(f"{NOT_INSTALLED} (no executable {path})")
    return path


def main(args: argparse.Namespace) -> int:
    """Exec the bag executable with the remaining arguments."""
    exec_executable(bag_executable(args.verb), args.argv)
    return 0
