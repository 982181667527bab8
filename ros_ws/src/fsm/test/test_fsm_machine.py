"""The transition function, state by state, without ROS: observations in, states and
actions out."""
import dataclasses
import math

import pytest
from fsm_scene import BASE_GOAL, CFG, NS, POSE, TABLE, TARGET, WALLS
from navgrasp_common.core.pose import Pose2D

from fsm.core.machine import (ArmCommand, ArmGoal, Failure, GoalStatus, Memory, NavCancel, NavGoal,
                              Observation, State, step, timeout_of)


def obs(t_s, **kw):
    base = dict(t_ns=int(round(t_s * NS)), pose=POSE, table=TABLE, walls=WALLS)
    base.update(kw)
    return Observation(**base)


def nav(goal, state, reason=""):
    return GoalStatus(state, reason, goal.stamp_ns)


def arm(stamp, phase, reason=""):
    return GoalStatus(phase, reason, stamp)


def only(actions, kind):
    found = [a for a in actions if isinstance(a, kind)]
    assert len(found) == 1, actions
    return found[0]


def run_to_search():
    mem, actions = step(Memory(), obs(0.0, pose=None), CFG)
    assert mem.state is State.IDLE and not actions  # no pose yet
    mem, actions = step(mem, obs(0.1), CFG)
    assert mem.state is State.SEARCH
    assert only(actions, ArmCommand).command == "stow"
    return mem


def run_to_navigate():
    mem = run_to_search()
    mem, actions = step(mem, obs(0.2), CFG)
    mem, actions = step(mem, obs(0.3, target=TARGET, target_found=True), CFG)
    assert mem.state is State.NAVIGATE and isinstance(actions[0], NavCancel)
    return mem


def run_to_approach():
    mem = run_to_navigate()
    mem, actions = step(mem, obs(0.4, target=TARGET, base_goal=BASE_GOAL), CFG)
    goal = only(actions, NavGoal)
    mem, _ = step(mem, obs(5.0, target=TARGET, base_goal=BASE_GOAL, nav=nav(goal, "succeeded")), CFG)
    assert mem.state is State.APPROACH
    return mem


def run_to_grasp():
    mem = run_to_approach()
    mem, actions = step(mem, obs(5.1, target=TARGET, base_goal=BASE_GOAL), CFG)
    goal = only(actions, NavGoal)
    done = nav(goal, "succeeded")
    mem, actions = step(mem, obs(7.0, target=TARGET, base_goal=BASE_GOAL, nav=done, can_grasp=True), CFG)
    assert mem.state is State.GRASP
    return mem, only(actions, ArmGoal)


# ---------------------------------------------------------------------- IDLE, SEARCH
def test_idle_waits_for_pose_and_map_then_searches_with_the_arm_stowed():
    mem = run_to_search()
    assert mem.viewpoints[0].x == POSE.x and mem.viewpoints[0].y == POSE.y  # first: turn where it stands
    assert mem.history[0][0] == "idle" and mem.history[-1][0] == "search"


def test_search_visits_the_viewpoints_dwelling_at_each_then_fails_target_lost():
    mem = run_to_search()
    mem, actions = step(mem, obs(0.2), CFG)
    goal, t = only(actions, NavGoal), 0.2
    seen = [goal.pose]
    while True:
        t += 3.0
        done = nav(goal, "succeeded")
        mem, actions = step(mem, obs(t, nav=done), CFG)
        assert not actions and mem.state is State.SEARCH  # reached: dwell first
        mem, actions = step(mem, obs(t + CFG.search_dwell_s / 2, nav=done), CFG)
        assert not actions
        t += CFG.search_dwell_s
        mem, actions = step(mem, obs(t, nav=done), CFG)
        if mem.state is not State.SEARCH:
            break
        goal = only(actions, NavGoal)
        seen.append(goal.pose)
    # where it stands, then the table's sides but the +x one (within room_margin_m of the wall)
    assert seen == list(mem.viewpoints) and len(set(seen)) == 4
    assert mem.state is State.FAILURE and mem.failure is Failure.TARGET_LOST


