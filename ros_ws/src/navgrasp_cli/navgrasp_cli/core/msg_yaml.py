"""ROS messages <-> plain Python values and YAML, in the form ros2cli prints and parses.

Pure functions over message objects (anything rosidl_generator_py generates: it has
``get_fields_and_field_types()`` and ``SLOT_TYPES``) and plain dicts. No rclpy, no graph:
the unit tests build messages in memory.

Output follows ``ros2 topic echo``: block-style YAML in field order, nested messages
indented two spaces, sequences as ``- item`` lines, arrays, bytes and strings longer than
the truncate length cut there and ended by ``'...'``, ``--no-arr`` / ``--no-str``
replacing collections / strings by a one-line summary.
"""
from __future__ import annotations

import array
import importlib
import sys
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Optional, Sized, Tuple

import numpy
import yaml
from rosidl_parser import definition as idl

DEFAULT_TRUNCATE_LENGTH = 128  # elements or characters, as ros2cli's echo
TRUNCATION_MARK = "..."
RECORD_SEPARATOR = "---"
NOW_KEYWORD = "now"    # a builtin_interfaces/Time field: the current time
AUTO_KEYWORD = "auto"  # a std_msgs/Header field: stamp = now, frame_id empty
TIME_TYPE = ("builtin_interfaces", "msg", "Time")
HEADER_TYPE = ("std_msgs", "msg", "Header")
FLOAT_TYPES = frozenset({"float", "double", "long double"})
# inclusive bounds of each integer type (Jazzy's generated setters skip range checks unless
# ROS_PYTHON_CHECK_FIELDS=1, so an out-of-range value would only fail when published)
INTEGER_BOUNDS = {f"{sign}int{bits}": ((0, 2 ** bits - 1) if sign else
                                       (-2 ** (bits - 1), 2 ** (bits - 1) - 1))
                  for sign in ("", "u") for bits in (8, 16, 32, 64)}
CHARACTER_TYPES = frozenset({"char", "wchar"})

# (seconds, nanoseconds) of "now"; injected so that the conversion stays pure.
NowFn = Callable[[], Tuple[int, int]]


class FieldError(ValueError):
    """A value could not be put into, or taken out of, a message field."""


@dataclass(frozen=True)
class RenderOptions:
    """How a message is turned into plain values (the echo options of ros2cli).

    truncate_length: cut sequences, bytes and strings longer than this (None: never).
    no_arr: replace every array or sequence field by '<array type: ...>' /
        '<sequence type: ..., length: N>'.
    no_str: replace every string field by '<string length: <N>>'.
    """

    truncate_length: Optional[int] = DEFAULT_TRUNCATE_LENGTH
    no_arr: bool = False
    no_str: bool = False


FULL_LENGTH = RenderOptions(truncate_length=None)


def is_message(value: Any) -> bool:
    """True when value is a generated ROS message instance (or class)."""
    return hasattr(value, "get_fields_and_field_types") and hasattr(value, "SLOT_TYPES")


def message_type_name(msg: Any) -> str:
    """'pkg/msg/Type' of a message instance or class (from the generated module path)."""
    cls = msg if isinstance(msg, type) else type(msg)
    parts = cls.__module__.split(".")
    return "/".join([parts[0], parts[1] if len(parts) > 1 else "msg", cls.__name__])


def _slot_label(slot: Any) -> str:
    """The element type name ros2cli shows in an abbreviated collection."""
    if isinstance(slot, idl.BasicType):
        return slot.typename
    if isinstance(slot, idl.AbstractString):
        return "string"
    if isinstance(slot, idl.AbstractWString):
        return "wstring"
    if isinstance(slot, idl.NamespacedType):
        return "/".join(slot.namespaced_name())
    if isinstance(slot, idl.NamedType):
        return slot.name
    return "unknown"


def abbreviate_collection(value: Sized, slot: Any) -> str:
    """One-line summary of an array / sequence field (what --no-arr prints)."""
    inner = _slot_label(slot.value_type)
    if isinstance(slot, idl.Array):
        return f"<array type: {inner}[{slot.size}]>"
    if isinstance(slot, idl.BoundedSequence):
        return f"<sequence type: {inner}[{slot.maximum_size}], length: {len(value)}>"
    if isinstance(slot, idl.UnboundedSequence):
        return f"<sequence type: {inner}, length: {len(value)}>"
    return "unknown"


def _truncated_text(text: str, limit: Optional[int]) -> str:
    return text[:limit] + TRUNCATION_MARK if limit is not None and len(text) > limit else text


