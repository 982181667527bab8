"""The one guarded entry point for external text: JSON, XML (URDF) and YAML from topics,
parameters and files.

Every parser of text that comes from outside the process goes through
:func:`guarded_parse` (or its shorthands :func:`load_json`, :func:`load_xml`,
:func:`load_yaml`): the text is checked (str or UTF-8 bytes, not absurdly long), then
parsed and converted by the caller's function, and *any* failure on the way (a syntax
error, nesting too deep for the interpreter's stack, a missing element read as None, a
wrong type, a bad number) becomes one exception of the caller's error class with a
one-line message naming what was read. The node logs that line and takes the next
message; nothing escapes into the executor. Pure Python, no ROS.
"""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from typing import Any, Callable, Type, TypeVar

T = TypeVar("T")

DEFAULT_MAX_CHARS = 4 << 20  # characters; a URDF or a semantic map is a few kB to a few 100 kB
MAX_MESSAGE_CHARS = 240  # a one-line error is cut to this many characters


class TextInputError(ValueError):
    """External text that could not be read: one line, naming what it was."""


def one_line(text: object, limit: int = MAX_MESSAGE_CHARS) -> str:
    """``text`` on one line (whitespace runs collapsed), cut to ``limit`` characters."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= limit else flat[: limit - 3] + "..."


def guarded_parse(text: Any, what: str, parse: Callable[[str], T], *,
                  error: Type[ValueError] = TextInputError, max_chars: int = DEFAULT_MAX_CHARS) -> T:
    """``parse(text)`` for external ``text`` (str, or bytes decoded as UTF-8), where
    ``what`` names it in messages (``"semantic_map"``, ``"robot description"``). Raises
    ``error`` (a ValueError class; its own instances from ``parse`` keep their message),
    always with a one-line message, for any failure: not text, longer than
    ``max_chars``, or any exception ``parse`` raises (RecursionError, AttributeError,
    KeyError, TypeError, ...)."""
    if isinstance(text, (bytes, bytearray)):
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise error(f"{what}: not UTF-8 text ({exc.reason})") from None
    if not isinstance(text, str):
        raise error(f"{what}: expected text, got {type(text).__name__}")
    if len(text) > max_chars:
        raise error(f"{what}: {len(text)} characters, more than {max_chars}")
    try:
        return parse(text)
    except error as exc:
        raise error(one_line(exc)) from None
    except RecursionError:
        raise error(f"{what}: nested too deeply") from None
    except (json.JSONDecodeError, ET.ParseError) as exc:
        raise error(f"{what}: not {'JSON' if isinstance(exc, json.JSONDecodeError) else 'XML'} "
                    f"({one_line(exc)})") from None
    except Exception as exc:  # noqa: BLE001 - the point: nothing from outside escapes
        raise error(f"{what}: malformed ({type(exc).__name__}: {one_line(exc)})") from None


def load_json(text: Any, what: str, **kwargs: Any) -> Any:
    """The JSON document in ``text`` (see :func:`guarded_parse` for the errors)."""
    return guarded_parse(text, what, json.loads, **kwargs)


def load_xml(text: Any, what: str, **kwargs: Any) -> ET.Element:
    """The root element of the XML in ``text`` (see :func:`guarded_parse`)."""
    return guarded_parse(text, what, ET.fromstring, **kwargs)


def load_yaml(text: Any, what: str, **kwargs: Any) -> Any:
    """The YAML document in ``text``, safe-loaded (see :func:`guarded_parse`)."""
    import yaml  # only the callers that read YAML need PyYAML

    return guarded_parse(text, what, yaml.safe_load, **kwargs)
