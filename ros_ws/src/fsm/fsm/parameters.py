"""The fsm node's parameters, defined once (see navgrasp_common.core.params).

Core parameters set fields of :class:`~fsm.core.config.FsmConfig` (whose defaults are
these parameters' defaults)."""
from navgrasp_common.core.params import Param, ParamTable

from .core.config import FsmConfig

NODE_NAME = "fsm"

PARAMS = ParamTable(NODE_NAME, [
    Param("mission_budget_s", "Sim seconds for the whole mission; then FAILURE (final) with reason "
          "mission_timeout.", "s", field="mission_budget_s"),
    Param("idle_timeout_s", "Sim seconds in IDLE waiting for the pose estimate and the map.", "s",
          field="idle_timeout_s"),
    Param("search_timeout_s", "Sim seconds in SEARCH.", "s", field="search_timeout_s"),
    Param("navigate_timeout_s", "Sim seconds in NAVIGATE.", "s", field="navigate_timeout_s"),
    Param("approach_timeout_s", "Sim seconds in APPROACH.", "s", field="approach_timeout_s"),
    Param("grasp_timeout_s", "Sim seconds in GRASP.", "s", field="grasp_timeout_s"),
    Param("lift_timeout_s", "Sim seconds in LIFT.", "s", field="lift_timeout_s"),
    Param("place_timeout_s", "Sim seconds in PLACE.", "s", field="place_timeout_s"),
    Param("search_distance_m", "SEARCH viewpoints beside the table's four sides: this far from its "
          "centre.", "m", field="search_distance_m"),
    Param("search_dwell_s", "Sim seconds looking from a reached viewpoint before the next.", "s",
          field="search_dwell_s"),
    Param("room_margin_m", "A viewpoint stays this far inside the walls (others are left out).", "m",
          field="room_margin_m"),
    Param("head_start_m", "Until arm_control places the base (about 2 s after an estimate), NAVIGATE "
          "heads this far out from the table edge nearest the target (0: it waits).", "m",
          field="head_start_m"),
    Param("goal_resend_m", "A base goal that moved farther than this is sent to the planner again.", "m",
          field="goal_resend_m"),
    Param("goal_resend_rad", "... or turned more than this.", "rad", field="goal_resend_rad"),
    Param("approach_max_adjust", "Base goals sent again in APPROACH (the closer look refines it).",
          field="approach_max_adjust"),
    Param("approach_look_s", "Sim seconds at the base goal waiting for can_grasp; then FAILURE "
          "unreachable.", "s", field="approach_look_s"),
    Param("recovery_pause_s", "Sim seconds in FAILURE before the recovery transition.", "s",
          field="recovery_pause_s"),
    Param("max_failures_without_progress", "FAILURE entries without getting further than before, "
          "then a structured reset (counters and search cleared, arm stowed, SEARCH).",
          field="max_failures_without_progress"),
    # ---- knowledge base
    Param("goal_lost_s", "Crash recovery: a planner or arm status 'idle' that is not about the FSM's "
          "pending goal, stamped this many sim seconds after it, means the node lost the goal (it was "
          "restarted): the goal is sent again (the grasp goal, the place command; during LIFT the hold "
          "is lost: FAILURE grasp_missed).", "s", field="goal_lost_s"),
    Param("resume_path", "Crash recovery: the FSM's memory (state, counters, goals, history) and its last "
          "target estimate are kept in this file; an FSM (re)started with the file present resumes from "
          "it ('' : off; the mission script sets it).", default=""),
    Param("gripper_closed_m", "Pad opening when closed: an object must be wider (fits_gripper).", "m",
          default=0.03),
    Param("gripper_open_m", "Pad opening when open: an object must be narrower (fits_gripper).", "m",
          default=0.11),
    Param("reach_tolerance_m", "reachable: the base within this of arm_control's base goal.", "m", default=0.05),
    Param("reach_tolerance_rad", "reachable: ... and its heading within this.", "rad", default=0.0523599),
    Param("on_table_tolerance_m", "on(X, table): the object's centre at most this above the table top.", "m",
          default=0.2),
    # ---- node
    Param("step_period_s", "Sim seconds between steps of the state machine.", "s", default=0.05),
    Param("pose_source", "Lockstep: the node publishing /localization/pose (a replay names 'player').",
          default="particle_filter"),
    Param("target_source", "Lockstep: the node publishing /perception/target_pose and detections.",
          default="perception"),
    Param("nav_source", "Lockstep: the node publishing /navigate/status.", default="planner"),
    Param("arm_source", "Lockstep: the node publishing /arm/status and /arm/base_goal.", default="arm_control"),
    Param("pose_delay_s", "Lockstep: a pose stamped s is used from instant s + this, after its source's ack.",
          "s", default=0.1),
    Param("target_delay_s", "Lockstep: a target estimate stamped s is used from s + this.", "s", default=0.2),
    Param("status_delay_s", "Lockstep: planner and arm statuses and base goals stamped s are used from "
          "s + this.", "s", default=0.02),
    Param("state_period_s", "Sim seconds between repeats of /fsm/state (it is also sent on every change).",
          "s", default=1.0),
    Param("knowledge_period_s", "Sim seconds between /fsm/knowledge messages (0: none).", "s", default=1.0),
    Param("run_dir", "Directory for fsm_history.json and fsm_knowledge.json at the end ('' : none).",
          default=""),
    Param("lockstep", "Take part in the sim bridge's lockstep barrier as node 'fsm'.", default=True),
    Param("lockstep_join_settle_s", "Wall time the inputs must stay matched before joining the lockstep.",
          "s", default=0.5),
    Param("warn_throttle_s", "Wall seconds between repeats of the same warning.", "s", default=2.0),
], FsmConfig)

PARAMETER_TABLES = (PARAMS,)
