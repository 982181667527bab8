"""The declared transition table (fsm.core.transitions) against the transition function:
scripted observations drive ``step()`` through every state and failure category, every
transition made must be a row of the table and every row must be made. And the README's
generated diagram must equal what the table gives."""
import os

import pytest
from fsm_scene import BASE_GOAL, CFG, NS, POSE, TABLE, TARGET, WALLS

from fsm import diagram
from fsm.core.machine import (ArmCommand, ArmGoal, Failure, GoalStatus, Memory, NavGoal, Observation, State,
                              step, timeout_of)
from fsm.core.transitions import ACTIVE, TIMED, TRANSITIONS, mermaid, observed, table_markdown

README = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "README.md")


class Drive:
    """A mission driven by scripted observations; every transition's key is kept."""

    def __init__(self, seen: set):
        self.mem, self.t, self.seen, self.actions = Memory(), 0.0, seen, []

    def step(self, dt=0.05, **kw):
        self.t += dt
        fields = dict(t_ns=int(round(self.t * NS)), pose=POSE, table=TABLE, walls=WALLS, target=TARGET,
                      base_goal=BASE_GOAL)
        fields.update(kw)
        before = self.mem
        self.mem, self.actions = step(before, Observation(**fields), CFG)
        key = observed(before, self.mem)
        if key is not None:
            self.seen.add(key)
        return self

    def sent(self, kind):
        found = [a for a in self.actions if isinstance(a, kind)]
        assert len(found) == 1, self.actions
        return found[0]

    @property
    def state(self):
        return self.mem.state

    # -- reaching each state the ordinary way
    def to_search(self):
        self.step(pose=None)
        self.step()
        assert self.state is State.SEARCH
        return self

    def to_navigate(self):
        self.to_search().step()
        self.step(target_found=True)
        assert self.state is State.NAVIGATE
        return self

    def to_approach(self):
        self.to_navigate().step()
        goal = self.sent(NavGoal)
        self.step(1.0, nav=GoalStatus("succeeded", "", goal.stamp_ns))
        assert self.state is State.APPROACH
        return self

    def approach_goal(self):
        self.step()
        return self.sent(NavGoal)

    def to_grasp(self):
        goal = self.to_approach().approach_goal()
        self.step(1.0, nav=GoalStatus("succeeded", "", goal.stamp_ns), can_grasp=True)
        assert self.state is State.GRASP
        return self.sent(ArmGoal)

    def to_lift(self):
        goal = self.to_grasp()
        self.step(arm=GoalStatus("lifting", "", goal.stamp_ns))
        assert self.state is State.LIFT
        return goal

    def to_place(self):
        goal = self.to_lift()
        self.step(1.0, arm=GoalStatus("succeeded", "", goal.stamp_ns))
        assert self.state is State.PLACE
        return self.sent(ArmCommand)

    def reach(self, state):
        {State.IDLE: lambda: self.step(pose=None), State.SEARCH: self.to_search, State.NAVIGATE: self.to_navigate,
         State.APPROACH: self.to_approach, State.GRASP: self.to_grasp, State.LIFT: self.to_lift,
         State.PLACE: self.to_place}[state]()
        assert self.state is state
        return self

    def recover(self, **kw):
        assert self.state is State.FAILURE
        self.step(CFG.recovery_pause_s, **kw)
        return self


