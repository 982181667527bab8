"""Declare a node's parameters from its :class:`~navgrasp_common.core.params.ParamTable`.

Every parameter is declared with its description (and unit) from the table; overrides
(``--ros-args -p``, ``--params-file``) work as with any ROS 2 node. ``read_only``
parameters refuse a runtime change.
"""
from __future__ import annotations

from typing import Any, Dict

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from .core.params import ParamTable


def declare_parameters(node: Node, table: ParamTable) -> Dict[str, Any]:
    """Declare every parameter of ``table`` on ``node``; return the effective values."""
    values: Dict[str, Any] = {}
    for p in table:
        default = table.default_of(p)
        descriptor = ParameterDescriptor(description=p.full_description, read_only=p.read_only)
        if isinstance(default, list) and not default:
            default = Parameter.Type.STRING_ARRAY  # empty list: typed, no value
        value = node.declare_parameter(p.name, default, descriptor).value
        values[p.name] = [] if value is None else value
    return values