def test_a_failed_viewpoint_is_skipped():
    mem = run_to_search()
    mem, actions = step(mem, obs(0.2), CFG)
    first = only(actions, NavGoal)
    mem, actions = step(mem, obs(0.3, nav=nav(first, "failed", "goal_in_obstacle")), CFG)
    assert only(actions, NavGoal).pose == mem.viewpoints[1] and mem.state is State.SEARCH


def test_search_leaves_only_when_the_target_is_found():
    mem = run_to_search()
    mem, _ = step(mem, obs(0.2, target=TARGET, target_found=False), CFG)
    assert mem.state is State.SEARCH  # seen but not (yet) a goal on the table for the KB
    mem, actions = step(mem, obs(0.3, target=TARGET, target_found=True), CFG)
    assert mem.state is State.NAVIGATE and isinstance(actions[0], NavCancel)


# ---------------------------------------------------------------------- NAVIGATE
def test_navigate_heads_for_the_table_until_the_base_goal_comes_then_drives_to_it():
    mem = run_to_navigate()
    mem, actions = step(mem, obs(0.35), CFG)
    assert not actions and mem.state is State.NAVIGATE  # no estimate: nowhere to head for
    mem, actions = step(mem, obs(0.4, target=TARGET), CFG)
    head = only(actions, NavGoal)
    assert mem.head_start and TABLE.to_local(head.pose.x, head.pose.y)[1] == pytest.approx(-0.4 - CFG.head_start_m)
    mem, actions = step(mem, obs(0.5, target=TARGET, nav=nav(head, "failed", "goal_in_obstacle")), CFG)
    assert not actions and mem.state is State.NAVIGATE  # whatever becomes of it: wait for the base goal
    mem, actions = step(mem, obs(0.6, target=TARGET, base_goal=BASE_GOAL), CFG)
    goal = only(actions, NavGoal)
    assert goal.pose == BASE_GOAL and not mem.head_start
    mem, _ = step(mem, obs(4.0, target=TARGET, base_goal=BASE_GOAL, nav=nav(goal, "succeeded")), CFG)
    assert mem.state is State.APPROACH


def test_without_a_head_start_navigate_waits_for_the_base_goal():
    waits = dataclasses.replace(CFG, head_start_m=0.0)
    mem = run_to_navigate()
    mem, actions = step(mem, obs(0.4, target=TARGET), waits)
    assert not actions and mem.nav_goal is None
    mem, actions = step(mem, obs(0.5, target=TARGET, base_goal=BASE_GOAL), waits)
    assert only(actions, NavGoal).pose == BASE_GOAL


def test_a_moved_base_goal_is_sent_again_and_stale_statuses_are_ignored():
    mem = run_to_navigate()
    mem, actions = step(mem, obs(0.4, base_goal=BASE_GOAL), CFG)
    first = only(actions, NavGoal)
    moved = Pose2D(BASE_GOAL.x + 0.1, BASE_GOAL.y, BASE_GOAL.yaw)
    mem, actions = step(mem, obs(1.0, base_goal=moved), CFG)
    second = only(actions, NavGoal)
    assert second.stamp_ns > first.stamp_ns
    mem, actions = step(mem, obs(2.0, base_goal=moved, nav=nav(first, "succeeded")), CFG)
    assert mem.state is State.NAVIGATE and not actions  # the old goal's success is not ours
    mem, _ = step(mem, obs(3.0, base_goal=moved, nav=nav(second, "succeeded")), CFG)
    assert mem.state is State.APPROACH


@pytest.mark.parametrize("reason, failure", [("stuck", Failure.STUCK), ("no_path", Failure.NAVIGATION)])
def test_a_failed_drive_is_categorised_and_recovers_through_search(reason, failure):
    mem = run_to_navigate()
    mem, actions = step(mem, obs(0.4, base_goal=BASE_GOAL), CFG)
    goal = only(actions, NavGoal)
    mem, _ = step(mem, obs(4.0, base_goal=BASE_GOAL, nav=nav(goal, "failed", reason)), CFG)
    assert mem.state is State.FAILURE and mem.failure is failure and mem.reason == reason
    mem, _ = step(mem, obs(4.0 + CFG.recovery_pause_s / 2), CFG)
    assert mem.state is State.FAILURE
    mem, _ = step(mem, obs(4.0 + CFG.recovery_pause_s), CFG)
    assert mem.state is State.SEARCH and mem.viewpoint == 0