def to_plain(value: Any, options: RenderOptions = RenderOptions(), slot: Any = None) -> Any:
    """A field value as plain Python (OrderedDict, list, str, int, float, bool).

    slot is the field's rosidl_parser type; only collections need it (for --no-arr).
    """
    if isinstance(value, bytes):
        return _truncated_text("".join(chr(byte) for byte in value), options.truncate_length)
    if isinstance(value, str):
        if options.no_str:
            return f"<string length: <{len(value)}>>"
        return _truncated_text(value, options.truncate_length)
    if isinstance(value, (list, tuple, array.array, numpy.ndarray)):
        if options.no_arr and slot is not None:
            return abbreviate_collection(value, slot)
        limit = options.truncate_length
        cut = limit is not None and len(value) > limit
        items = [to_plain(item, options) for item in (value[:limit] if cut else value)]
        return items + [TRUNCATION_MARK] if cut else items
    if isinstance(value, numpy.generic):
        return value.item()
    if isinstance(value, (bool, int, float)) or value is None:
        return value
    if is_message(value):
        return message_to_ordereddict(value, options)
    raise FieldError(f"cannot convert a {type(value).__name__} to YAML")


def message_to_ordereddict(msg: Any, options: RenderOptions = RenderOptions()) -> OrderedDict:
    """A message as an OrderedDict in .msg field order, nested messages as OrderedDicts."""
    return OrderedDict(
        (name, to_plain(getattr(msg, name), options, slot))
        for name, slot in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES))


class _EchoDumper(yaml.SafeDumper):
    """SafeDumper that writes OrderedDicts as plain mappings, keys in insertion order."""


def _represent_ordered(dumper: yaml.SafeDumper, data: OrderedDict) -> yaml.MappingNode:
    pairs = [(dumper.represent_data(k), dumper.represent_data(v)) for k, v in data.items()]
    return yaml.MappingNode("tag:yaml.org,2002:map", pairs)


_EchoDumper.add_representer(OrderedDict, _represent_ordered)


def plain_to_yaml(plain: Any, flow_style: bool = False) -> str:
    """YAML text of plain values: unicode kept, lines never wrapped, block style by default."""
    return yaml.dump(plain, Dumper=_EchoDumper, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=flow_style)


def message_to_yaml(msg: Any, options: RenderOptions = RenderOptions(),
                    flow_style: bool = False) -> str:
    """The YAML ros2cli's echo prints for one message (without the '---' line)."""
    return plain_to_yaml(message_to_ordereddict(msg, options), flow_style)


def select_field(msg: Any, path: str) -> Any:
    """The value at a dotted field path ('header.frame_id') of a message.

    Raises FieldError for an empty path or a field that does not exist.
    """
    parts = [part for part in path.split(".") if part]
    if not parts:
        raise FieldError(f"Invalid field value '{path}'")
    value = msg
    for part in parts:
        if not is_message(value) or part not in value.get_fields_and_field_types():
            raise FieldError(f"Invalid field '{path}': "
                             f"'{type(value).__name__}' object has no attribute '{part}'")
        value = getattr(value, part)
    return value


def render_record(value: Any, options: RenderOptions = RenderOptions(),
                  flow_style: bool = False) -> str:
    """One echo record: a message as YAML, any other value as its str(), then '---'."""
    if is_message(value):
        return message_to_yaml(value, options, flow_style) + RECORD_SEPARATOR + "\n"
    return f"{value}\n{RECORD_SEPARATOR}\n"


# ---------------------------------------------------------------- YAML -> message


def parse_values(text: str) -> Mapping:
    """The YAML of `ros2 topic pub` as a mapping (empty text or '{}' gives {})."""
    try:
        values = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as exc:
        raise FieldError(f"The passed value is not valid YAML: {_one_line(exc)}") from exc
    if values is None:
        return {}
    if not isinstance(values, Mapping):
        raise FieldError("The passed value needs to be a dictionary in YAML format")
    return values


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def import_namespaced(slot: idl.NamespacedType) -> type:
    """The generated class of a nested message type ('geometry_msgs', 'msg', 'Twist')."""
    module = importlib.import_module(".".join(slot.namespaces))
    return getattr(module, slot.name)


def _time_now(cls: type, now: Optional[NowFn], path: str) -> Any:
    if now is None:
        raise FieldError(f"Failed to populate field '{path}': '{NOW_KEYWORD}' needs a clock")
    sec, nanosec = now()
    return cls(sec=sec, nanosec=nanosec)


