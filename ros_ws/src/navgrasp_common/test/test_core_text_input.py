"""The one guarded entry point for external text: any failure is one line of the caller's
error class (issue 16 defects 2 and 3: RecursionError, AttributeError escaped)."""
import xml.etree.ElementTree as ET

import pytest

from navgrasp_common.core.semantic_map import SemanticMapError, parse_semantic_map
from navgrasp_common.core.text_input import TextInputError, guarded_parse, load_json, load_xml, load_yaml


class MyError(ValueError):
    pass


def _missing_parent(text):
    return ET.fromstring(text).find("parent").get("link")  # None.get: AttributeError


@pytest.mark.parametrize("text, parse, words", [
    ("[" * 100_000, None, "nested too deeply"),
    ('{"a": ' * 100_000, None, "nested too deeply"),
    ("{bad", None, "not JSON"),
    ("<robot/>", _missing_parent, r"malformed \(AttributeError"),
    ("<a>", ET.fromstring, "not XML"),
    (b"\xff", None, "not UTF-8"),
    (42, None, "expected text"),
    ("x" * 101, None, "more than 100"),
])
def test_every_failure_is_one_line_of_the_callers_class(text, parse, words):
    import json
    with pytest.raises(MyError, match=words) as err:
        guarded_parse(text, "thing", parse or json.loads, error=MyError, max_chars=100 if words.startswith("more") else 10**6)
    assert "\n" not in str(err.value) and str(err.value).startswith("thing: ")


def test_the_callers_own_error_keeps_its_message_and_loses_its_newlines():
    def parse(_):
        raise MyError("line one\nline two")
    with pytest.raises(MyError, match="^line one line two$"):
        guarded_parse("x", "thing", parse, error=MyError)


def test_shorthands_parse_valid_text():
    assert load_json('{"a": [1, 2]}', "j") == {"a": [1, 2]}
    assert load_xml("<robot name='r'/>", "x").get("name") == "r"
    assert load_yaml("a: [1, 2]", "y") == {"a": [1, 2]}
    with pytest.raises(TextInputError, match="y: malformed"):
        load_yaml("a: [1, 2", "y")


@pytest.mark.parametrize("text", ["[" * 10_000, '{"room": {"walls": {"x_min": ' + "9" * 400 + "}}}",
                                  '{"room": [], "table": {}, "obstacles": []}'])
def test_semantic_map_parser_refuses_in_one_line(text):
    with pytest.raises(SemanticMapError) as err:
        parse_semantic_map(text)
    assert "\n" not in str(err.value)
