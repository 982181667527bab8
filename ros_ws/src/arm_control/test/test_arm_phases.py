"""The grasp phase machine, driven by synthetic observations: every phase and failure."""
import dataclasses
import math

import numpy as np
import pytest

from arm_control.core import phases as P

from arm_fixtures import approach_pose, target_on

OPEN = (0.0, 0.0)  # finger joints (m): pads 0.11 apart
ON_CYLINDER = (0.015, 0.015)  # pads stopped at 0.08
CLOSED = (0.04, 0.04)  # pads fully closed, 0.03
START = np.array(P.CARRY_POSE)


@pytest.fixture(scope="module")
def setup(arm, table):
    target = np.array(target_on(table, 0.2, -0.1))
    base = approach_pose(table, 0.2, -0.1)
    plan = arm.planner.plan(target, base, table, start=START)
    assert plan.ok
    return arm.context, plan, target, base, table


class Run:
    """Feeds observations to the machine, keeping the state and the last actions."""

    def __init__(self, ctx, time=0.0):
        self.ctx = ctx
        self.state = P.GraspState(since=time)
        self.t = time
        self.actions = ()
        self.joints = START.copy()
        self.fingers = OPEN
        self.touch = False
        self.effort = {}
        self.effort_stamp = -math.inf
        self.target = None

    def step(self, dt=0.02, **kw):
        self.t += dt
        obs = P.Observation(self.t, kw.pop("joints", self.joints), kw.pop("fingers", self.fingers),
                            kw.pop("touch", self.touch), kw.pop("effort", self.effort),
                            kw.pop("effort_stamp", self.effort_stamp), kw.pop("target", self.target), **kw)
        self.state, self.actions = P.step(self.state, obs, self.ctx)
        return self.state.phase

    def run(self, seconds, **kw):
        """Step for ``seconds``; ``actions`` are then all the actions of those steps."""
        end = self.t + seconds
        actions = []
        while self.t < end - 1e-9:
            self.step(**kw)
            actions += self.actions
        self.actions = tuple(actions)
        return self.state.phase

    def of(self, kind):
        return [a for a in self.actions if isinstance(a, kind)]


def _to_pregrasp(setup):
    ctx, plan, target, _, _ = setup
    r = Run(ctx)
    r.target = P.TargetEstimate(target, 0.0)
    assert r.step(command=P.Command(P.CommandKind.GRASP, 0.01)) is P.Phase.PLANNING
    (req,) = r.of(P.RequestPlan)
    np.testing.assert_allclose(req.target, target)
    np.testing.assert_allclose(req.start, START)
    assert not req.refine
    assert r.step(plan=plan) is P.Phase.PRE_GRASP
    assert r.of(P.SetGripper)[0].opening == pytest.approx(0.11)
    (traj,) = r.of(P.SendTrajectory)
    np.testing.assert_allclose(traj.trajectory.final, plan.pregrasp.joints)
    np.testing.assert_allclose(traj.trajectory.start, START)
    return r, plan


def _to_closing(setup):
    r, plan = _to_pregrasp(setup)
    r.joints = plan.pregrasp.joints.copy()
    r.target = P.TargetEstimate(r.target.position + 0.003, r.t + 0.05)  # a closer view: 5 mm off
    assert r.run(0.1) is P.Phase.DESCENDING
    np.testing.assert_allclose(r.of(P.SendTrajectory)[0].trajectory.final, plan.grasp.joints)
    r.joints = plan.grasp.joints.copy()
    assert r.step() is P.Phase.CLOSING
    assert r.of(P.SetGripper)[0].opening == pytest.approx(0.03)
    return r, plan


def _to_holding(setup):
    r, plan = _to_closing(setup)
    r.fingers, r.touch = ON_CYLINDER, True
    assert r.run(0.25) is P.Phase.CLOSING  # the pads must stay stopped for settle_time
    assert r.run(0.1) is P.Phase.LIFTING
    np.testing.assert_allclose(r.of(P.SendTrajectory)[0].trajectory.final, plan.lift.joints)
    r.joints = plan.lift.joints.copy()
    assert r.step() is P.Phase.HOLDING
    return r, plan


