"""The transitions of :func:`fsm.core.machine.step`, declared as a table.

Each row is one way from a state to another: ``(source, target, when)``, and for the
rows into and out of FAILURE the failure category (recorded on the way in, recovered from
on the way out) or the structured reset. The package README's state diagram is generated
from this table (:func:`mermaid`, written by ``python -m fsm.diagram``), and the unit test
``test_fsm_transitions.py`` drives ``step()`` through every state and failure category and
checks that every transition it makes is a row here and every row is made: the table
cannot drift from the code.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

from .machine import RECOVERY, Failure, Memory, State

TIMED = (State.IDLE, State.SEARCH, State.NAVIGATE, State.APPROACH, State.GRASP, State.LIFT, State.PLACE)
ACTIVE = TIMED + (State.FAILURE,)  # the states the mission budget ends (every non-final one)
INITIAL = Memory().state
NAV_FAILURES = (Failure.NAVIGATION, Failure.STUCK)  # the planner failed the goal / gave up stuck


@dataclass(frozen=True)
class Transition:
    source: State
    target: State
    when: str  # the condition, in words
    failure: Optional[Failure] = None  # into FAILURE: the category; out of FAILURE: the one recovered from
    reset: bool = False  # the structured reset (after max_failures_without_progress)

    @property
    def key(self) -> Tuple[State, State, Optional[Failure], bool]:
        return self.source, self.target, self.failure, self.reset

    @property
    def label(self) -> str:
        """The diagram's text for this row: the category, else the condition."""
        if self.reset:
            return "structured reset"
        if self.failure is not None:
            return self.failure.value if self.target is State.FAILURE else f"from {self.failure.value}"
        return self.when


def _fails(source: State, when: str, *failures: Failure) -> List[Transition]:
    return [Transition(source, State.FAILURE, when, f) for f in failures]


TRANSITIONS: Tuple[Transition, ...] = tuple(
    [Transition(State.IDLE, State.SEARCH, "pose estimate and map known (arm stowed)"),
     Transition(State.SEARCH, State.NAVIGATE, "KB target_found(target)"),
     *_fails(State.SEARCH, "every viewpoint visited", Failure.TARGET_LOST),
     Transition(State.NAVIGATE, State.APPROACH, "planner succeeded (or stopped near the goal: missed_tolerance)"),
     *_fails(State.NAVIGATE, "planner failed (stuck: after its own recoveries)", *NAV_FAILURES),
     Transition(State.APPROACH, State.GRASP, "KB can_grasp(target), on entry or once the base pose is reached"),
     *_fails(State.APPROACH, "reached, no can_grasp for approach_look_s", Failure.UNREACHABLE),
     *_fails(State.APPROACH, "no target estimate or base pose", Failure.TARGET_LOST),
     *_fails(State.APPROACH, "planner failed", *NAV_FAILURES),
     Transition(State.GRASP, State.LIFT, "arm lifting, holding or succeeded"),
     *_fails(State.GRASP, "arm failed (closed on nothing)", Failure.GRASP_MISSED),
     Transition(State.LIFT, State.PLACE, "arm succeeded (hold verified)"),
     *_fails(State.LIFT, "arm failed (lost the hold)", Failure.GRASP_MISSED),
     Transition(State.PLACE, State.SUCCESS, "arm succeeded (placed and released)"),
     *_fails(State.PLACE, "arm failed", Failure.PLACE_FAILED)]
    + [Transition(s, State.FAILURE, "its timeout (`<state>_timeout_s`)", Failure.TIMEOUT) for s in TIMED]
    + [Transition(s, State.FAILURE, "mission_budget_s exceeded (final)", Failure.MISSION_TIMEOUT) for s in ACTIVE]
    + [Transition(State.FAILURE, to, "recovery_pause_s over: recovers by category", f) for f, to in RECOVERY.items()]
    + [Transition(State.FAILURE, State.SEARCH, "max_failures_without_progress entries: navigation canceled, "
                  "arm stowed, counters and search cleared", reset=True)])

# how a run ends: (state, condition) for the diagram's end marks
ENDS: Tuple[Tuple[State, str], ...] = ((State.SUCCESS, ""), (State.FAILURE, "final (mission_timeout)"))


def observed(before: Memory, after: Memory) -> Optional[Tuple[State, State, Optional[Failure], bool]]:
    """The key of the transition one ``step()`` made from ``before`` to ``after`` (None: it
    stayed). A step enters at most one state: a new history entry."""
    known = max(len(before.history), 1)  # the first step writes the initial state's entry
    if len(after.history) <= known:
        return None
    source, target = before.state, after.state
    if target is State.FAILURE:
        return source, target, after.failure, False
    if source is State.FAILURE:
        if after.resets > before.resets:
            return source, target, None, True
        return source, target, before.failure, False
    return source, target, None, False


def mermaid(transitions=TRANSITIONS) -> str:
    """A Mermaid state diagram of the table: one arrow per (source, target), its rows'
    labels joined."""
    edges: Dict[Tuple[State, State], List[str]] = {}
    for row in transitions:
        labels = edges.setdefault((row.source, row.target), [])
        if row.label not in labels:
            labels.append(row.label)
    lines = ["stateDiagram-v2", f"    [*] --> {INITIAL.value}"]
    for (source, target), labels in edges.items():
        lines.append(f"    {source.value} --> {target.value} : {', '.join(labels)}")
    for state, when in ENDS:
        lines.append(f"    {state.value} --> [*]" + (f" : {when}" if when else ""))
    return "\n".join(lines) + "\n"


def table_markdown(transitions=TRANSITIONS) -> str:
    """The table in Markdown, rows with the same target and condition on one line (their
    sources and categories listed) where they make up every combination of the two."""
    groups: Dict[tuple, List[Transition]] = {}
    for r in transitions:
        groups.setdefault((r.target, r.when, r.reset), []).append(r)
    lines = ["| from | to | when | failure category |", "|---|---|---|---|"]

    def line(rows: List[Transition]) -> str:
        sources = list(dict.fromkeys(r.source.value for r in rows))
        categories = list(dict.fromkeys("(structured reset)" if r.reset else r.failure.value
                                        for r in rows if r.reset or r.failure))
        return f"| {', '.join(sources)} | {rows[0].target.value} | {rows[0].when} | {', '.join(categories)} |"

    for rows in groups.values():
        product = {(s, f) for s in {r.source for r in rows} for f in {r.failure for r in rows}}
        if product == {(r.source, r.failure) for r in rows}:
            lines.append(line(rows))
        else:
            lines.extend(line([r]) for r in rows)
    return "\n".join(lines) + "\n"
