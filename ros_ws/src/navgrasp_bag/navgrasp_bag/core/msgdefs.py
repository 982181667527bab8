"""Message definitions for MCAP schemas, as rosbag2_storage_mcap writes them (ros2msg).

The schema data of a type is its ``.msg`` text, then every type it depends on, each once,
as a line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's ``.msg`` text. The .msg
files come from the ``share/<pkg>/msg/`` folders of the ament prefixes. Pure Python.
"""
from __future__ import annotations

import os
import re
from typing import Callable, List, Optional, Sequence

SEPARATOR = "=" * 80
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
_FIELD_TYPE = re.compile(r"^\s*([A-Za-z][\w/]*)")


class DefinitionNotFound(LookupError):
    """No .msg file for a type in any prefix."""


def split_type(type_name: str):
    """'sensor_msgs/msg/Image' or 'sensor_msgs/Image' -> ('sensor_msgs', 'Image')."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"not a message type name: {type_name!r}")


def prefix_finder(prefixes: Optional[Sequence[str]] = None) -> Callable[[str, str], str]:
    """Function (pkg, Type) -> .msg text, searching ``prefixes`` (default AMENT_PREFIX_PATH)."""
    if prefixes is None:
        prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]

    def find(pkg: str, name: str) -> str:
        for prefix in prefixes:
            path = os.path.join(prefix, "share", pkg, "msg", f"{name}.msg")
            if os.path.isfile(path):
                with open(path, encoding="utf-8") as fh:
                    return fh.read()
        raise DefinitionNotFound(f"no {pkg}/msg/{name}.msg under {list(prefixes)}")

    return find


def dependencies(text: str, pkg: str) -> List[str]:
    """Types used by the fields of a .msg text, as 'pkg/Type', in order of appearance."""
    out: List[str] = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        m = _FIELD_TYPE.match(line)
        if m is None:
            continue
        rest = line[m.end():]  # constants are always of primitive types
        base = re.sub(r"<=?\d+$", "", m.group(1))  # bounded string<=10
        if base in PRIMITIVES or not rest.strip():
            continue
        if "/" in base:
            dep = base
        elif base == "Header":
            dep = "std_msgs/Header"
        else:
            dep = f"{pkg}/{base}"
        if dep not in out:
            out.append(dep)
    return out


def full_definition(type_name: str, find: Optional[Callable[[str, str], str]] = None) -> str:
    """The concatenated ros2msg definition of ``type_name`` with all its dependencies."""
    find = find or prefix_finder()
    pkg, name = split_type(type_name)
    root = find(pkg, name)
    parts = [root.rstrip("\n")]
    seen = {f"{pkg}/{name}"}
    queue = dependencies(root, pkg)
    while queue:
        dep = queue.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        dpkg, dname = split_type(dep)
        text = find(dpkg, dname)
        parts.append(f"{SEPARATOR}\nMSG: {dpkg}/{dname}\n{text.rstrip(chr(10))}")
        queue.extend(d for d in dependencies(text, dpkg) if d not in seen)
    return "\n".join(parts) + "\n"