def test_the_whole_grasp_succeeds(setup):
    r, plan = _to_holding(setup)
    since = r.state.since
    r.effort = {"shoulder_joint": 0.4, "FL": 1.0}  # wheels are not watched
    r.effort_stamp = since + 1.0
    assert r.run(2.9) is P.Phase.HOLDING  # hold_time not over
    assert r.run(0.2) is P.Phase.SUCCEEDED
    status = P.status_of(r.state, P.Observation(r.t, r.joints, r.fingers, True), setup[0])
    assert status["state"] == "succeeded" and status["reason"] == "" and status["holding"]
    assert status["goal_stamp"] == pytest.approx(0.01) and status["grasp"] == plan.candidate
    assert status["tcp_targets"]["grasp"] == pytest.approx(plan.grasp.target.position, abs=1e-4)
    assert status["tcp_targets"]["lift"][2] > status["tcp_targets"]["grasp"][2]


def test_phases_end_on_joint_states_not_on_time(setup):
    r, plan = _to_pregrasp(setup)
    assert r.run(3.0) is P.Phase.PRE_GRASP  # the joints are still at the start
    r.joints = plan.pregrasp.joints + 0.02  # near, not within tolerance on the lift (0.01 m)
    assert r.run(0.5) is P.Phase.PRE_GRASP


def test_motion_timeout_fails(setup):
    r, _ = _to_pregrasp(setup)
    deadline = r.state.deadline
    r.run(deadline - r.t - 0.05)
    assert r.state.phase is P.Phase.PRE_GRASP
    assert r.run(0.1) is P.Phase.FAILED
    assert "pre-grasp" in r.state.reason and r.of(P.SendTrajectory)  # the arm is stopped where it is


def test_refined_target_replaces_the_plan(setup, arm):
    ctx, plan, target, base, table = setup
    r, _ = _to_pregrasp(setup)
    r.joints = plan.pregrasp.joints.copy()
    moved = target + np.array([0.02, 0.01, 0.0])
    r.target = P.TargetEstimate(moved, r.t + 0.01)
    assert r.step() is P.Phase.PLANNING
    (req,) = r.of(P.RequestPlan)
    assert req.refine and np.allclose(req.target, moved)
    np.testing.assert_allclose(req.start, plan.pregrasp.joints)
    new_plan = arm.planner.plan(moved, base, table, start=req.start)
    assert r.step(plan=new_plan) is P.Phase.PRE_GRASP
    assert r.state.refinements == 1 and np.allclose(r.state.target, moved)


def test_waits_for_a_view_from_the_pregrasp_then_descends(setup):
    r, plan = _to_pregrasp(setup)
    r.joints = plan.pregrasp.joints.copy()
    assert r.run(0.5) is P.Phase.PRE_GRASP  # no estimate newer than the arrival yet
    assert r.run(0.6) is P.Phase.DESCENDING  # refine_wait (1 s) is over: go with the plan


def test_missed_grasp_reopens_backs_off_and_fails(setup):
    r, plan = _to_closing(setup)
    r.fingers, r.touch = CLOSED, False
    assert r.run(0.35) is P.Phase.RETREATING
    assert r.of(P.SetGripper)[0].opening == pytest.approx(0.11)
    np.testing.assert_allclose(r.of(P.SendTrajectory)[0].trajectory.final, plan.pregrasp.joints)
    assert r.run(0.5) is P.Phase.RETREATING  # until /joint_states shows the pre-grasp
    r.joints, r.fingers = plan.pregrasp.joints.copy(), OPEN
    assert r.step() is P.Phase.FAILED
    assert r.state.reason.startswith("missed grasp")
    assert P.status_of(r.state)["reason"].startswith("missed grasp")


def test_closing_timeout_retreats(setup):
    r, _ = _to_closing(setup)
    r.fingers, r.touch = (0.005, 0.005), True  # stuck at 0.10: neither held nor missed
    assert r.run(3.1) is P.Phase.RETREATING and "closing timed out" in r.state.reason


