"""The semantic map's one writer and one parser: round trip, and malformed input named."""
import copy
import json
import math
import re

import pytest

from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import (Obstacle, Room, SemanticMap, SemanticMapError, Table, Walls,
                                               parse_semantic_map, semantic_map_from_dict)


def sample() -> SemanticMap:
    table_pose = Pose2D(2.0, -1.0, 0.5)
    legs = tuple(table_pose.apply(sx * 0.7, sy * 0.35) for sx in (-1, 1) for sy in (-1, 1))
    return SemanticMap(
        "map", 7, Room((10.0, 10.0, 10.0), Walls(-5.0, 5.0, -5.0, 5.0), 0.1),
        Table(table_pose, (1.5, 0.8), 0.625, 0.05, 0.06, legs),
        tuple(Obstacle(f"obstacle{i}", color, Pose2D(-2.0 + i, 3.0, 0.1 * i), (0.4, 0.4, 0.4), 10.0)
              for i, color in enumerate(("blue", "pink", "orange", "yellow", "black"))))


def test_round_trip_through_json_text():
    m = sample()
    assert parse_semantic_map(m.to_json()) == m
    assert parse_semantic_map(m.to_json(indent=2).encode()) == m
    assert json.loads(m.to_json())["table"]["pose"] == {"x": 2.0, "y": -1.0, "yaw": 0.5}
    assert m.obstacle("obstacle3").color == "yellow"


def test_table_helpers():
    t = sample().table
    assert t.to_local(*t.to_world(0.3, -0.2)) == pytest.approx((0.3, -0.2))
    assert t.distance_to_top(*t.to_world(0.0, 0.0)) == 0.0
    assert t.distance_to_top(*t.to_world(0.75 + 0.3, 0.0)) == pytest.approx(0.3)
    assert t.distance_to_top(*t.to_world(0.75 + 0.3, 0.4 + 0.4)) == pytest.approx(0.5)
    assert sample().room.walls.contains(4.0, -4.0, margin=0.5)
    assert not sample().room.walls.contains(4.8, 0.0, margin=0.5)


def _set(doc, path, value):
    keys = path.split(".")
    node = doc
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node[k]
    last = keys[-1]
    if value is KeyError:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value


@pytest.mark.parametrize("path, value, field", [
    ("room", KeyError, "room"),
    ("room.walls", KeyError, "room.walls"),
    ("room.walls.x_min", KeyError, "room.walls.x_min"),
    ("room.walls.x_max", "5", "room.walls.x_max"),
    ("room.walls.y_min", float("nan"), "room.walls.y_min"),
    ("room.walls.y_max", float("inf"), "room.walls.y_max"),
    ("room.walls.x_min", 6.0, "room.walls.x_min"),
    ("room.walls.x_min", True, "room.walls.x_min"),
    ("obstacles", {"a": 1}, "obstacles"),
    ("obstacles.0", "cube", "obstacles[0]"),
    ("obstacles.1.size", [0.4, -0.4, 0.4], "obstacles[1].size[1]"),
    ("obstacles.1.size", [0.4, 0.4], "obstacles[1].size"),
    ("obstacles.2.pose.yaw", KeyError, "obstacles[2].pose.yaw"),
    ("obstacles.3.pose", None, "obstacles[3].pose"),
    ("obstacles.4.size", [0.4, 0.0, 0.4], "obstacles[4].size[1]"),
    ("obstacles.4.name", 4, "obstacles[4].name"),
    ("table", KeyError, "table"),
    ("table.pose.x", None, "table.pose.x"),
    ("table.height", float("inf"), "table.height"),
    ("table.top_thickness", 1.0, "table.top_thickness"),
    ("table.leg_size", 0, "table.leg_size"),
    ("table.legs", None, "table.legs"),
    ("table.legs.1", [1.0], "table.legs[1]"),
    ("table.legs.2", [1.0, float("nan")], "table.legs[2]"),
    ("table.size", [1.5, -0.8], "table.size[1]"),
    ("frame_id", "odom", "frame_id"),
    ("seed", "seven", "seed"),
])
def test_malformed_document_names_the_field(path, value, field):
    doc = copy.deepcopy(sample().to_dict())
    _set(doc, path, value)
    with pytest.raises(SemanticMapError, match=re.escape(field)):
        semantic_map_from_dict(doc)


@pytest.mark.parametrize("text, why", [
    ("[1, 2, 3]", "expected a JSON object"),
    ("{not json", "not JSON"),
    ("[" * 10000 + "]" * 10000, "nested too deeply"),
    (b"\xff\xfe", "not UTF-8"),
    ("{" + " " * (1 << 20) + "}", "more than"),
])
def test_malformed_text_is_one_line_error(text, why):
    with pytest.raises(SemanticMapError, match=why) as info:
        parse_semantic_map(text)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


def test_nan_in_json_text_is_refused():
    doc = sample().to_dict()
    doc["table"]["pose"]["x"] = math.nan
    with pytest.raises(SemanticMapError, match="table.pose.x"):
        parse_semantic_map(json.dumps(doc))


def test_room_behind_is_the_straight_back_distance_to_a_wall():
    walls = Walls(-5.0, 5.0, -5.0, 5.0)
    assert walls.room_behind(0.0, -4.5, math.pi / 2) == pytest.approx(0.5)
    assert walls.room_behind(4.0, 0.0, math.pi) == pytest.approx(1.0)
    assert walls.room_behind(0.0, 0.0, math.pi / 4) == pytest.approx(5.0 * math.sqrt(2.0))
