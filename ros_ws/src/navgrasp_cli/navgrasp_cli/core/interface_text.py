"""Text of `ros2 interface show`: an interface file's lines, each nested message's
definition after its field indented by one tab more (comments and blank lines of nested
definitions left out unless all comments are asked for), as ros2cli prints it.

No rclpy: the definition files are read through the ``read`` function passed in
(``'pkg/msg/Name'`` -> text), lines are parsed with rosidl_adapter.
"""
from __future__ import annotations

from typing import Callable, Iterator, List

from rosidl_adapter.parser import parse_message_string

SEPARATOR = "---"   # between request and response (and an action's feedback)
INDENT = "\t"
Reader = Callable[[str], str]


def _line_info(package: str, name: str, text: str):
    """(is a comment line, the field/constant's trailing comment, nested 'pkg/msg/T')."""
    if text.strip() == SEPARATOR or not text.strip():
        return False, None, None
    spec = parse_message_string(pkg_name=package, msg_name=name, message_string=text)
    item = (spec.fields or spec.constants or [None])[0]
    trailing = item.annotations.get("comment") if item is not None else None
    nested = None
    if spec.fields and not spec.fields[0].type.is_primitive_type():
        t = spec.fields[0].type
        nested = f"{t.pkg_name}/msg/{t.type}"
    return item is None and bool(spec.annotations.get("comment")), \
        trailing[0] if trailing else None, nested


def show_lines(type_name: str, read: Reader, comments: bool = True,
               nested_comments: bool = False, level: int = 0) -> Iterator[str]:
    """The lines `ros2 interface show type_name` prints (without newlines)."""
    parts = type_name.split("/")
    if len(parts) != 3:
        raise ValueError(f"Invalid name '{type_name}'. Expected three parts separated by '/'")
    package, _, name = parts
    for raw in read(type_name).splitlines():
        text = raw.rstrip()
        is_comment, trailing, nested = _line_info(package, name, text)
        if not comments:
            if not text or is_comment:
                continue
            if trailing is not None:
                text = text[:text.rfind("#", 0, text.find(trailing))].rstrip()
        yield f"{INDENT * level}{text}" if text else ""
        if nested:
            yield from show_lines(nested, read, nested_comments, nested_comments, level + 1)


def show_text(type_name: str, read: Reader, comments: bool = True,
              nested_comments: bool = False) -> str:
    lines: List[str] = list(show_lines(type_name, read, comments, nested_comments))
    return "".join(line + "\n" for line in lines)

