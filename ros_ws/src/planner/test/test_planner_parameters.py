"""The node's parameter table: defined once, pointing at the core configs."""
import dataclasses
import pathlib

from planner.core.config import PlannerConfig
from planner.parameters import PARAMETER_TABLES, PARAMS

PKG = pathlib.Path(__file__).resolve().parents[1]


def _leaf_fields(obj, prefix=""):
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            yield from _leaf_fields(value, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}"


def test_every_core_field_is_a_parameter_once():
    fields = [p.field for p in PARAMS if p.field]
    assert len(fields) == len(set(fields))
    leaves = set(_leaf_fields(PlannerConfig()))
    # the turning point is one parameter for two fields
    covered = set(fields) | {"follower.icr_offset", "search.approach.icr_offset"}
    assert leaves == covered, leaves ^ covered
    assert all(p.description for p in PARAMS)


def test_defaults_come_from_the_core_and_overrides_reach_it():
    defaults = PARAMS.defaults()
    assert defaults["max_speed"] == PlannerConfig().follower.max_speed
    assert defaults["icr_offset"] == 0.117
    cfg = PARAMS.config({"icr_offset": 0.1, "xy_goal_tolerance": 0.02, "lidar_offset": [0.01, 0.0]})
    assert cfg.follower.icr_offset == 0.1 and cfg.search.approach.icr_offset == 0.1
    assert cfg.follower.xy_tolerance == 0.02 and cfg.costmap.live.sensor_offset == (0.01, 0.0)
    assert PARAMETER_TABLES == (PARAMS,) and PARAMS.node_name == "planner"


def test_config_yaml_is_current():
    from navgrasp_common.param_yaml import text_of
    assert (PKG / "config" / "planner.yaml").read_text() == text_of("planner", PARAMS)
