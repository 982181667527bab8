"""Crash recovery in the FSM's core: its memory survives a JSON round trip (the resume
file), and a planner or arm that lost the pending goal (it was restarted and reports
'idle') gets it again, while a status about our goal, or an early 'idle', changes nothing."""
import json

from fsm_scene import BASE_GOAL, CFG, NS, POSE, TABLE, TARGET, WALLS

from fsm.core.machine import (ArmCommand, ArmGoal, Failure, GoalStatus, Memory, NavGoal, Observation, State,
                              step)
from fsm.core.resume import memory_doc, memory_of


def obs(t_s, **kw):
    fields = dict(t_ns=int(round(t_s * NS)), pose=POSE, table=TABLE, walls=WALLS, target=TARGET,
                  base_goal=BASE_GOAL)
    fields.update(kw)
    return Observation(**fields)


def navigating():
    mem, _ = step(Memory(), obs(0.05), CFG)  # IDLE -> SEARCH
    mem, _ = step(mem, obs(0.10, target_found=True), CFG)  # -> NAVIGATE
    mem, actions = step(mem, obs(0.15), CFG)
    assert mem.state is State.NAVIGATE and isinstance(actions[0], NavGoal)
    return mem, actions[0]


def test_memory_survives_the_resume_file():
    mem, _ = navigating()
    mem = mem.__class__(**{**mem.__dict__, "arm_stamp": 5, "picked": TARGET, "failure": Failure.TIMEOUT})
    again = memory_of(json.loads(json.dumps(memory_doc(mem))))
    assert again == mem
    search, _ = step(Memory(), obs(0.05), CFG)
    assert memory_of(json.loads(json.dumps(memory_doc(search)))) == search  # viewpoints too


def test_a_planner_that_lost_the_goal_gets_it_again():
    mem, goal = navigating()
    g = goal.stamp_ns
    # early 'idle' (before the planner took the goal) and statuses about our goal: nothing sent
    for t, status in ((0.3, GoalStatus("idle", "", 0, int(0.3 * NS))),
                      (2.0, GoalStatus("active", "", g, int(2.0 * NS)))):
        mem, actions = step(mem, obs(t, nav=status), CFG)
        assert actions == [] and mem.nav_goal.stamp_ns == g
    # a restarted planner: idle, no goal, well after ours -> the same pose, a new stamp
    lost = GoalStatus("idle", "", 0, int(4.0 * NS))
    mem, actions = step(mem, obs(4.05, nav=lost), CFG)
    assert len(actions) == 1 and isinstance(actions[0], NavGoal)
    assert actions[0].pose == goal.pose and actions[0].stamp_ns == int(4.05 * NS)
    assert mem.state is State.NAVIGATE and mem.nav_goal == actions[0]


def test_an_arm_that_lost_the_goal_gets_the_grasp_again_and_a_lost_hold_fails():
    grasp = Memory(state=State.GRASP, entered_ns=10 * NS, start_ns=0, arm_stamp=10 * NS, picked=TARGET)
    idle = GoalStatus("idle", "", 0, 12 * NS)
    mem, actions = step(grasp, obs(12.05, arm=idle), CFG)
    assert actions == [ArmGoal(TARGET, int(12.05 * NS))] and mem.arm_stamp == int(12.05 * NS)
    assert mem.state is State.GRASP
    lift = Memory(state=State.LIFT, entered_ns=10 * NS, start_ns=0, arm_stamp=10 * NS, picked=TARGET)
    mem, actions = step(lift, obs(12.05, arm=idle), CFG)
    assert mem.state is State.FAILURE and mem.failure is Failure.GRASP_MISSED
    place = Memory(state=State.PLACE, entered_ns=10 * NS, start_ns=0, arm_stamp=10 * NS, picked=TARGET)
    mem, actions = step(place, obs(12.05, arm=idle), CFG)
    assert actions == [ArmCommand("place", int(12.05 * NS), TARGET)] and mem.state is State.PLACE
