"""Interface type names ('pkg/msg/Type' or 'pkg/Type') and their generated classes.

No rclpy: the classes are imported by name with importlib.
"""
from __future__ import annotations

import importlib
from typing import Tuple

MESSAGE_KIND = "msg"
INVALID_TYPE = "The passed message type is invalid"


class InterfaceError(ValueError):
    """A type name that does not parse or does not name an importable message."""


def parse_type_name(name: str) -> Tuple[str, str, str]:
    """('pkg', 'msg', 'Type') of 'pkg/msg/Type' or 'pkg/Type'; InterfaceError otherwise."""
    parts = name.split("/")
    if len(parts) == 2:
        parts = [parts[0], MESSAGE_KIND, parts[1]]
    if len(parts) != 3 or not all(parts) or parts[1] != MESSAGE_KIND:
        raise InterfaceError(f"{INVALID_TYPE}: '{name}' (expected pkg/msg/Type or pkg/Type)")
    return parts[0], parts[1], parts[2]


def import_message(name: str) -> type:
    """The generated message class of a type name; InterfaceError when it does not exist."""
    package, kind, type_name = parse_type_name(name)
    try:
        module = importlib.import_module(f"{package}.{kind}")
    except ImportError:
        raise InterfaceError(f"{INVALID_TYPE}: '{name}' (no package '{package}' "
                             "with messages)") from None
    cls = getattr(module, type_name, None)
    if not isinstance(cls, type) or not hasattr(cls, "get_fields_and_field_types"):
        raise InterfaceError(f"{INVALID_TYPE}: '{name}' ('{package}' has no message "
                             f"'{type_name}')")
    return cls


SERVICE_KIND = "srv"
INVALID_SERVICE_TYPE = "The passed service type is invalid"


def import_service(name: str) -> type:
    """The generated service class of 'pkg/srv/Type' or 'pkg/Type'; InterfaceError with
    ros2cli's messages otherwise."""
    parts = name.split("/")
    if len(parts) == 2:
        parts = [parts[0], SERVICE_KIND, parts[1]]
    if len(parts) != 3 or not all(parts):
        raise InterfaceError(INVALID_SERVICE_TYPE)
    try:
        cls = getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError, ValueError):
        raise InterfaceError(INVALID_SERVICE_TYPE) from None
    if not (hasattr(cls, "Request") and hasattr(cls, "Response")):
        raise InterfaceError("The passed type is not a service")
    return cls
