"""The planner node's parameters, defined once (see navgrasp_common.core.params).

Core parameters set fields of :class:`~planner.core.config.PlannerConfig` (whose
defaults are these parameters' defaults); the rest belong to the node.
"""
from dataclasses import replace

from navgrasp_common.core.params import Param, ParamTable

from .core.config import PlannerConfig

NODE_NAME = "planner"


def _get_icr(cfg: PlannerConfig) -> float:
    return cfg.follower.icr_offset


def _set_icr(cfg: PlannerConfig, value) -> PlannerConfig:
    """The turning point is one robot property: the follower steers it, the approach keeps
    room to turn about it."""
    value = float(value)
    approach = replace(cfg.search.approach, icr_offset=value)
    return replace(cfg, follower=replace(cfg.follower, icr_offset=value),
                   search=replace(cfg.search, approach=approach))


PARAMS = ParamTable(NODE_NAME, [
    # ---- costmap
    Param("costmap_resolution", "Costmap cell size.", "m", field="costmap.resolution"),
    Param("lethal_margin", "Added to the footprint's inscribed radius: the base centre stays at least "
          "this much farther from every obstacle.", "m", field="costmap.lethal_margin"),
    Param("inflation_radius", "Distance from an obstacle beyond which the cost is 0.", "m",
          field="costmap.inflation_radius"),
    Param("cost_decay", "Exponential fall-off of the inflated cost beyond the lethal radius.", "1/m",
          field="costmap.cost_decay"),
    Param("footprint_front", "base_link to the footprint's front face (wheels included).", "m",
          field="costmap.footprint.front"),
    Param("footprint_rear", "base_link to the footprint's rear face.", "m", field="costmap.footprint.rear"),
    Param("footprint_half_width", "base_link to the footprint's side faces (wheel outer faces).", "m",
          field="costmap.footprint.half_width"),
    Param("footprint_wheel_x", "|x| of the wheel axles in base_link (the wheels' collision spheres, checked "
          "as discs in the floor plane wherever the base turns on the spot).", "m", field="costmap.footprint.wheel_x"),
    Param("footprint_wheel_y", "|y| of the wheel centres in base_link.", "m", field="costmap.footprint.wheel_y"),
    Param("footprint_wheel_radius", "Radius of the wheels' collision spheres (0: the rectangle only).", "m",
          field="costmap.footprint.wheel_radius"),
    Param("table_front_extent", "Forward extent checked against the table (the arm at the table top's "
          "height); the base's front by default.", "m", field="costmap.footprint.table_front"),
    Param("live_mark_hits", "Scans whose beam ends in an unmapped cell before it counts as occupied.",
          field="costmap.live.mark_hits"),
    Param("live_max_hits", "Ceiling of a cell's hit evidence (beams passing through remove one each).",
          field="costmap.live.max_hits"),
    Param("live_clear_passes", "Beams passing through a mapped cube's cell before it is cleared (moved).",
          field="costmap.live.clear_passes"),
    Param("live_explain_distance", "A beam end this close to a mapped obstacle is that obstacle.", "m",
          field="costmap.live.explain_distance"),
    Param("live_clear_stop", "Clearing stops this far short of a beam's end point.", "m",
          field="costmap.live.clear_stop"),
    Param("lidar_range_min", "Shorter LiDAR readings are the robot itself and are ignored.", "m",
          field="costmap.live.range_min"),
    Param("lidar_offset", "LiDAR position [x, y] in base_link.", "m", field="costmap.live.sensor_offset"),
    # ---- global planner
    Param("cost_weight", "Motion cost = length x (1 + cost_weight x cost).", field="search.cost_weight"),
    Param("shortcut_tolerance", "A straight shortcut may cost this fraction more than the grid steps it "
          "replaces.", field="search.shortcut_tolerance"),
    Param("smoothing_iterations", "Chaikin corner-cutting passes over the shortened path.",
          field="search.smoothing_iterations"),
    Param("smoothing_max_cut", "Farthest from a corner a cut may start.", "m", field="search.smoothing_max_cut"),
    Param("path_spacing", "Distance between consecutive path poses.", "m", field="search.path_spacing"),
    Param("start_escape_radius", "A start inside the lethal zone may leave it by a straight line this long.",
          "m", field="search.start_escape_radius"),
    Param("footprint_margin", "Clearance of the oriented footprint required at every path pose.", "m",
          field="search.footprint_margin"),
    Param("connectivity_check_after", "Search expansions before a coarse test proves a goal unreachable.",
          field="search.connectivity_check_after"),
    Param("align_distance", "Paths end with a straight leg at least this long along the goal heading, "
          "when it fits.", "m", field="search.approach.align_distance"),
    Param("approach_max_backoff", "Farthest staging point back from the goal along its heading.", "m",
          field="search.approach.max_backoff"),
    Param("approach_backoff_step", "Distance between staging point candidates.", "m",
          field="search.approach.backoff_step"),
    Param("approach_check_step", "Distance between footprint checks along the final leg.", "m",
          field="search.approach.check_step"),
    Param("turn_margin", "Clearance of the turning footprint at a staging point.", "m",
          field="search.approach.turn_margin"),
    Param("stop_turn_angle", "A sharper join onto the final leg is a stop and a turn on the spot.", "rad",
          field="search.approach.stop_turn_angle"),
    Param("in_line_min_run", "At such a stop the route ends where base_link is before the turn (the turning "
          "point drives straight into the place it turns about), on one straight run from the last vertex at least "
          "this far before that end (or from the start).",
          "m", field="search.approach.in_line_min_run"),
    Param("on_leg_lateral", "A start this close to the final leg's line (and aligned) drives it directly.",
          "m", field="search.approach.on_leg_lateral"),
    Param("at_goal_distance", "A start this close to the goal only turns on the spot to its heading.", "m",
          field="search.approach.at_goal_distance"),
    Param("on_leg_heading", "... and with at most this heading error.", "rad",
          field="search.approach.on_leg_heading"),
    Param("icr_offset", "Turning on the spot, the skid-steer base rotates about a point this far ahead "
          "of base_link (measured in the simulator: 0.11-0.13; localization uses 0.117). The follower "
          "steers that point; 0: an ideal differential drive.", "m", get=_get_icr, set=_set_icr),
    # ---- follower
    Param("control_period", "Command period: one /cmd_vel per period, at the first instant in it "
          "(also the step assumed for the first command after a (re)start).", "s",
          field="follower.control_period"),
    Param("max_speed", "Forward speed limit.", "m/s", field="follower.max_speed"),
    Param("min_speed", "Creeping speed at the end of a leg.", "m/s", field="follower.min_speed"),
    Param("final_speed", "Speed cap over the last final_distance before a stop.", "m/s",
          field="follower.final_speed"),
    Param("final_distance", "Distance before a stop under the final_speed cap.", "m",
          field="follower.final_distance"),
    Param("max_accel", "Speed change limit.", "m/s^2", field="follower.max_accel"),
    Param("stop_decel", "Stopping profile v <= sqrt(2 stop_decel d).", "m/s^2", field="follower.stop_decel"),
    Param("max_omega", "Turn rate limit.", "rad/s", field="follower.max_omega"),
    Param("max_alpha", "Turn rate change limit.", "rad/s^2", field="follower.max_alpha"),
    Param("max_lateral_accel", "Speed limit on curves: v <= sqrt(max_lateral_accel / curvature).", "m/s^2",
          field="follower.max_lateral_accel"),
    Param("lookahead_min", "Pure pursuit lookahead at rest.", "m", field="follower.lookahead_min"),
    Param("lookahead_gain", "Lookahead growth with speed.", "s", field="follower.lookahead_gain"),
    Param("lookahead_max", "Pure pursuit lookahead cap.", "m", field="follower.lookahead_max"),
    Param("nav_kp", "Heading PID on the error to the lookahead point: proportional gain.", "1/s",
          field="follower.nav_kp"),
    Param("nav_ki", "Heading PID: integral gain.", "1/s^2", field="follower.nav_ki"),
    Param("nav_kd", "Heading PID: derivative gain (derivative over sim time, low-pass).", "",
          field="follower.nav_kd"),
    Param("nav_integral_limit", "Heading PID anti-windup clamp of the integral.", "rad s",
          field="follower.integral_limit"),
    Param("nav_derivative_tau", "Heading PID derivative low-pass time constant.", "s",
          field="follower.derivative_tau"),
    Param("angle_kp", "Final in-place turn to a stop's heading: proportional gain.", "1/s",
          field="follower.angle_kp"),
    Param("turn_in_place_angle", "Heading error to the lookahead point above which the base turns on "
          "the spot.", "rad", field="follower.turn_in_place_angle"),
    Param("turn_resume_angle", "... until the error is below this.", "rad", field="follower.turn_resume_angle"),
    Param("homing_distance", "This close to a leg's end the turning point steers straight at it.", "m",
          field="follower.homing_distance"),
    Param("homing_turn_angle", "Homing, a larger bearing error is turned on the spot.", "rad",
          field="follower.homing_turn_angle"),
    Param("heading_freeze_distance", "Closer than this to a leg's end the heading is held.", "m",
          field="follower.heading_freeze_distance"),
    Param("obstacle_slowdown", "Speed scale lost at cost 1 under the base (1 - slowdown x cost).",
          field="follower.obstacle_slowdown"),
    Param("obstacle_min_speed", "The obstacle slowdown never goes below this speed.", "m/s",
          field="follower.obstacle_min_speed"),
    Param("stop_tolerance", "A leg ends when the turning point is this close to its end.", "m",
          field="follower.stop_tolerance"),
    Param("xy_goal_tolerance", "Goal reached within this distance (else retreat and retry).", "m",
          field="follower.xy_tolerance"),
    Param("yaw_goal_tolerance", "Goal reached within this heading error.", "rad", field="follower.yaw_tolerance"),
    Param("align_tolerance", "The final turn aims this close to the goal heading.", "rad",
          field="follower.align_tolerance"),
    Param("retreat_distance", "Backed up along the goal heading before retrying a missed goal.", "m",
          field="follower.retreat_distance"),
    Param("retreat_speed", "Retreat speed.", "m/s", field="follower.retreat_speed"),
    Param("retreat_margin", "Footprint clearance a retry's retreat needs behind the base (else no retry).", "m",
          field="follower.retreat_margin"),
    Param("max_retries", "Retreats before the goal is reported with the error left.",
          field="follower.max_retries"),
    # ---- progress and recovery
    Param("stuck_window_s", "Sim seconds commanded to move without progress: stuck.", "s",
          field="progress.window_s"),
    Param("stuck_min_progress", "Travel that counts as progress.", "m", field="progress.min_progress"),
    Param("stuck_moving_speed", "A command at least this fast counts as commanded to drive.", "m/s",
          field="progress.moving_speed"),
    Param("stuck_min_turn", "Rotation that counts as progress turning on the spot.", "rad",
          field="progress.min_turn"),
    Param("stuck_turning_rate", "An in-place command at least this fast counts as commanded to turn.",
          "rad/s", field="progress.turning_rate"),
    Param("backoff_distance", "Reversed away from what blocked the base.", "m",
          field="progress.backoff_distance"),
    Param("backoff_speed", "Back-off speed.", "m/s", field="progress.backoff_speed"),
    Param("blocked_mark_depth", "Depth of the strip marked blocked beyond the stuck footprint.", "m",
          field="progress.mark_depth"),
    Param("max_recoveries", "Recoveries before the goal fails as stuck.", field="progress.max_recoveries"),
    Param("turn_clear_margin", "Before a turn on the spot, the swept footprint (rectangle and wheel discs) "
          "must stay this clear of everything; else the base first drives straight to where it does.", "m",
          field="progress.turn_clear_margin"),
    Param("turn_clear_max_shift", "Farthest such a straight drive goes, forward or back.", "m",
          field="progress.turn_clear_max_shift"),
    Param("turn_clear_step", "Distance between the places such a drive may end at.", "m",
          field="progress.turn_clear_step"),
    Param("turn_clear_speed", "Speed of such a drive.", "m/s", field="progress.turn_clear_speed"),
    Param("turn_clear_max", "Such drives per goal; after them the base turns where it is.",
          field="progress.turn_clear_max"),
    # ---- node
    Param("replan_period_s", "Sim seconds between replans while a goal is active (also on a costmap "
          "change that blocks the path).", "s", default=1.0),
    Param("replan_min_gain", "A periodic replan replaces the path only when it costs this fraction "
          "less than the rest of the current path (a blocked path is always replaced).", "", default=0.05),
    Param("costmap_publish_period_s", "Sim seconds between /planner/costmap messages (0: only on a new "
          "map).", "s", default=2.0),
    Param("status_period_s", "Sim seconds between repeats of /navigate/status.", "s", default=1.0),
    Param("goal_timeout_s", "Sim seconds a goal may stay active before it fails with reason timeout "
          "(0: never).", "s", default=180.0),
    Param("pose_timeout_s", "Sim seconds without a pose estimate after which the base is stopped.", "s",
          default=0.5),
    Param("pose_delay_s", "Lockstep: the particle filter's poses are read this late (a pose stamped s "
          "is used from instant s + pose_delay_s on; the planner waits for the filter's acks).", "s",
          default=0.02),
    Param("pose_period_s", "Lockstep: the filter publishes a pose at every multiple of this (with each scan); "
          "an instant waits for the pose it uses.", "s", default=0.05),
    Param("pose_wait_s", "Lockstep: wall seconds an instant waits for its pose before going on without it "
          "(a warning).", "s", default=2.0),
    Param("pose_source", "Lockstep: the node whose acks say its /localization/pose is published (a "
          "replay names the bag player, 'player').", default="particle_filter"),
    Param("actuation_latency_s", "A /cmd_vel stamped t acts from t + this (the bridge's "
          "actuation_latency_steps x its control period): the pose is predicted to then.", "s", default=0.02),
    Param("goal_sources", "Lockstep participants that publish /navigate/goal, as 'name' or 'name:delay_s' "
          "(delay default pose_delay_s): a goal stamped s is taken at instant s + delay, after that node's "
          "ack (deterministic). Empty: a goal is taken at the first instant after it arrived (stamped "
          "goals not before their stamp).", default=[]),
    Param("predict_pose", "Carry the latest pose estimate forward with the commands sent since its "
          "stamp (the pose comes with each scan, at 20 Hz).", default=True),
    Param("use_live_layer", "Feed /scan into the costmap's live layer (marks unmapped obstacles, clears "
          "moved cubes).", default=True),
    Param("cmd_frame_id", "header.frame_id of /cmd_vel.", default="base_link"),
    Param("lockstep", "Take part in the sim bridge's lockstep barrier as node 'planner'.", default=True),
    Param("lockstep_join_settle_s", "Wall time the inputs must stay matched before joining the lockstep.",
          "s", default=0.5),
    Param("reliable_inputs", "Subscribe to sensors with reliable QoS (lockstep determinism needs every "
          "message); false: sensor-data QoS (best effort, REP 2003).", default=True),
    Param("warn_throttle_s", "Wall seconds between repeats of the same warning.", "s", default=2.0),
], PlannerConfig)

PARAMETER_TABLES = (PARAMS,)