# ---------------------------------------------------------------------- APPROACH, GRASP, LIFT, PLACE
def test_approach_hands_over_to_grasp_only_when_can_grasp_holds():
    mem = run_to_approach()
    mem, actions = step(mem, obs(5.1, target=TARGET, base_goal=BASE_GOAL), CFG)
    goal = only(actions, NavGoal)
    assert goal.pose == BASE_GOAL
    done = nav(goal, "succeeded")
    mem, _ = step(mem, obs(6.0, target=TARGET, base_goal=BASE_GOAL, nav=done, can_grasp=False), CFG)
    assert mem.state is State.APPROACH
    mem, actions = step(mem, obs(6.5, target=TARGET, base_goal=BASE_GOAL, nav=done, can_grasp=True), CFG)
    assert mem.state is State.GRASP and only(actions, ArmGoal).target == TARGET


def test_approach_grasps_at_once_where_can_grasp_holds_on_entry():
    """The base stopped within the reach tolerance of a base goal that a refined estimate
    moved by 3 cm: no drive (a correction that small would cost a back-off and a new leg)."""
    mem = run_to_approach()
    nudged = Pose2D(BASE_GOAL.x + 0.03, BASE_GOAL.y, BASE_GOAL.yaw)
    mem, actions = step(mem, obs(5.1, target=TARGET, base_goal=nudged, can_grasp=True), CFG)
    assert mem.state is State.GRASP and only(actions, ArmGoal).target == TARGET
    assert not [a for a in actions if isinstance(a, NavGoal)]


def test_a_base_stopped_just_outside_the_planner_tolerance_grasps_when_can_grasp_holds():
    mem = run_to_approach()
    mem, actions = step(mem, obs(5.1, target=TARGET, base_goal=BASE_GOAL), CFG)
    near = nav(only(actions, NavGoal), "failed", "missed_tolerance")
    mem, _ = step(mem, obs(6.0, target=TARGET, base_goal=BASE_GOAL, nav=near, can_grasp=False), CFG)
    assert mem.state is State.APPROACH  # the arm's reach decides, not the planner's centimetres
    mem, actions = step(mem, obs(6.5, target=TARGET, base_goal=BASE_GOAL, nav=near, can_grasp=True), CFG)
    assert mem.state is State.GRASP and only(actions, ArmGoal).target == TARGET
    # any other planner failure in APPROACH is one
    mem = run_to_approach()
    mem, actions = step(mem, obs(5.1, target=TARGET, base_goal=BASE_GOAL), CFG)
    mem, _ = step(mem, obs(6.0, target=TARGET, base_goal=BASE_GOAL, can_grasp=True,
                           nav=nav(only(actions, NavGoal), "failed", "no_path")), CFG)
    assert mem.state is State.FAILURE and mem.failure is Failure.NAVIGATION


def test_a_base_goal_missed_by_centimetres_goes_on_to_approach():
    mem = run_to_navigate()
    mem, actions = step(mem, obs(0.4, base_goal=BASE_GOAL), CFG)
    goal = only(actions, NavGoal)
    mem, _ = step(mem, obs(4.0, base_goal=BASE_GOAL, nav=nav(goal, "failed", "missed_tolerance")), CFG)
    assert mem.state is State.APPROACH and mem.failures == 0


def test_approach_without_can_grasp_fails_unreachable_and_recovers_through_navigate():
    mem = run_to_approach()
    mem, actions = step(mem, obs(5.1, target=TARGET, base_goal=BASE_GOAL), CFG)
    done = nav(only(actions, NavGoal), "succeeded")
    t = 6.0
    while mem.state is State.APPROACH:
        mem, _ = step(mem, obs(t, target=TARGET, base_goal=BASE_GOAL, nav=done), CFG)
        t += 0.5
    assert mem.failure is Failure.UNREACHABLE and math.isclose(t - 6.5, CFG.approach_look_s, abs_tol=0.51)
    mem, _ = step(mem, obs(t + CFG.recovery_pause_s), CFG)
    assert mem.state is State.NAVIGATE