def _coerce_basic(value: Any, typename: str, path: str) -> Any:
    """A YAML scalar as the Python value of a primitive field, or FieldError."""
    def fail(why: str) -> FieldError:
        return FieldError(f"Failed to populate field '{path}': {why}")

    if typename in FLOAT_TYPES:
        if isinstance(value, bool):
            raise fail(f"{value!r} is not a number ({typename})")
        try:
            return float(value)
        except (TypeError, ValueError):
            raise fail(f"{value!r} is not a number ({typename})") from None
    if typename in INTEGER_BOUNDS:
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise fail(f"{value!r} is not an integer ({typename})")
        try:
            number = float(value) if isinstance(value, str) else value
        except ValueError:
            raise fail(f"{value!r} is not an integer ({typename})") from None
        if isinstance(number, float) and not number.is_integer():
            raise fail(f"{value!r} is not an integer ({typename})")
        low, high = INTEGER_BOUNDS[typename]
        if not low <= int(number) <= high:
            raise fail(f"{value!r} is out of range for {typename} [{low}, {high}]")
        return int(number)
    if typename in CHARACTER_TYPES:
        if isinstance(value, str) and len(value) == 1:
            return value
        raise fail(f"{value!r} is not a single character ({typename})")
    if typename == "boolean":
        if not isinstance(value, bool):
            raise fail(f"{value!r} is not a bool (true / false)")
        return value
    if typename == "octet":
        if isinstance(value, bytes) and len(value) == 1:
            return value
        if isinstance(value, int) and not isinstance(value, bool):
            return bytes([value])
        raise fail(f"{value!r} is not a byte")
    raise fail(f"unsupported field type {typename}")


def _coerce(value: Any, slot: Any, current: Any, path: str, now: Optional[NowFn]) -> Any:
    """A YAML value as what the field of type slot takes (current: the field's old value)."""
    if isinstance(slot, idl.NamespacedType):
        cls = type(current) if is_message(current) else import_namespaced(slot)
        name = tuple(slot.namespaced_name())
        if value == NOW_KEYWORD and name == TIME_TYPE:
            return _time_now(cls, now, path)
        if value == AUTO_KEYWORD and name == HEADER_TYPE:
            header = cls()
            header.stamp = _time_now(type(header.stamp), now, path)
            return header
        if value is None:
            return cls()
        if not isinstance(value, Mapping):
            raise FieldError(f"Failed to populate field '{path}': expected a mapping of "
                             f"{'/'.join(name)} fields, got {value!r}")
        nested = cls()
        fill_message(nested, value, now, prefix=path)
        return nested
    if isinstance(slot, idl.AbstractNestedType):
        if not isinstance(value, (list, tuple)):
            raise FieldError(f"Failed to populate field '{path}': expected a list, got {value!r}")
        if isinstance(slot, idl.Array) and len(value) != slot.size:
            raise FieldError(f"Failed to populate field '{path}': expected {slot.size} "
                             f"values, got {len(value)}")
        if isinstance(slot, idl.BoundedSequence) and len(value) > slot.maximum_size:
            raise FieldError(f"Failed to populate field '{path}': at most "
                             f"{slot.maximum_size} values, got {len(value)}")
        return [_coerce(item, slot.value_type, None, f"{path}[{index}]", now)
                for index, item in enumerate(value)]
    if isinstance(slot, (idl.AbstractString, idl.AbstractWString)):
        if isinstance(value, (Mapping, list, tuple)):
            raise FieldError(f"Failed to populate field '{path}': expected a string, got {value!r}")
        text = "" if value is None else str(value)
        limit = getattr(slot, "maximum_size", None)
        if limit is not None and len(text) > limit:
            raise FieldError(f"Failed to populate field '{path}': at most {limit} "
                             f"characters, got {len(text)}")
        return text
    if isinstance(slot, idl.BasicType):
        return _coerce_basic(value, slot.typename, path)
    raise FieldError(f"Failed to populate field '{path}': unsupported field type {slot!r}")


def fill_message(msg: Any, values: Mapping, now: Optional[NowFn] = None,
                 prefix: str = "") -> Any:
    """Set the fields named in values (recursively) on msg; return msg.

    Nested messages take mappings, sequences take lists; a Time field takes 'now' and a
    Header field takes 'auto' (stamp = now()). Unknown fields and values of the wrong
    type raise FieldError naming the field.
    """
    fields = list(msg.get_fields_and_field_types())
    for key, value in values.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if key not in fields:
            raise FieldError(f"Failed to populate field '{path}': "
                             f"{message_type_name(msg)} has no field '{key}'")
        slot = msg.SLOT_TYPES[fields.index(key)]
        coerced = _coerce(value, slot, getattr(msg, key), path, now)
        try:
            setattr(msg, key, coerced)
        except (AssertionError, TypeError, ValueError) as exc:
            raise FieldError(f"Failed to populate field '{path}': "
                             f"{_one_line(exc) or 'value out of range'}") from exc
    return msg


def uses_clock(values: Any) -> bool:
    """True when the YAML values mention 'now' or 'auto' (re-filled before each publish)."""
    if isinstance(values, Mapping):
        return any(uses_clock(v) for v in values.values())
    if isinstance(values, (list, tuple)):
        return any(uses_clock(v) for v in values)
    return values in (NOW_KEYWORD, AUTO_KEYWORD)

