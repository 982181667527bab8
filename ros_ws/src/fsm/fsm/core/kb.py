"""The knowledge base: SWI-Prolog (through pyswip) with the rules of ``fsm/kb/navgrasp.pl``.

Python only asserts facts and asks queries; the rules decide. There is no fallback: when
SWI-Prolog or pyswip is missing, :class:`KnowledgeBase` raises
:class:`KnowledgeBaseUnavailable` saying what to install, and the node does not start.

SWI-Prolog has one engine per process, so a second KnowledgeBase in the same process
starts from the same rules with every dynamic fact cleared.
"""
from __future__ import annotations

import math
import os
from typing import Dict, List, Optional, Tuple

from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import SemanticMap

RULES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "kb", "navgrasp.pl")
TARGET = "target"
DYNAMIC = ("object/1", "type/2", "color/2", "position/4", "size/2", "detected/2", "table_top/6",
           "robot_pose/3", "base_goal/3", "gripper_range/2", "reach_tolerance/2", "on_tolerance/1")
INSTALL_HINT = ("install SWI-Prolog and pyswip: scripts/setup.sh does both "
                "(apt-get install swi-prolog-nox; pip install pyswip)")


class KnowledgeBaseUnavailable(RuntimeError):
    """SWI-Prolog or pyswip cannot be loaded."""


def _num(value: float) -> str:
    """A float as a Prolog number (always with a decimal point, never an exponent)."""
    if not math.isfinite(value):
        raise ValueError(f"not a finite number: {value!r}")
    return f"{float(value):.6f}"


def _atom(name: str) -> str:
    """A quoted Prolog atom."""
    return "'" + str(name).replace("\\", "\\\\").replace("'", "\\'") + "'"


class KnowledgeBase:
    """Facts about the room, the target and the robot; the rules' answers."""

    def __init__(self, gripper_range: Tuple[float, float] = (0.03, 0.11),
                 reach_tolerance: Tuple[float, float] = (0.05, math.radians(3.0)),
                 on_tolerance: float = 0.2, rules: str = RULES) -> None:
        try:
            from pyswip import Prolog
            self._prolog = Prolog()
        except (ImportError, OSError) as exc:  # pyswip missing, or libswipl not found
            raise KnowledgeBaseUnavailable(f"{exc}: {INSTALL_HINT}") from None
        if not os.path.isfile(rules):
            raise KnowledgeBaseUnavailable(f"the rules file {rules} does not exist")
        self._prolog.consult(rules)
        self.rules = rules
        for spec in DYNAMIC:
            name, arity = spec.split("/")
            self._run(f"retractall({name}({', '.join(['_'] * int(arity))}))")
        self._assert(f"gripper_range({_num(gripper_range[0])}, {_num(gripper_range[1])})")
        self._assert(f"reach_tolerance({_num(reach_tolerance[0])}, {_num(reach_tolerance[1])})")
        self._assert(f"on_tolerance({_num(on_tolerance)})")

    # ------------------------------------------------------------------ plumbing
    def _run(self, goal: str) -> List[dict]:
        return list(self._prolog.query(goal))

    def _holds(self, goal: str) -> bool:
        return bool(list(self._prolog.query(goal, maxresult=1)))

    def _assert(self, fact: str) -> None:
        self._prolog.assertz(fact)

    def _replace(self, name: str, arity: int, fact: str) -> None:
        self._run(f"retractall({name}({', '.join(['_'] * arity)}))")
        self._assert(fact)

    # ------------------------------------------------------------------ facts in
    def load_map(self, semantic_map: SemanticMap) -> None:
        """The table and the cubes from /semantic_map (replacing what was known of them)."""
        for obj in [o.name for o in semantic_map.obstacles] + ["table"]:
            a = _atom(obj)
            for goal in (f"object({a})", f"type({a}, _)", f"color({a}, _)", f"size({a}, _)",
                         f"position({a}, _, _, _)"):
                self._run(f"retractall({goal})")
        t = semantic_map.table
        self._assert("object(table)")
        self._assert("type(table, table)")
        self._replace("table_top", 6, f"table_top({_num(t.pose.x)}, {_num(t.pose.y)}, {_num(t.pose.yaw)}, "
                                      f"{_num(t.size[0])}, {_num(t.size[1])}, {_num(t.height)})")
        for o in semantic_map.obstacles:
            a = _atom(o.name)
            self._assert(f"object({a})")
            self._assert(f"type({a}, cube)")
            self._assert(f"color({a}, {_atom(o.color)})")
            self._assert(f"size({a}, {_num(o.size[0])})")
            self.update_position(o.name, o.pose.x, o.pose.y, o.size[2] / 2)

    def update_position(self, name: str, x: float, y: float, z: float) -> None:
        """One position fact per object (update_position/4: retract, then assert)."""
        self._run(f"update_position({_atom(name)}, {_num(x)}, {_num(y)}, {_num(z)})")

    def update_target(self, x: float, y: float, z: float, width: float, stamp_ns: int,
                      color: str = "red") -> None:
        """Perception reports the target: a cylinder of ``width`` and ``color`` at (x, y, z)."""
        a = _atom(TARGET)
        if not self._holds(f"object({a})"):
            self._assert(f"object({a})")
            self._assert(f"type({a}, cylinder)")
        self._run(f"retractall(color({a}, _))")
        self._assert(f"color({a}, {_atom(color)})")
        self._run(f"retractall(size({a}, _))")
        self._assert(f"size({a}, {_num(width)})")
        self._run(f"retractall(detected({a}, _))")
        self._assert(f"detected({a}, {int(stamp_ns)})")
        self.update_position(TARGET, x, y, z)

    def forget_target(self) -> None:
        a = _atom(TARGET)
        for goal in (f"detected({a}, _)", f"position({a}, _, _, _)"):
            self._run(f"retractall({goal})")

    def update_robot(self, pose: Pose2D) -> None:
        self._replace("robot_pose", 3, f"robot_pose({_num(pose.x)}, {_num(pose.y)}, {_num(pose.yaw)})")

    def update_base_goal(self, pose: Optional[Pose2D]) -> None:
        """arm_control's base placement for the current estimate (None: there is none)."""
        self._run("retractall(base_goal(_, _, _))")
        if pose is not None:
            self._assert(f"base_goal({_num(pose.x)}, {_num(pose.y)}, {_num(pose.yaw)})")

    # ------------------------------------------------------------------ queries
    def is_goal(self, name: str) -> bool:
        return self._holds(f"is_goal({_atom(name)})")

    def target_found(self) -> bool:
        """The goal object is detected and on the table (gates SEARCH -> NAVIGATE)."""
        return self._holds(f"target_found({_atom(TARGET)})")

    def can_grasp(self) -> bool:
        """Pickable, fits the gripper, reachable from where the base stands (gates
        APPROACH -> GRASP)."""
        return self._holds(f"can_grasp({_atom(TARGET)})")

    def holds(self, goal: str) -> bool:
        """Any query (for tests and viewers)."""
        return self._holds(goal)

    def facts(self) -> Dict[str, list]:
        """The current dynamic facts, predicate -> list of argument lists (JSON-ready)."""
        out: Dict[str, list] = {}
        for spec in DYNAMIC:
            name, arity = spec.split("/")
            args = [f"A{i}" for i in range(int(arity))]
            rows = self._run(f"{name}({', '.join(args)})")
            out[name] = [[_plain(row[a]) for a in args] for row in rows]
        return out


def _plain(value):
    """A pyswip answer as a JSON value."""
    if isinstance(value, (int, float, str)):
        return value
    if isinstance(value, bytes):
        return value.decode()
    return str(value)
