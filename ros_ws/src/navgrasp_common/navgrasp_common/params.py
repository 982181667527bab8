"""Declare a node's parameters from its :class:`~navgrasp_common.core.params.ParamTable`.

Every parameter is declared with its description (and unit) from the table; overrides
(``--ros-args -p``, ``--params-file``) work as with any ROS 2 node. A parameter whose row
is not ``runtime`` is declared read-only: a runtime set is refused. A ``runtime`` one is
checked (its row's ``check``) before it is set, and the node's values are updated after
(:func:`watch_runtime_parameters`).
"""
from __future__ import annotations

from typing import Any, Callable, Dict, List

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from .core.params import Param, ParamTable

EMPTY_ARRAY_TYPE = Parameter.Type.STRING_ARRAY  # the type of a parameter whose default is []


def declare_parameters(node: Node, table: ParamTable) -> Dict[str, Any]:
    """Declare every parameter of ``table`` on ``node``; return the effective values.

    ValueError when a value fails its row's ``check``."""
    values: Dict[str, Any] = {}
    for p in table:
        default = table.default_of(p)
        descriptor = ParameterDescriptor(description=p.full_description, read_only=not p.runtime)
        if isinstance(default, list) and not default:
            default = EMPTY_ARRAY_TYPE  # rclpy would take [] for a byte array
        value = node.declare_parameter(p.name, default, descriptor).value
        if value is None:
            # declared with a type but no value, a parameter is unset and GetParameters
            # answers nothing at all (`ros2 param dump` prints {}): give it the empty array.
            # rclpy has no public call for it (set_parameters refuses a read-only
            # parameter; a declared value is retyped from the bare value, [] as bytes).
            node._set_parameters_atomically_common(  # noqa: SLF001
                [Parameter(p.name, EMPTY_ARRAY_TYPE, [])], {p.name: descriptor})
            value = []
        values[p.name] = value
        problem = _problem(p, values[p.name])
        if problem:
            raise ValueError(problem)
    return values


def _problem(p: Param, value: Any) -> str:
    """'' when ``value`` passes the row's check, else why not ('name: reason')."""
    reason = p.check(value) if p.check is not None else ""
    return f"{p.name}: {reason}" if reason else ""


def watch_runtime_parameters(node: Node, table: ParamTable, values: Dict[str, Any],
                             changed: Callable[[List[str]], None] = lambda names: None) -> None:
    """Check each runtime set of the table's parameters (refused with the reason when a
    value fails its row's check) and, once set, store the new values in ``values`` (the
    dict the node reads) and call ``changed(names)``."""
    def on_set(parameters: List[Parameter]) -> SetParametersResult:
        for parameter in parameters:
            if parameter.name in table.names:
                problem = _problem(table[parameter.name], parameter.value)
                if problem:
                    return SetParametersResult(successful=False, reason=problem)
        return SetParametersResult(successful=True)

    def after_set(parameters: List[Parameter]) -> None:
        names = [p.name for p in parameters if p.name in table.names]
        for parameter in parameters:
            if parameter.name in values:
                values[parameter.name] = parameter.value
        if names:
            changed(names)

    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(after_set)