def test_touch_while_descending_retreats(setup):
    r, plan = _to_pregrasp(setup)
    r.joints = plan.pregrasp.joints.copy()
    r.target = P.TargetEstimate(r.target.position, r.t + 0.05)
    assert r.run(0.06) is P.Phase.DESCENDING
    assert r.step(touch=True) is P.Phase.RETREATING and "touched" in r.state.reason


def test_slip_during_hold(setup):
    r, _ = _to_holding(setup)
    assert r.run(1.0) is P.Phase.HOLDING
    r.fingers, r.touch = CLOSED, False  # the cylinder fell out
    assert r.run(0.2) is P.Phase.HOLDING  # a blip is not a slip
    # re-opens where it is (the cylinder may lie below), then fails once the pads are open
    assert r.run(0.2) is P.Phase.RETREATING
    assert r.state.reason.startswith("slipped while holding")
    assert r.of(P.SetGripper)[0].opening == pytest.approx(0.11)
    np.testing.assert_allclose(r.of(P.SendTrajectory)[0].trajectory.final, r.joints)
    assert r.run(0.2) is P.Phase.RETREATING
    r.fingers = OPEN
    assert r.step() is P.Phase.FAILED


def test_slip_while_lifting(setup):
    r, plan = _to_closing(setup)
    r.fingers, r.touch = ON_CYLINDER, True
    assert r.run(0.4) is P.Phase.LIFTING
    r.touch = False
    assert r.run(0.4) is P.Phase.RETREATING and "slipped while lifting" in r.state.reason
    stay = r.of(P.SendTrajectory)[0].trajectory.final  # no back-off down to the grasp pose
    np.testing.assert_allclose(stay, r.joints)


def test_effort_limit_fails_and_stops_the_arm(setup):
    r, _ = _to_holding(setup)
    r.effort, r.effort_stamp = {"shoulder_joint": 1.0}, r.t + 0.01
    assert r.step() is P.Phase.FAILED
    assert "effort limit: shoulder_joint" in r.state.reason
    (stop,) = r.of(P.SendTrajectory)
    np.testing.assert_allclose(stop.trajectory.final, r.joints)


def test_stale_effort_peaks_are_not_blamed(setup):
    r, _ = _to_holding(setup)
    r.effort, r.effort_stamp = {"shoulder_joint": 1.0}, r.state.since - 0.5  # from before this phase
    assert r.run(0.5) is P.Phase.HOLDING


def test_no_diagnostics_during_the_hold_fails_the_verdict(setup):
    r, _ = _to_holding(setup)
    assert r.run(3.1) is P.Phase.HOLDING  # waiting for /diagnostics covering the hold
    assert r.run(2.1) is P.Phase.FAILED and "no /diagnostics" in r.state.reason


def test_planning_failure_and_timeout(setup, arm):
    ctx, _, target, base, table = setup
    r = Run(ctx)
    r.step(command=P.Command(P.CommandKind.GRASP, 1.0, target + np.array([0.0, 0.0, 2.0])))
    bad = arm.planner.plan(target + np.array([0.0, 0.0, 2.0]), base, table)
    assert r.step(plan=bad) is P.Phase.FAILED and r.state.reason.startswith("no grasp")
    r.step(command=P.Command(P.CommandKind.GRASP, 2.0, target))
    assert r.run(2.1) is P.Phase.FAILED and r.state.reason == "planning timed out"


def test_grasp_without_a_target_fails(setup):
    r = Run(setup[0])
    assert r.step(command=P.Command(P.CommandKind.GRASP, 1.0)) is P.Phase.FAILED
    assert r.state.reason == "no target estimate to grasp"


def test_plan_is_requested_once_joint_states_arrive(setup):
    ctx, _, target, _, _ = setup
    r = Run(ctx)
    assert r.step(joints=None, command=P.Command(P.CommandKind.GRASP, 1.0, target)) is P.Phase.PLANNING
    assert not r.of(P.RequestPlan)
    r.step()
    assert len(r.of(P.RequestPlan)) == 1
    r.step()
    assert not r.of(P.RequestPlan)