def test_approach_resends_a_refined_base_goal_a_bounded_number_of_times():
    mem = run_to_approach()
    sent = 0
    for k in range(5):
        goal = Pose2D(BASE_GOAL.x + 0.1 * k, BASE_GOAL.y, BASE_GOAL.yaw)
        mem, actions = step(mem, obs(5.1 + k, target=TARGET, base_goal=goal), CFG)
        sent += len([a for a in actions if isinstance(a, NavGoal)])
    assert sent == 1 + CFG.approach_max_adjust


def test_grasp_lift_place_success():
    mem, goal = run_to_grasp()
    mem, _ = step(mem, obs(8.0, arm=arm(goal.stamp_ns, "closing")), CFG)
    assert mem.state is State.GRASP
    mem, _ = step(mem, obs(9.0, arm=arm(goal.stamp_ns - 1, "lifting")), CFG)
    assert mem.state is State.GRASP  # another goal's status
    mem, _ = step(mem, obs(9.5, arm=arm(goal.stamp_ns, "lifting")), CFG)
    assert mem.state is State.LIFT
    mem, actions = step(mem, obs(11.0, arm=arm(goal.stamp_ns, "succeeded")), CFG)
    assert mem.state is State.PLACE
    place = only(actions, ArmCommand)
    assert place.command == "place" and place.target == TARGET  # back where it was picked
    mem, _ = step(mem, obs(15.0, arm=arm(place.stamp_ns, "succeeded")), CFG)
    assert mem.state is State.SUCCESS and mem.terminal
    assert step(mem, obs(16.0), CFG) == (mem, [])
    assert [h[0] for h in mem.history] == ["idle", "search", "navigate", "approach", "grasp", "lift",
                                           "place", "success"]


def test_a_missed_grasp_retries_from_approach():
    mem, goal = run_to_grasp()
    mem, _ = step(mem, obs(9.0, arm=arm(goal.stamp_ns, "failed", "closed_on_nothing")), CFG)
    assert mem.state is State.FAILURE and mem.failure is Failure.GRASP_MISSED
    assert "closed_on_nothing" in mem.history[-1][2]
    mem, _ = step(mem, obs(9.0 + CFG.recovery_pause_s), CFG)
    assert mem.state is State.APPROACH


def test_every_entry_into_failure_counts_and_five_without_progress_reset():
    mem, goal = run_to_grasp()
    t = 9.0
    for k in range(1, CFG.max_failures_without_progress + 1):
        mem, _ = step(mem, obs(t, arm=arm(mem.arm_stamp, "failed", "missed")), CFG)
        assert mem.state is State.FAILURE and mem.failures == k and mem.failures_since_progress == k
        t += CFG.recovery_pause_s
        mem, actions = step(mem, obs(t, target=TARGET, base_goal=BASE_GOAL), CFG)
        if k < CFG.max_failures_without_progress:
            assert mem.state is State.APPROACH  # retried: no new stage reached, the count stays
            mem, actions = step(mem, obs(t + 0.1, target=TARGET, base_goal=BASE_GOAL), CFG)
            done = nav(only(actions, NavGoal), "succeeded")
            mem, actions = step(mem, obs(t + 0.2, target=TARGET, base_goal=BASE_GOAL, nav=done, can_grasp=True),
                                CFG)
            assert mem.state is State.GRASP
            t += 0.3
    assert mem.state is State.SEARCH and mem.resets == 1 and mem.failures_since_progress == 0
    assert mem.failures == CFG.max_failures_without_progress
    assert any(isinstance(a, NavCancel) for a in actions)
    assert any(isinstance(a, ArmCommand) and a.command == "stow" for a in actions)
    assert "structured reset" in mem.history[-1][2]


