"""The mission state machine's settings (defaults are the node's parameter defaults)."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class FsmConfig:
    mission_budget_s: float = 150.0  # s of sim time for the whole mission, then a final FAILURE
    idle_timeout_s: float = 20.0  # s in IDLE without a pose estimate and the map
    search_timeout_s: float = 90.0  # s in SEARCH
    navigate_timeout_s: float = 75.0  # s in NAVIGATE
    approach_timeout_s: float = 40.0  # s in APPROACH
    grasp_timeout_s: float = 40.0  # s in GRASP
    lift_timeout_s: float = 20.0  # s in LIFT
    place_timeout_s: float = 40.0  # s in PLACE
    search_distance_m: float = 1.6  # m, viewpoints around the table: this far from its centre
    search_dwell_s: float = 2.0  # s, at a reached viewpoint, looking before the next one
    room_margin_m: float = 0.6  # m, a viewpoint stays this far inside the walls
    head_start_m: float = 1.0  # m: until arm_control places the base, NAVIGATE heads this far out
    # from the table edge nearest the target (0: it waits)
    goal_resend_m: float = 0.05  # m, a moved base goal is sent again beyond this
    goal_resend_rad: float = math.radians(3.0)  # rad, or beyond this heading change
    approach_max_adjust: int = 2  # base goals sent again in APPROACH after the first
    approach_look_s: float = 3.0  # s at the base goal waiting for can_grasp, then unreachable
    recovery_pause_s: float = 1.5  # s in FAILURE before the recovery transition
    max_failures_without_progress: int = 5  # then a structured reset (back to SEARCH, counters cleared)
    goal_lost_s: float = 1.5  # s: an 'idle' status about no goal of ours, stamped this long after
    # our goal, means the node lost it (it was restarted): the goal is sent again