def test_stow_raises_the_lift_then_folds(setup):
    r, plan = _to_holding(setup)
    assert r.step(command=P.Command(P.CommandKind.STOW, 5.0)) is P.Phase.STOWING
    traj = r.of(P.SendTrajectory)[0].trajectory
    np.testing.assert_allclose(traj.final, P.CARRY_POSE)
    lift_up = [p for p in traj.points if abs(p.positions[0] - 0.45) < 1e-9]
    first_fold = next(p for p in traj.points if abs(p.positions[3] - plan.lift.joints[3]) > 1e-9)
    assert lift_up and lift_up[0].time_from_start <= first_fold.time_from_start  # lift first
    r.joints = np.array(P.CARRY_POSE)
    assert r.step() is P.Phase.IDLE
    assert P.status_of(r.state)["goal_stamp"] == 5.0


def test_release_opens_then_idles(setup):
    r, _ = _to_holding(setup)
    assert r.step(command=P.Command(P.CommandKind.RELEASE, 6.0)) is P.Phase.RELEASING
    assert r.of(P.SetGripper)[0].opening == pytest.approx(0.11)
    assert r.run(0.5) is P.Phase.RELEASING
    r.fingers = OPEN
    assert r.step() is P.Phase.IDLE
    r2, _ = _to_holding(setup)
    r2.step(command=P.Command(P.CommandKind.RELEASE, 6.0))
    assert r2.run(3.1) is P.Phase.FAILED and "releasing" in r2.state.reason


def test_cancel_stops_and_idles(setup):
    r, _ = _to_pregrasp(setup)
    assert r.step(command=P.Command(P.CommandKind.CANCEL, 3.0)) is P.Phase.IDLE
    assert r.state.reason == "cancelled" and r.of(P.SendTrajectory)


def test_time_going_back_resets(setup):
    r, _ = _to_pregrasp(setup)
    r.t = -1.0
    assert r.step() is P.Phase.IDLE and "went back" in r.state.reason


def test_trajectories_respect_the_velocity_limits(setup):
    r, _ = _to_pregrasp(setup)
    traj = r.of(P.SendTrajectory)[0].trajectory
    limits = setup[0].velocity_limits * setup[0].trajectory.velocity_scale
    assert np.all(traj.peak_velocities() <= limits + 1e-9)


def test_config_is_frozen(setup):
    with pytest.raises(dataclasses.FrozenInstanceError):
        setup[0].config.hold_time = 1.0


def test_place_puts_it_back_where_it_was_grasped_opens_and_leaves(setup):
    r, plan = _to_holding(setup)
    r.effort, r.effort_stamp = {"shoulder_joint": 0.4}, r.state.since + 1.0
    assert r.run(3.1) is P.Phase.SUCCEEDED
    assert r.step(command=P.Command(P.CommandKind.PLACE, 9.0)) is P.Phase.PLACING
    (down,) = r.of(P.SendTrajectory)
    np.testing.assert_allclose(down.trajectory.final, plan.grasp.joints)  # the lift path back down
    assert r.run(0.5) is P.Phase.PLACING  # ends on the joints, not on time
    r.joints = plan.grasp.joints.copy()
    assert r.step() is P.Phase.OPENING and r.of(P.SetGripper)[0].opening == pytest.approx(0.11)
    r.fingers, r.touch = OPEN, False
    assert r.step() is P.Phase.LEAVING
    np.testing.assert_allclose(r.of(P.SendTrajectory)[0].trajectory.final, plan.pregrasp.joints)
    r.joints = plan.pregrasp.joints.copy()
    assert r.step() is P.Phase.SUCCEEDED and P.status_of(r.state)["goal_stamp"] == pytest.approx(9.0)


def test_place_without_a_held_object_fails(setup):
    r, _ = _to_pregrasp(setup)
    r.step(command=P.Command(P.CommandKind.CANCEL, 3.0))
    assert r.step(command=P.Command(P.CommandKind.PLACE, 4.0)) is P.Phase.FAILED
    assert "nothing held" in r.state.reason
