"""Text of the graph listings (`topic list`, `node list`, `node info`), from plain data."""
from __future__ import annotations

from typing import Iterable, List, Sequence, Tuple

HIDDEN_PREFIX = "_"
INDENT = "  "
NamesAndTypes = Sequence[Tuple[str, Sequence[str]]]


def is_hidden(name: str) -> bool:
    """True for a hidden topic, service or node name (a path token starting with '_')."""
    return any(token.startswith(HIDDEN_PREFIX) for token in name.split("/") if token)


def full_node_name(name: str, namespace: str) -> str:
    """'/ns/name' from a node's name and namespace."""
    return namespace.rstrip("/") + "/" + name


def split_node_name(full_name: str) -> Tuple[str, str]:
    """(namespace, name) of '/ns/name' (a name without '/' is in the root namespace)."""
    full_name = full_name if full_name.startswith("/") else "/" + full_name
    namespace, _, name = full_name.rpartition("/")
    return namespace or "/", name


def topic_lines(names_and_types: NamesAndTypes, show_types: bool,
                include_hidden: bool) -> List[str]:
    """`ros2 topic list [-t]` lines, sorted: '/scan' or '/scan [sensor_msgs/msg/LaserScan]'."""
    lines = []
    for name, types in sorted(names_and_types):
        if include_hidden or not is_hidden(name):
            lines.append(f"{name} [{', '.join(types)}]" if show_types else name)
    return lines


def node_lines(full_names: Iterable[str], include_hidden: bool) -> List[str]:
    """`ros2 node list` lines: sorted full names, one per node (duplicates once)."""
    return sorted({n for n in full_names if include_hidden or not is_hidden(n)})


def node_info_text(node_name: str, sections: Sequence[Tuple[str, NamesAndTypes]],
                   include_hidden: bool) -> str:
    """`ros2 node info` text: the name, then each section title and its 'name: types' lines.

    An empty section is followed by one empty line, as ros2cli prints it.
    """
    lines = [node_name]
    for title, names_and_types in sections:
        lines.append(f"{INDENT}{title}:")
        entries = [f"{INDENT * 2}{name}: {', '.join(types)}"
                   for name, types in sorted(names_and_types)
                   if include_hidden or not is_hidden(name)]
        lines.extend(entries or [""])
    return "\n".join(lines) + "\n"
