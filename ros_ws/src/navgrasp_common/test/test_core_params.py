"""Parameter tables: defaults from the core config, config from values, YAML text."""
from dataclasses import dataclass, field
from typing import Tuple

import pytest
import yaml

from navgrasp_common.core.params import Param, ParamTable


@dataclass(frozen=True)
class Inner:
    gain: float = 0.5
    limits: Tuple[float, float] = (-1.0, 1.0)


@dataclass(frozen=True)
class Config:
    count: int = 3
    inner: Inner = field(default_factory=Inner)
    colours: Tuple[str, ...] = ("red", "blue")


TABLE = ParamTable("demo", [
    Param("count", "How many.", field="count"),
    Param("gain", "Gain of the loop.", "1/s", field="inner.gain"),
    Param("limits", "Lower and upper bound.", "m", field="inner.limits"),
    Param("first_colour", "First colour.", get=lambda c: c.colours[0],
          set=lambda c, v: Config(c.count, c.inner, (v,) + c.colours[1:])),
    Param("verbose", "Log more.", default=False),
    Param("name", "A label.", default=""),
    Param("topics", "Topics.", default=[]),
], Config)


def test_defaults_come_from_the_config():
    assert TABLE.defaults() == {"count": 3, "gain": 0.5, "limits": [-1.0, 1.0], "first_colour": "red",
                                "verbose": False, "name": "", "topics": []}
    assert TABLE["gain"].full_description == "Gain of the loop. [1/s]"


def test_config_from_values_keeps_types():
    cfg = TABLE.config({"gain": 2, "limits": [0.0, 3.0]}, first_colour="green", count=5.0)
    assert cfg == Config(5, Inner(2.0, (0.0, 3.0)), ("green", "blue"))
    assert isinstance(cfg.inner.gain, float) and isinstance(cfg.count, int)
    assert TABLE.config() == Config()
    with pytest.raises(KeyError, match="bogus"):
        TABLE.config(bogus=1)


def test_yaml_text_reads_back_as_the_defaults():
    text = TABLE.yaml_text("Defaults of demo.\nSecond line.")
    assert text.startswith("# Defaults of demo.\n# Second line.\ndemo:\n  ros__parameters:\n")
    assert yaml.safe_load(text)["demo"]["ros__parameters"] == TABLE.defaults()


def test_tables_refuse_ambiguous_parameters():
    with pytest.raises(ValueError, match="twice"):
        ParamTable("x", [Param("a", "A.", default=1), Param("a", "A.", default=2)])
    with pytest.raises(ValueError, match="one of"):
        ParamTable("x", [Param("a", "A.", default=1, field="count")], Config)
    with pytest.raises(ValueError, match="one of"):
        ParamTable("x", [Param("a", "A.")])
    with pytest.raises(ValueError, match="config_type"):
        ParamTable("x", [Param("a", "A.", field="count")])
