"""A node's parameters, each defined once: name, default, unit, description.

Pure Python. A :class:`ParamTable` lists a node's parameters. A parameter of the node's
ROS-free core names the core config field it sets (``field="motion.trans_per_m"``): its
default *is* that dataclass field's default, so the core, the node, the YAML file and
the benchmarks can never disagree. Node-only parameters (lockstep, QoS, logging) carry
their default in the table. From the table:

- the node declares every parameter with its description (``navgrasp_common.params``),
  read-only unless the row says ``runtime=True``;
- :meth:`ParamTable.config` builds the core config from the effective values;
- :meth:`ParamTable.yaml_text` is the user-facing list of defaults in ``config/``
  (a test checks each package's YAML equals it; ``python -m navgrasp_common.param_yaml``
  rewrites them).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple

Getter = Callable[[Any], Any]
Setter = Callable[[Any, Any], Any]
_NO_DEFAULT = object()


@dataclass(frozen=True)
class Param:
    """One parameter. Give exactly one of ``default`` (node-only), ``field`` (a dotted
    path into the core config) or ``get``/``set`` (a custom mapping into the config)."""
    name: str
    description: str
    unit: str = ""
    default: Any = _NO_DEFAULT
    field: str = ""
    get: Optional[Getter] = None
    set: Optional[Setter] = None
    # runtime=False (the default): only read at start, so a runtime set is refused (the
    # parameter is declared read-only). runtime=True: the node reads the value where it
    # uses it, and a set takes effect (after ``check``).
    runtime: bool = False
    # a value's problem as one line ("" when it is fine); applied at start and to each
    # runtime set
    check: Optional[Callable[[Any], str]] = None

    @property
    def in_config(self) -> bool:
        return bool(self.field) or self.get is not None

    @property
    def full_description(self) -> str:
        return f"{self.description} [{self.unit}]" if self.unit else self.description


def _get_path(obj: Any, path: str) -> Any:
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def _set_path(obj: Any, path: str, value: Any) -> Any:
    head, _, rest = path.partition(".")
    if rest:
        return dataclasses.replace(obj, **{head: _set_path(getattr(obj, head), rest, value)})
    return dataclasses.replace(obj, **{head: value})


def _plain(value: Any) -> Any:
    """A config value as a ROS parameter value: tuples become lists."""
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def _like(value: Any, reference: Any) -> Any:
    """A parameter value shaped like the config's default (list -> tuple, int -> float)."""
    if isinstance(reference, tuple) and isinstance(value, (list, tuple)):
        return tuple(value)
    if isinstance(reference, bool):
        return bool(value)
    if isinstance(reference, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(reference, int) and not isinstance(reference, bool) and isinstance(value, float) \
            and value.is_integer():
        return int(value)
    return value


class ParamTable:
    """The parameters of node ``node_name``; ``config_type`` is the core's config
    dataclass (constructible without arguments) that ``field`` parameters set."""

    def __init__(self, node_name: str, params: Sequence[Param], config_type: Optional[type] = None):
        self.node_name = node_name
        self.params: Tuple[Param, ...] = tuple(params)
        self.config_type = config_type
        names = [p.name for p in self.params]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"{node_name}: parameters defined twice: {dupes}")
        for p in self.params:
            kinds = (p.default is not _NO_DEFAULT) + bool(p.field) + (p.get is not None)
            if kinds != 1 or (p.get is None) != (p.set is None):
                raise ValueError(f"{node_name}.{p.name}: give one of default, field or get/set")
            if p.in_config and config_type is None:
                raise ValueError(f"{node_name}.{p.name}: a config parameter needs config_type")
        self._base = config_type() if config_type is not None else None

    def __iter__(self):
        return iter(self.params)

    def __getitem__(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def names(self) -> Tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def default_of(self, p: Param) -> Any:
        if p.field:
            return _plain(_get_path(self._base, p.field))
        if p.get is not None:
            return _plain(p.get(self._base))
        return p.default

    def defaults(self) -> Dict[str, Any]:
        return {p.name: self.default_of(p) for p in self.params}

    def config(self, values: Optional[Mapping[str, Any]] = None, **overrides: Any) -> Any:
        """The core config from parameter values (missing ones keep their default)."""
        vals = {**(values or {}), **overrides}
        unknown = sorted(set(vals) - set(self.names))
        if unknown:
            raise KeyError(f"{self.node_name}: unknown parameters {unknown}")
        cfg = self._base
        for p in self.params:
            if not p.in_config or p.name not in vals:
                continue
            if p.field:
                cfg = _set_path(cfg, p.field, _like(vals[p.name], _get_path(cfg, p.field)))
            else:
                cfg = p.set(cfg, vals[p.name])
        return cfg

    def yaml_text(self, header: str = "") -> str:
        """The ``config/<node>.yaml`` text: every default under ``<node>: ros__parameters:``."""
        lines = [f"# {line}" if line else "#" for line in header.splitlines()]
        lines += [f"{self.node_name}:", "  ros__parameters:"]
        for p in self.params:
            lines.append(f"    {p.name}: {_yaml_value(self.default_of(p))}")
        return "\n".join(lines) + "\n"


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '""' if value == "" else _quote(value)
    if isinstance(value, float):
        return _yaml_float(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    return str(value)


def _yaml_float(x: float) -> str:
    """A float that YAML 1.1 (PyYAML, rclpy's --params-file) reads back as the same float."""
    if x != x:
        return ".nan"
    if x in (float("inf"), float("-inf")):
        return ".inf" if x > 0 else "-.inf"
    text = repr(x)
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def _quote(text: str) -> str:
    """Plain YAML scalar where it reads back as the same string, else double-quoted."""
    import json
    special = set(":#{}[],&*!|>'\"%@`") | {" "}
    plain_ok = (text.strip() == text and not (set(text) & special)
                and text.lower() not in ("true", "false", "yes", "no", "on", "off", "null", "~")
                and not _looks_numeric(text))
    return text if plain_ok else json.dumps(text)


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False
