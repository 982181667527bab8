"""`ros2 run <pkg> <exe> [args]`: exec an executable from the package's lib/<pkg> folder."""
from __future__ import annotations

import argparse
import os
import shlex
import sys
from typing import List, Optional

from ament_index_python.packages import PackageNotFoundError, get_package_prefix

from ..errors import CliError

PYTHON_SUFFIX = ".py"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `ros2 run`, as ros2cli names them."""
    parser.add_argument("--prefix", help="Prefix command, which should go before the "
                        "executable (e.g. --prefix 'gdb -ex run --args').")
    parser.add_argument("package_name", help="Name of the ROS package")
    parser.add_argument("executable_name", help="Name of the executable")
    parser.add_argument("argv", nargs=argparse.REMAINDER,
                        help="Pass arbitrary arguments to the executable")


def _is_executable(path: str) -> bool:
    return os.path.isfile(path) and os.access(path, os.X_OK)


def find_executable(package: str, executable: str) -> str:
    """Path of <prefix>/lib/<package>/.../<executable>; CliError with ros2cli's messages."""
    try:
        prefix = get_package_prefix(package)
    except (PackageNotFoundError, ValueError):
        raise CliError(f"Package '{package}' not found") from None
    base = os.path.join(prefix, "lib", package)
    direct = os.path.join(base, executable)
    if _is_executable(direct):
        return direct
    found = sorted(os.path.join(root, executable) for root, _, files in os.walk(base)
                   if executable in files and _is_executable(os.path.join(root, executable)))
    if len(found) > 1:
        raise CliError("Multiple executables found: " + ", ".join(found))
    if not found:
        raise CliError("No executable found")
    return found[0]


def exec_executable(path: str, argv: List[str], prefix: Optional[List[str]] = None) -> None:
    """Replace this process by the executable (a .py file runs with this interpreter)."""
    command = [sys.executable, path] if path.endswith(PYTHON_SUFFIX) else [path]
    command = (prefix or []) + command + list(argv)
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        os.execvp(command[0], command)
    except OSError as exc:
        raise CliError(f"Failed to run {command[0]}: {exc.strerror}") from None


def main(args: argparse.Namespace) -> int:
    """Find and exec; returns only by raising CliError."""
    path = find_executable(args.package_name, args.executable_name)
    exec_executable(path, args.argv, shlex.split(args.prefix) if args.prefix else None)
    return 0
