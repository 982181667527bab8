"""``-p name:=value`` text for node processes: what rcl reads back is the Python value."""
import yaml

from navgrasp_common.launch import param_text, ros_args


def test_strings_stay_strings_even_when_they_look_like_yaml():
    for text in ["", "lockstep", '{"cubes": {"obstacle0": [1, 2, 0]}}', "it's", "true", "1.5", "[a]"]:
        assert yaml.safe_load(param_text(text)) == text


def test_numbers_bools_and_lists():
    assert yaml.safe_load(param_text(2.5)) == 2.5
    assert yaml.safe_load(param_text(True)) is True
    assert yaml.safe_load(param_text(["particle_filter", "planner"])) == ["particle_filter", "planner"]
    assert ros_args({"seed": 3}) == ["--ros-args", "-p", "seed:=3"]
