"""The arm_control node's parameters, defined once (see navgrasp_common.core.params).

Core parameters set fields of :class:`~arm_control.core.config.ArmConfig` (whose defaults
are these parameters' defaults); the rest belong to the node (topics, lockstep, rates).
"""
from __future__ import annotations

import dataclasses
import math

from navgrasp_common.core.params import Param, ParamTable

from .core.config import ArmConfig

NODE_NAME = "arm_control"


def _deg(path: str):
    """get/set of an angle field (rad in the config) exposed in degrees."""
    head, name = path.split(".")

    def get(cfg: ArmConfig):
        return round(math.degrees(getattr(getattr(cfg, head), name)), 9)

    def set_(cfg: ArmConfig, value) -> ArmConfig:
        sub = dataclasses.replace(getattr(cfg, head), **{name: math.radians(float(value))})
        return dataclasses.replace(cfg, **{head: sub})

    return get, set_


_ori_get, _ori_set = _deg("ik.orientation_tolerance")
_pitch_get, _pitch_set = _deg("grasp.angled_pitch")
_yawtol_get, _yawtol_set = _deg("placement.yaw_tolerance")

PARAMS = ParamTable(NODE_NAME, [
    # --- IK and validation
    Param("ik_lift_samples", "Lift values tried per IK solve (the lift is the redundant joint).",
          field="ik.lift_samples"),
    Param("ik_position_tolerance", "TCP position error a validated solution may have (FK of the result).",
          "m", field="ik.position_tolerance"),
    Param("ik_orientation_tolerance_deg", "Gripper orientation error a validated solution may have.", "deg",
          get=_ori_get, set=_ori_set),
    Param("ik_joint_margin", "Least distance of every joint from its limits in a validated solution.",
          "rad or m", field="ik.joint_margin"),
    Param("ik_revolute_lever", "A revolute joint's limit margin counts as this many metres per radian "
          "when margins are compared.", "m/rad", field="ik.revolute_lever"),
    Param("ik_self_clearance", "Least gap between non-adjacent robot links (camera and LiDAR housings "
          "included).", "m", field="ik.self_clearance"),
    Param("ik_table_clearance", "Least gap between the arm and the table top and legs.", "m",
          field="ik.table_clearance"),
    Param("ik_floor_clearance", "Least gap between the arm and the floor.", "m", field="ik.floor_clearance"),
    Param("ik_object_clearance", "Least gap between the arm (open pads included) and the target where it "
          "is an obstacle (pre-grasp, approach, grasp).", "m", field="ik.object_clearance"),
    Param("clearance_cap", "Clearances are computed up to this distance (farther counts as this much).",
          "m", field="ik.clearance.cap"),
    Param("clearance_iterations", "Alternating projections per box pair in the distance computation "
          "(unresolved pairs go on, up to 128).", field="ik.clearance.iterations"),
    Param("visual_obstacle_links", "Links the URDF gives only visual geometry that the self-collision "
          "check includes (the camera and LiDAR housings).", field="ik.clearance.visual_obstacle_links"),
    # --- grasp
    Param("grasp_candidates", "Grasps tried, kind/pre-grasp mode (kinds side, angled, top_down; modes "
          "above, behind); the valid one with the most margin is used.", field="grasp.candidates"),
    Param("target_radius", "Radius of the cylinder to grasp.", "m", field="grasp.target_radius"),
    Param("target_height", "Height of the cylinder to grasp.", "m", field="grasp.target_height"),
    Param("pregrasp_height", "Pre-grasp TCP this far above the grasp point (mode above).", "m",
          field="grasp.pregrasp_height"),
    Param("pregrasp_clearance", "Finger tips this far beyond the cylinder at a backed-off pre-grasp "
          "(mode behind).", "m", field="grasp.pregrasp_clearance"),
    Param("lift_height", "TCP rise after closing.", "m", field="grasp.lift_height"),
    Param("min_lift_height", "Least accepted lift_height.", "m", field="grasp.min_lift_height"),
    Param("side_grasp_height", "Side/angled grasps: TCP this far above the cylinder's centre.", "m",
          field="grasp.side_grasp_height"),
    Param("side_grasp_depth", "Side/angled grasps: the cylinder's axis this far beyond the TCP along the "
          "approach (room between palm and cylinder).", "m", field="grasp.side_grasp_depth"),
    Param("min_grip_height", "Side grasps: TCP at least this far from either end of the cylinder.", "m",
          field="grasp.min_grip_height"),
    Param("top_down_depth", "Top-down grasp: TCP this far below the cylinder's top.", "m",
          field="grasp.top_down_depth"),
    Param("angled_pitch_deg", "Approach tilt of the angled grasp (down).", "deg", get=_pitch_get, set=_pitch_set),
    Param("path_step", "Spacing of the checked poses along approach and lift paths.", "m",
          field="grasp.path_step"),
    Param("transit_step", "Largest joint step between checked poses of a transit to the pre-grasp.",
          "rad or m", field="grasp.transit_step"),
    Param("open_opening", "Pad opening commanded to open (pre-grasp, descent, release).", "m",
          field="grasp.open_opening"),
    Param("close_opening", "Pad opening commanded to close (the pads stop on the cylinder).", "m",
          field="grasp.close_opening"),
    # --- base placement
    Param("min_front_gap", "Least gap between the base's front and the table edge.", "m",
          field="placement.min_front_gap"),
    Param("max_front_gap", "Farthest front gap considered.", "m", field="placement.max_front_gap"),
    Param("gap_step", "Front gaps considered are this far apart.", "m", field="placement.gap_step"),
    Param("footprint_front", "base_link to the front of the base (wheels included).", "m",
          field="placement.footprint_front"),
    Param("footprint_back", "base_link to the back of the base.", "m", field="placement.footprint_back"),
    Param("footprint_half_width", "Half the base's width (wheels included).", "m",
          field="placement.footprint_half_width"),
    Param("base_position_tolerance", "Base position error (forward and sideways) the grasp must survive.",
          "m", field="placement.position_tolerance"),
    Param("base_yaw_tolerance_deg", "Base heading error the grasp must survive.", "deg",
          get=_yawtol_get, set=_yawtol_set),
    Param("tolerance_samples", "Samples per axis of the base tolerance box (3: corners, edge midpoints, "
          "faces, centre).", field="placement.tolerance_samples"),
    Param("long_edges_only", "Stand only at the table's long edges (where the world generator guarantees "
          "a route).", field="placement.long_edges_only"),
    Param("obstacle_clearance", "Nominal base footprint at least this far from mapped cubes and walls.",
          "m", field="placement.obstacle_clearance"),
    Param("approach_room", "An edge whose base pose has less than this to the wall behind it is tried "
          "after the others (the base drives in straight, and turns before that).", "m",
          field="placement.approach_room"),
    Param("turn_room", "A base pose without approach_room behind it keeps this to every wall: the base "
          "arrives along the edge and turns in place there.", "m", field="placement.turn_room"),
    Param("replan_distance", "A target estimate this far from the one the base goal was computed for "
          "calls for a new base goal.", "m", field="placement.replan_distance"),
    # --- trajectories
    Param("velocity_scale", "Fraction of each joint's velocity limit the trajectories use.",
          field="trajectory.velocity_scale"),
    Param("ramp_time", "Time from rest to cruise speed (and back) of a trajectory.", "s",
          field="trajectory.ramp_time"),
    Param("sample_period", "Time between trajectory points.", "s", field="trajectory.sample_period"),
    Param("min_duration", "Shortest trajectory (a hold).", "s", field="trajectory.min_duration"),
    # --- phases
    Param("joint_tolerance", "A phase's motion has ended when every joint is this close to its target "
          "(lift, arm_base, shoulder, elbow, wrist_pitch, wrist_roll).", "m, rad",
          field="phases.joint_tolerance"),
    Param("motion_slack", "A motion fails when not done this long after its trajectory's duration.", "s",
          field="phases.motion_slack"),
    Param("planning_timeout", "The planner's answer is awaited this long.", "s",
          field="phases.planning_timeout"),
    Param("closing_timeout", "Closing fails after this long without a held or missed verdict.", "s",
          field="phases.closing_timeout"),
    Param("release_timeout", "Releasing fails when the pads are not open after this long.", "s",
          field="phases.release_timeout"),
    Param("settle_time", "A finger condition (held, missed, slipped) must last this long to count.", "s",
          field="phases.settle_time"),
    Param("hold_time", "Time held at the lift pose before the grasp is verified.", "s",
          field="phases.hold_time"),
    Param("verify_timeout", "After hold_time, how long to wait for /diagnostics covering the hold.", "s",
          field="phases.verify_timeout"),
    Param("opening_tolerance", "Holding: the pads within this of the cylinder's width.", "m",
          field="phases.opening_tolerance"),
    Param("open_tolerance", "Open: the pads within this of open_opening.", "m", field="phases.open_tolerance"),
    Param("missed_opening", "Pads closed below this with no touch: a missed grasp.", "m",
          field="phases.missed_opening"),
    Param("effort_limit", "An effort ratio (|effort| / limit, /diagnostics) at or above this is a joint "
          "at its limit: the grasp fails.", field="phases.effort_limit"),
    Param("effort_joints", "Joints whose effort ratio is watched.", field="phases.effort_joints"),
    Param("refine_threshold", "At the pre-grasp, a newer target estimate this far from the plan's "
          "target replaces the plan.", "m", field="phases.refine_threshold"),
    Param("refine_wait", "At the pre-grasp, wait up to this long for an estimate newer than the "
          "arrival.", "s", field="phases.refine_wait"),
    Param("max_refinements", "Re-plans from a closer view per grasp, at most.", field="phases.max_refinements"),
    Param("touch_aborts_approach", "Touch before the grasp pose means the pads hit something: retreat.",
          field="phases.touch_aborts_approach"),
    Param("carry_pose", "Stow pose [lift, arm_base, shoulder, elbow, wrist_pitch, wrist_roll]: above "
          "the cubes and the LiDAR plane.", "m, rad", field="phases.carry_pose"),
    # --- node
    Param("control_rate_hz", "Phase machine steps per sim second.", "Hz", default=50.0),
    Param("status_period_s", "/arm/status is republished at least this often (and on every change).",
          "s", default=1.0),
    Param("target_max_age_s", "A target estimate older than this (sim time) is not used.", "s", default=2.0),
    Param("publish_base_goal", "Publish /arm/base_goal for each target estimate that needs a new one.",
          default=True),
    Param("base_frame", "The robot's base frame: /localization/pose gives map -> this frame.",
          default="base_link"),
    Param("map_frame", "The fixed frame of targets and base goals.", default="map"),
    Param("effort_key_suffix", "/diagnostics key suffix of a joint's effort ratio (key = joint + suffix).",
          default=".peak_ratio"),
    Param("trajectory_topic", "Joint trajectories out (lift + 5 arm joints).",
          default="/arm_controller/joint_trajectory"),
    Param("gripper_topic", "Pad opening commands out (std_msgs/Float64, m).", default="/gripper_controller/command"),
    Param("status_topic", "Status out (std_msgs/String, JSON).", default="/arm/status"),
    Param("base_goal_topic", "Base goals out (geometry_msgs/PoseStamped, map).", default="/arm/base_goal"),
    Param("goal_topic", "Grasp goals in (geometry_msgs/PoseStamped: the cylinder's centre, map or base_link).",
          default="/arm/goal"),
    Param("command_topic", "Command words in (std_msgs/String JSON {\"command\": grasp|stow|release|abort, "
          "\"stamp\": ns}; cancel = abort; see the package README).", default="/arm/command"),
    Param("target_topic", "Perceived target in (geometry_msgs/PoseStamped, map).", default="/perception/target_pose"),
    Param("pose_topic", "Base pose in (geometry_msgs/PoseWithCovarianceStamped, map).",
          default="/localization/pose"),
    Param("placement_delay_s", "A base goal asked for at instant t (a target estimate that needs one) is "
          "published at t + this (sim time): the placement runs meanwhile, off the control loop; in lockstep "
          "the node waits there for it if it is late, so what is published never depends on the CPU.", "s",
          default=2.0),
    Param("placement_worker", "Run base placements in a worker process (false: in the instant of the "
          "request, blocking the control loop for 0.6-2.4 s; the same goals at the same instants).",
          default=True),
    Param("placement_timeout_s", "Wall seconds to wait for a late placement before giving it up (logged).",
          "s", default=60.0),
    Param("lockstep", "Take part in the sim bridge's lockstep barrier as node 'arm_control'.", default=True),
    Param("pose_sources", "Lockstep: participants publishing /localization/pose, 'name' or 'name:delay_s' "
          "(delay default pose_delay_s): a pose stamped s is used from instant s + delay on, after that "
          "node's ack.", default=["particle_filter"]),
    Param("pose_delay_s", "Lockstep: default input delay of pose_sources.", "s", default=0.1),
    Param("target_sources", "Lockstep: participants publishing /perception/target_pose ('name' or "
          "'name:delay_s', delay default target_delay_s).", default=["perception"]),
    Param("target_delay_s", "Lockstep: default input delay of target_sources (perception waits for the "
          "filter's pose of each frame: a longer delay lets the graph run in parallel).", "s", default=0.2),
    Param("goal_sources", "Lockstep participants that publish /arm/goal and /arm/command ('name' or "
          "'name:delay_s', delay default goal_delay_s): a request stamped s is taken at instant s + delay, "
          "after that node's ack (deterministic). Empty: at the first instant after it arrived (stamped "
          "requests not before their stamp).", default=[]),
    Param("goal_delay_s", "Lockstep: default input delay of goal_sources.", "s", default=0.02),
    Param("joint_states_period_s", "Lockstep: the bridge's /joint_states and /gripper/touch period; a "
          "control step waits for the samples of its instant.", "s", default=0.02),
    Param("sample_wait_s", "Lockstep: wall seconds a control step waits for its /joint_states and "
          "/gripper/touch samples before going on without them (logged).", "s", default=1.0),
    Param("lockstep_join_settle_s", "Wall time the inputs must stay matched before joining the lockstep.",
          "s", default=0.5),
    Param("reliable_inputs", "Subscribe to sensors with reliable QoS (lockstep determinism); false: "
          "sensor-data QoS.", default=True),
    Param("warn_throttle_s", "Wall seconds between repeats of the same warning.", "s", default=2.0),
], ArmConfig)

PARAMETER_TABLES = (PARAMS,)