def test_progress_clears_the_count_since_progress_but_not_the_total():
    mem = run_to_navigate()
    mem, actions = step(mem, obs(0.4, base_goal=BASE_GOAL), CFG)
    mem, _ = step(mem, obs(1.0, base_goal=BASE_GOAL, nav=nav(only(actions, NavGoal), "failed", "no_path")), CFG)
    assert (mem.failures, mem.failures_since_progress) == (1, 1)
    mem, _ = step(mem, obs(1.0 + CFG.recovery_pause_s), CFG)  # -> SEARCH, not a new stage
    mem, _ = step(mem, obs(3.0, target=TARGET, target_found=True), CFG)  # -> NAVIGATE, not new either
    mem, actions = step(mem, obs(3.1, base_goal=BASE_GOAL), CFG)
    mem, _ = step(mem, obs(6.0, base_goal=BASE_GOAL, nav=nav(only(actions, NavGoal), "succeeded")), CFG)
    assert mem.state is State.APPROACH and (mem.failures, mem.failures_since_progress) == (1, 0)


# ---------------------------------------------------------------------- timeouts, budget
@pytest.mark.parametrize("state", [State.IDLE, State.SEARCH, State.NAVIGATE, State.APPROACH, State.GRASP,
                                   State.LIFT, State.PLACE])
def test_each_state_has_one_timeout_that_fails_and_recovers_through_search(state):
    limit = timeout_of(state, CFG)
    mem = Memory(state=state, entered_ns=0, start_ns=0, picked=TARGET, arm_stamp=1,
                 viewpoints=(POSE,), nav_goal=NavGoal(POSE, 1))
    idle = dict(pose=None) if state is State.IDLE else dict(target=TARGET, base_goal=BASE_GOAL)
    kept, _ = step(mem, obs(limit, **idle), CFG)
    assert kept.state is state
    mem, actions = step(mem, obs(limit + 0.01, **idle), CFG)
    assert mem.state is State.FAILURE and mem.failure is Failure.TIMEOUT and state.value in mem.reason
    assert any(isinstance(a, NavCancel) for a in actions)
    if state in (State.GRASP, State.LIFT, State.PLACE):
        assert any(isinstance(a, ArmCommand) and a.command == "abort" for a in actions)
    mem, _ = step(mem, obs(limit + 0.01 + CFG.recovery_pause_s), CFG)
    assert mem.state is State.SEARCH


def test_the_mission_budget_ends_in_a_final_failure():
    mem, goal = run_to_grasp()
    mem, actions = step(mem, obs(CFG.mission_budget_s + 0.01, arm=arm(goal.stamp_ns, "closing")), CFG)
    assert mem.state is State.FAILURE and mem.final and mem.terminal
    assert mem.failure is Failure.MISSION_TIMEOUT
    assert any(isinstance(a, ArmCommand) and a.command == "abort" for a in actions)
    assert step(mem, obs(CFG.mission_budget_s + 10.0), CFG) == (mem, [])


def test_the_same_observations_give_the_same_states_at_the_same_times():
    assert run_to_grasp()[0].history == run_to_grasp()[0].history


def test_a_failed_place_is_retried_and_a_lost_hold_retries_from_approach():
    mem, goal = run_to_grasp()
    mem, _ = step(mem, obs(9.5, arm=arm(goal.stamp_ns, "lifting")), CFG)
    mem, actions = step(mem, obs(11.0, arm=arm(goal.stamp_ns, "succeeded")), CFG)
    place = only(actions, ArmCommand)
    mem, _ = step(mem, obs(12.0, arm=arm(place.stamp_ns, "failed", "timeout")), CFG)
    assert mem.state is State.FAILURE and mem.failure is Failure.PLACE_FAILED
    mem, actions = step(mem, obs(12.0 + CFG.recovery_pause_s), CFG)
    assert mem.state is State.PLACE
    mem, actions = step(mem, obs(12.1 + CFG.recovery_pause_s), CFG)
    again = only(actions, ArmCommand)
    assert again.command == "place" and again.target == TARGET and mem.arm_stamp == again.stamp_ns
    lost, goal2 = run_to_grasp()
    lost, _ = step(lost, obs(9.5, arm=arm(goal2.stamp_ns, "holding")), CFG)
    lost, _ = step(lost, obs(10.5, arm=arm(goal2.stamp_ns, "failed", "slipped")), CFG)
    assert lost.state is State.FAILURE and lost.failure is Failure.GRASP_MISSED
    lost, _ = step(lost, obs(10.5 + CFG.recovery_pause_s), CFG)
    assert lost.state is State.APPROACH
