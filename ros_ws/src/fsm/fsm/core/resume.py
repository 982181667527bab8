"""The FSM's memory as JSON and back (crash recovery: a restarted FSM resumes from it)."""
from __future__ import annotations

from typing import Any, Dict, Optional

from navgrasp_common.core.pose import Pose2D

from .machine import Failure, Memory, NavGoal, State


def _pose(p: Optional[Pose2D]):
    return None if p is None else [p.x, p.y, p.yaw]


def memory_doc(mem: Memory) -> Dict[str, Any]:
    """Every field of ``mem`` as JSON-able values (:func:`memory_of` reads it back)."""
    return {
        "state": mem.state.value, "entered_ns": mem.entered_ns, "start_ns": mem.start_ns,
        "failures": mem.failures, "failures_since_progress": mem.failures_since_progress,
        "resets": mem.resets, "best_stage": mem.best_stage,
        "failure": mem.failure.value if mem.failure else None, "reason": mem.reason, "final": mem.final,
        "history": [list(h) for h in mem.history], "viewpoints": [_pose(v) for v in mem.viewpoints],
        "viewpoint": mem.viewpoint,
        "nav_goal": None if mem.nav_goal is None else [_pose(mem.nav_goal.pose), mem.nav_goal.stamp_ns],
        "head_start": mem.head_start,
        "reached_ns": mem.reached_ns, "adjustments": mem.adjustments, "arm_stamp": mem.arm_stamp,
        "picked": None if mem.picked is None else list(mem.picked), "resent": mem.resent,
    }


def _opt_int(v) -> Optional[int]:
    return None if v is None else int(v)


def memory_of(doc: Dict[str, Any]) -> Memory:
    """The memory :func:`memory_doc` wrote; ValueError (or KeyError, TypeError) if malformed."""
    goal = doc["nav_goal"]
    return Memory(
        state=State(doc["state"]), entered_ns=int(doc["entered_ns"]), start_ns=_opt_int(doc["start_ns"]),
        failures=int(doc["failures"]), failures_since_progress=int(doc["failures_since_progress"]),
        resets=int(doc["resets"]), best_stage=int(doc["best_stage"]),
        failure=None if doc["failure"] is None else Failure(doc["failure"]), reason=str(doc["reason"]),
        final=bool(doc["final"]),
        history=tuple((str(s), int(t), str(w)) for s, t, w in doc["history"]),
        viewpoints=tuple(Pose2D(*map(float, v)) for v in doc["viewpoints"]), viewpoint=int(doc["viewpoint"]),
        nav_goal=None if goal is None else NavGoal(Pose2D(*map(float, goal[0])), int(goal[1])),
        head_start=bool(doc["head_start"]),
        reached_ns=_opt_int(doc["reached_ns"]), adjustments=int(doc["adjustments"]),
        arm_stamp=_opt_int(doc["arm_stamp"]),
        picked=None if doc["picked"] is None else tuple(float(v) for v in doc["picked"]),
        resent=int(doc["resent"]),
    )