def _scenarios(seen):
    """Every state and failure category, each failure recovered from."""
    d = Drive(seen)
    place = d.to_place()  # the whole mission
    d.step(1.0, arm=GoalStatus("succeeded", "", place.stamp_ns))
    assert d.state is State.SUCCESS

    d = Drive(seen).to_search()  # every viewpoint visited, never found
    while d.state is State.SEARCH:
        d.step()
        goal = d.mem.nav_goal
        d.step(1.0, nav=GoalStatus("failed", "no_path", goal.stamp_ns))
    assert d.mem.failure is Failure.TARGET_LOST
    assert d.recover().state is State.SEARCH

    for reason, failure in (("no_path", Failure.NAVIGATION), ("stuck", Failure.STUCK)):
        d = Drive(seen).to_navigate().step()  # the drive to the table fails
        d.step(1.0, nav=GoalStatus("failed", reason, d.sent(NavGoal).stamp_ns))
        assert d.mem.failure is failure and d.recover().state is State.SEARCH
        d = Drive(seen)  # the last drive fails
        goal = d.to_approach().approach_goal()
        d.step(1.0, nav=GoalStatus("failed", reason, goal.stamp_ns))
        assert d.mem.failure is failure

    d = Drive(seen).to_navigate().step()  # stopped near the goals (missed_tolerance): as reached
    d.step(1.0, nav=GoalStatus("failed", "missed_tolerance", d.sent(NavGoal).stamp_ns))
    assert d.state is State.APPROACH
    d.step(nav=GoalStatus("failed", "missed_tolerance", d.approach_goal().stamp_ns), can_grasp=True)
    assert d.state is State.GRASP

    d = Drive(seen)  # at the base pose but out of reach
    done = GoalStatus("succeeded", "", d.to_approach().approach_goal().stamp_ns)
    while d.state is State.APPROACH:
        d.step(0.5, nav=done)
    assert d.mem.failure is Failure.UNREACHABLE and d.recover().state is State.NAVIGATE

    d = Drive(seen).to_approach().step(target=None)  # the estimate is gone
    assert d.mem.failure is Failure.TARGET_LOST

    d = Drive(seen)  # the pads close on nothing: retried from APPROACH
    goal = d.to_grasp()
    d.step(arm=GoalStatus("failed", "closed_on_nothing", goal.stamp_ns))
    assert d.mem.failure is Failure.GRASP_MISSED and d.recover().state is State.APPROACH

    d = Drive(seen)  # the hold is lost while lifting
    goal = d.to_lift()
    d.step(arm=GoalStatus("failed", "slipped", goal.stamp_ns))
    assert d.mem.failure is Failure.GRASP_MISSED

    d = Drive(seen)  # the place fails: placed again
    cmd = d.to_place()
    d.step(arm=GoalStatus("failed", "timeout", cmd.stamp_ns))
    assert d.mem.failure is Failure.PLACE_FAILED and d.recover().state is State.PLACE

    for state in TIMED:  # each state's own timeout, recovered through SEARCH
        d = Drive(seen).reach(state)
        d.step(timeout_of(state, CFG) + 0.1, pose=None if state is State.IDLE else POSE)
        assert d.mem.failure is Failure.TIMEOUT and d.recover().state is State.SEARCH

    for state in ACTIVE:  # the mission budget, from wherever it runs out
        d = Drive(seen).reach(State.APPROACH if state is State.FAILURE else state)
        if state is State.FAILURE:
            d.step(pose=POSE, target=None)
        d.step(CFG.mission_budget_s + d.mem.start_ns / NS - d.t + 0.01, pose=None if state is State.IDLE else POSE)
        assert d.mem.failure is Failure.MISSION_TIMEOUT and d.mem.terminal, (state, d.mem.history)

    d = Drive(seen)  # five misses without progress: the structured reset
    goal = d.to_grasp()
    for _ in range(CFG.max_failures_without_progress):
        d.step(arm=GoalStatus("failed", "missed", d.mem.arm_stamp))
        d.recover()
        if d.state is State.APPROACH:
            done = GoalStatus("succeeded", "", d.approach_goal().stamp_ns)
            d.step(nav=done, can_grasp=True)
    assert d.state is State.SEARCH and d.mem.resets == 1


def test_every_transition_made_is_declared_and_every_declared_one_is_made():
    seen = set()
    _scenarios(seen)
    declared = {row.key for row in TRANSITIONS}
    assert len(declared) == len(TRANSITIONS), "a row is declared twice"
    undeclared = seen - declared
    assert not undeclared, f"transitions step() made that the table lacks: {sorted(map(str, undeclared))}"
    unmade = declared - seen
    assert not unmade, f"table rows no scenario made: {sorted(map(str, unmade))}"


def test_the_diagram_has_one_arrow_per_state_pair_and_the_end_marks():
    text = mermaid()
    assert text.startswith("stateDiagram-v2\n    [*] --> idle\n")
    pairs = {(r.source.value, r.target.value) for r in TRANSITIONS}
    arrows = [line.split(" : ")[0].strip() for line in text.splitlines()[2:]]
    assert sorted(arrows) == sorted([f"{a} --> {b}" for a, b in pairs] + ["success --> [*]", "failure --> [*]"])
    assert ";" not in text  # a statement separator in Mermaid
    assert "| idle, search, navigate, approach, grasp, lift, place | failure |" in table_markdown()


def test_the_readme_holds_the_generated_diagram():
    with open(README, encoding="utf-8") as fh:
        text = fh.read()
    assert diagram.replace_block(text, diagram.block()) == text, \
        "the fsm README's diagram is stale: run python -m fsm.diagram"
    assert diagram.main([README, "--check"]) == 0


def test_the_generator_refuses_a_readme_without_its_markers(tmp_path, capsys):
    path = tmp_path / "README.md"
    path.write_text("# no markers here\n")
    assert diagram.main([str(path)]) == 2
    assert "expected one" in capsys.readouterr().err
    path.write_text(f"a\n{diagram.BEGIN}\nold\n{diagram.END}\nb\n")
    assert diagram.main([str(path), "--check"]) == 1
    assert diagram.main([str(path)]) == 0 and diagram.main([str(path), "--check"]) == 0
    assert path.read_text().startswith("a\n") and path.read_text().endswith("\nb\n")


@pytest.mark.parametrize("row", TRANSITIONS, ids=lambda r: f"{r.source.value}-{r.target.value}-"
                         f"{'reset' if r.reset else (r.failure.value if r.failure else 'ok')}")
def test_every_row_names_its_condition(row):
    assert row.when and "|" not in row.when
