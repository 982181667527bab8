"""Parameters are defined once: the table maps onto the core config, the YAML is generated."""
import dataclasses
import math
import pathlib

import pytest

from arm_control.core.config import ArmConfig
from arm_control.parameters import PARAMETER_TABLES, PARAMS
from navgrasp_common.param_yaml import text_of

CONFIG_YAML = pathlib.Path(__file__).resolve().parents[1] / "config" / "arm_control.yaml"
INTERNAL = {  # config fields that are deliberately not parameters
    "ik.finger_opening",  # derived: the grasp's open_opening (make_arm)
    "ik.polish_damping", "ik.polish_iterations", "ik.polish_orientation_weight",  # numerical details
}
IN_DEGREES = {"ik.orientation_tolerance": "ik_orientation_tolerance_deg", "grasp.angled_pitch": "angled_pitch_deg",
              "placement.yaw_tolerance": "base_yaw_tolerance_deg"}


def _leaves(obj, prefix=""):
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            yield from _leaves(value, prefix + f.name + ".")
        else:
            yield prefix + f.name


def test_yaml_is_generated_from_the_table():
    assert PARAMETER_TABLES == (PARAMS,)
    assert CONFIG_YAML.read_text() == text_of("arm_control", PARAMS)


def test_every_config_field_is_a_parameter():
    covered = {p.field for p in PARAMS if p.field} | set(IN_DEGREES)
    assert set(_leaves(ArmConfig())) - covered == INTERNAL


def test_values_reach_the_config():
    cfg = PARAMS.config({"ik_orientation_tolerance_deg": 3.0, "joint_tolerance": [0.02] * 6,
                         "grasp_candidates": ["side/above"], "hold_time": 5, "base_yaw_tolerance_deg": 2.0})
    assert cfg.ik.orientation_tolerance == pytest.approx(math.radians(3.0))
    assert cfg.phases.joint_tolerance == (0.02,) * 6
    assert cfg.grasp.candidates == ("side/above",)
    assert cfg.phases.hold_time == 5.0 and isinstance(cfg.phases.hold_time, float)
    assert cfg.placement.yaw_tolerance == pytest.approx(math.radians(2.0))
    assert PARAMS.config() == ArmConfig()
    with pytest.raises(KeyError):
        PARAMS.config({"no_such_parameter": 1})


def test_node_parameters_have_their_defaults():
    d = PARAMS.defaults()
    assert d["trajectory_topic"] == "/arm_controller/joint_trajectory"
    assert d["gripper_topic"] == "/gripper_controller/command"
    assert d["lockstep"] is True and d["carry_pose"] == [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]
