"""Declare a node's parameters from its package YAML, with descriptions.

The YAML under ``config/`` holds the defaults (one place); the node passes a description
for every key. A key missing on either side is a programming error and raises at start.
Overrides (``--ros-args -p``, ``--params-file``) work as with any ROS 2 node.
"""
from __future__ import annotations

import os
from typing import Any, Dict, Mapping

import yaml
from ament_index_python.packages import get_package_share_directory
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter


def load_defaults(package: str, filename: str, node_name: str) -> Dict[str, Any]:
    path = os.path.join(get_package_share_directory(package), "config", filename)
    with open(path, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh)
    try:
        return dict(doc[node_name]["ros__parameters"])
    except (KeyError, TypeError) as exc:
        raise RuntimeError(f"{path} has no '{node_name}: ros__parameters:' section") from exc


def declare_parameters(node: Node, package: str, filename: str,
                       descriptions: Mapping[str, str]) -> Dict[str, Any]:
    """Declare every parameter of ``filename`` on ``node``; return the effective values."""
    defaults = load_defaults(package, filename, node.get_name())
    if set(defaults) != set(descriptions):
        raise RuntimeError(
            f"parameters in {filename} and the node's descriptions differ: "
            f"only in YAML {sorted(set(defaults) - set(descriptions))}, "
            f"only described {sorted(set(descriptions) - set(defaults))}")
    values: Dict[str, Any] = {}
    for name, default in defaults.items():
        descriptor = ParameterDescriptor(description=descriptions[name])
        if isinstance(default, list) and not default:
            default = Parameter.Type.STRING_ARRAY  # empty list: typed, no value
        value = node.declare_parameter(name, default, descriptor).value
        values[name] = [] if value is None else value
    return values
