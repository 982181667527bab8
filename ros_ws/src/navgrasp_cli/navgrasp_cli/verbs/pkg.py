"""`ros2 pkg list|executables|prefix`, with ros2cli's arguments, output and exit codes,
from the ament index."""
from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, Dict, List, Tuple

from ament_index_python.packages import (PackageNotFoundError, get_package_prefix,
                                         get_package_share_directory, get_packages_with_prefixes)

from ..errors import CliError

PACKAGE_NOT_FOUND = "Package not found"


def _write(lines: List[str]) -> None:
    sys.stdout.write("".join(line + "\n" for line in lines))


def executable_paths(package: str, prefix: str) -> List[str]:
    """Every executable file under <prefix>/lib/<package> (hidden folders skipped), in
    walk order with sorted names."""
    paths = []
    for folder, subfolders, files in os.walk(os.path.join(prefix, "lib", package)):
        subfolders[:] = sorted(d for d in subfolders if not d.startswith("."))
        paths += [os.path.join(folder, f) for f in sorted(files)
                  if os.access(os.path.join(folder, f), os.X_OK)]
    return paths


def add_list_arguments(parser: argparse.ArgumentParser) -> None:
    del parser  # no arguments


def list_main(args: argparse.Namespace) -> int:
    _write(sorted(get_packages_with_prefixes()))
    return 0


def add_executables_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("package_name", nargs="?", help="The package name")
    parser.add_argument("--full-path", action="store_true",
                        help="Show full path of each executable")


def executables_main(args: argparse.Namespace) -> int:
    """'<package> <executable>' per executable (or its full path), packages sorted."""
    packages = get_packages_with_prefixes()
    if args.package_name is not None:
        if args.package_name not in packages:
            raise CliError(f"Package '{args.package_name}' not found")
        packages = {args.package_name: packages[args.package_name]}
    lines = []
    for package in sorted(packages):
        for path in sorted(executable_paths(package, packages[package])):
            lines.append(path if args.full_path else f"{package} {os.path.basename(path)}")
    _write(lines)
    return 0


def add_prefix_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("package_name", help="The package name")
    parser.add_argument("--share", action="store_true",
                        help="Show share directory for the package")


def prefix_main(args: argparse.Namespace) -> int:
    try:
        path = (get_package_share_directory if args.share else get_package_prefix)(
            args.package_name)
    except (PackageNotFoundError, ValueError):
        raise CliError(PACKAGE_NOT_FOUND) from None
    _write([path])
    return 0


VERBS: Dict[str, Tuple[str, Callable, Callable]] = {
    "executables": ("Output a list of package specific executables",
                    add_executables_arguments, executables_main),
    "list": ("Output a list of available packages", add_list_arguments, list_main),
    "prefix": ("Output the prefix path of a package", add_prefix_arguments, prefix_main),
}
