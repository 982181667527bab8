"""Write (or check) every package's ``config/<node>.yaml`` from its parameter table.

    python -m navgrasp_common.param_yaml [--check] SRC_DIR

Each package that has parameters lists them in a ``PARAMETER_TABLES`` sequence in its
``<pkg>/parameters.py`` module; the YAML is the user-facing list of the defaults.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import Iterator, Tuple

from .core.params import ParamTable

HEADER = ("Defaults of {node} ({pkg}). Generated from {pkg}/parameters.py: edit that, then run\n"
          "python -m navgrasp_common.param_yaml ros_ws/src. Descriptions and units:\n"
          "ros2 param describe /{node} <name>, or the package README.")


def tables(src: str) -> Iterator[Tuple[str, ParamTable, str]]:
    """(package, table, yaml path) of every package under ``src`` with a parameters module."""
    for pkg in sorted(os.listdir(src)):
        if not os.path.exists(os.path.join(src, pkg, pkg, "parameters.py")):
            continue
        sys.path.insert(0, os.path.join(src, pkg))
        module = importlib.import_module(f"{pkg}.parameters")
        for table in module.PARAMETER_TABLES:
            yield pkg, table, os.path.join(src, pkg, "config", f"{table.node_name}.yaml")


def text_of(pkg: str, table: ParamTable) -> str:
    return table.yaml_text(HEADER.format(node=table.node_name, pkg=pkg))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("src", help="the workspace's src folder")
    parser.add_argument("--check", action="store_true", help="only report files that differ")
    opts = parser.parse_args()
    stale = []
    for pkg, table, path in tables(opts.src):
        text = text_of(pkg, table)
        current = open(path, encoding="utf-8").read() if os.path.exists(path) else None
        if current == text:
            continue
        stale.append(path)
        if not opts.check:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(text)
    for path in stale:
        print(("differs: " if opts.check else "written: ") + path)
    return 1 if (opts.check and stale) else 0


if __name__ == "__main__":
    raise SystemExit(main())
