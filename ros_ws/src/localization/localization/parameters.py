"""The particle filter node's parameters, defined once (see navgrasp_common.core.params).

Filter parameters set fields of :class:`~localization.core.localizer.LocalizerConfig`
(whose defaults are these parameters' defaults); the rest belong to the node.
"""
from navgrasp_common.core.params import Param, ParamTable

from .core.localizer import LocalizerConfig

NODE_NAME = "particle_filter"

PARAMS = ParamTable(NODE_NAME, [
    Param("n_particles", "Number of particles.", field="n_particles"),
    Param("seed", "Seed of the filter's random generator (motion noise, resampling, initialisation).",
          field="seed"),
    Param("initial_pose", "Initial pose [x, y, yaw] in map: the known spawn pose.", "m, m, rad",
          field="initial_pose"),
    Param("initial_std", "Initial spread [x, y, yaw] (std devs) around initial_pose.", "m, m, rad",
          field="initial_std"),
    Param("resample_ess_ratio", "Resample when the effective sample size falls below this fraction of N.",
          field="resample_ess_ratio"),
    Param("regularization", "After resampling, jitter each particle by this factor times the cloud's "
          "spread (a regularised particle filter; 0: off).", field="regularization"),
    Param("min_update_ess_ratio", "Temper a scan's update (likelihood^beta, beta <= 1) so that the "
          "effective sample size stays >= this fraction of N (0: off).", field="min_update_ess_ratio"),
    Param("use_gyro", "Yaw rate from the IMU gyro (true) or from the wheel rates (false).", field="use_gyro"),
    Param("gyro_timeout_s", "A gyro reading older than this (sim time) falls back to the wheels' yaw rate.",
          "s", field="gyro_timeout_s"),
    Param("max_input_gap_s", "A gap between inputs longer than this is not integrated.", "s",
          field="max_input_gap_s"),
    Param("late_tolerance_s", "An input up to this much older than the last one handled is dropped "
          "as late; older still means time went back (bag loop): the filter resets, unless /clock is "
          "heard (then only /clock going back resets, and the input is dropped).", "s",
          field="late_tolerance_s"),
    Param("max_stamp_offset_s", "Inputs stamped further than this from the latest /clock are dropped "
          "with a warning (a stray stamp never resets the filter; /clock going back does). 0: no check.",
          "s", default=5.0),
    Param("wheel_joints", "Wheel joint names in the order front-left, front-right, back-left, back-right.",
          default=["FL", "FR", "BL", "BR"]),
    Param("wheel_radius", "Wheel radius, as in the URDF.", "m", default=0.1),
    Param("wheel_track", "Distance between left and right wheels, as in the URDF.", "m", field="wheel_track"),
    Param("lidar_offset", "LiDAR position [x, y] in base_link.", "m", field="sensor_offset"),
    Param("icr_offset", "Skid steer: the base turns about a point this far ahead of base_link, so "
          "odometry adds a sideways slip of -icr_offset * yaw rate.", "m", field="icr_offset"),
    Param("scan_height", "Height of the scan plane above the floor (and of the LiDAR above base_link): "
          "which mapped objects it sees.", "m", field="scan_height"),
    Param("map_wait_s", "Sim seconds the inputs wait for /semantic_map before dead reckoning starts.", "s",
          default=2.0),
    Param("motion_trans_per_m", "Std dev of travel per metre travelled.", "m/m", field="motion.trans_per_m"),
    Param("motion_trans_per_rad", "Std dev of travel per radian turned.", "m/rad", field="motion.trans_per_rad"),
    Param("motion_lateral_per_m", "Std dev of sideways slip per metre travelled.", "m/m",
          field="motion.lateral_per_m"),
    Param("motion_lateral_per_rad", "Std dev of sideways slip per radian turned.", "m/rad",
          field="motion.lateral_per_rad"),
    Param("motion_rot_per_rad", "Std dev of heading change per radian turned.", "rad/rad",
          field="motion.rot_per_rad"),
    Param("motion_rot_per_m", "Std dev of heading change per metre travelled.", "rad/m", field="motion.rot_per_m"),
    Param("motion_trans_floor", "Std dev of travel per second, also at rest.", "m/s", field="motion.trans_floor"),
    Param("motion_lateral_floor", "Std dev of sideways slip per second, also at rest.", "m/s",
          field="motion.lateral_floor"),
    Param("motion_rot_floor", "Std dev of heading change per second, also at rest.", "rad/s",
          field="motion.rot_floor"),
    Param("motion_slip_per_m", "Std dev of travel and of sideways motion per metre of wheel slip; slip: "
          "|wheel - gyro yaw rate| x wheel_track / 2, integrated.", "m/m", field="motion.slip_per_m"),
    Param("sigma_hit", "Std dev of a beam's range around the expected range.", "m", field="beams.sigma_hit"),
    Param("z_hit", "Mixture weight: beam hits the mapped surface.", field="beams.z_hit"),
    Param("z_short", "Mixture weight: beam stopped short by something unmapped (moved cube, target).",
          field="beams.z_short"),
    Param("z_max", "Mixture weight: no return (reads +inf) where a surface was expected.", field="beams.z_max"),
    Param("z_rand", "Mixture weight: uniform random reading.", field="beams.z_rand"),
    Param("lambda_short", "Rate of the exponential short-reading term.", "1/m", field="beams.lambda_short"),
    Param("p_moved", "Probability that a mapped cube has been pushed away: its beams may also read "
          "what lies behind it.", field="beams.p_moved"),
    Param("beam_exponent", "Exponent on the scan's summed log-likelihood, in (0, 1] (< 1 tempers "
          "correlated beams).", field="beams.beam_exponent"),
    Param("free_space", "Weigh particles by free space: those whose footprint reaches into a wall or a "
          "table leg die (cubes: movable_overlap_weight).", field="footprint.enabled"),
    Param("footprint_front", "The base's outline at the floor (chassis and wheels): how far it reaches "
          "ahead of base_link.", "m", field="footprint.front"),
    Param("footprint_back", "How far the base's outline reaches behind base_link.", "m",
          field="footprint.back"),
    Param("footprint_half_width", "Half the width of the base's outline (wheels included).", "m",
          field="footprint.half_width"),
    Param("footprint_margin", "A particle dies when its outline reaches deeper than this into a wall or "
          "a table leg (contact, map and outline tolerance).", "m", field="footprint.margin"),
    Param("movable_overlap_weight", "Weight factor, per scan, of a particle whose outline overlaps a "
          "mapped cube (cubes can be pushed: never killed); 1: no cost.", field="footprint.movable_weight"),
    Param("stall_detection", "Detect a base held by an obstacle while its wheels turn (scans scored "
          "held vs moved by the odometry) and then apply only the gyro's heading change.",
          field="stall.enabled"),
    Param("stall_window_s", "The stall test scores each scan held vs moved by the odometry since the "
          "estimate this long ago.", "s", field="stall.window_s"),
    Param("stall_min_travel", "Odometry travel over the window below which the base is not stalled (the "
          "wheels hardly turn) and nothing is tested.", "m", field="stall.min_travel"),
    Param("stall_threshold", "Log-likelihood ratio (held vs moved, static map) above which the base is "
          "stalled.", "nats", field="stall.threshold"),
    Param("stall_release", "Log-likelihood ratio below which a stalled base moves again (<= "
          "stall_threshold).", "nats", field="stall.release"),
    Param("stall_slip_fraction", "While stalled, this fraction of the odometry's travel counts as wheel "
          "slip (motion_slip_per_m noise), so a creeping base is still followed.", field="stall.slip_fraction"),
    Param("stall_max_spread", "No stall test while the cloud's position std exceeds this (the estimate is "
          "no reference).", "m", field="stall.max_spread"),
    Param("level_tilted_scans", "While the base is held (stalled), level the scan by the tilt the "
          "accelerometer measures (a base pushing a wall climbs it).", field="level_tilted_scans"),
    Param("tilt_min", "Tilts (pitch or roll) below this are not levelled.", "rad", field="tilt_min"),
    Param("tilt_max", "Tilted further the base is climbing an obstacle: its scans cut the floor and the "
          "furniture, not the map, and are ignored.", "rad", field="tilt_max"),
    Param("tilt_steady", "Tilted beyond tilt_max, a tilt that changes less than this over tilt_window_s "
          "means the base is wedged: its wheel travel is ignored too.", "rad", field="tilt_steady"),
    Param("tilt_window_s", "The tilt comes from the accelerometer averaged over this long (right after "
          "an impact the base bounces).", "s", field="tilt_window_s"),
    Param("tilt_gravity_tol", "A tilt is levelled only when that average's magnitude is this close to "
          "gravity (the base at rest).", "m/s^2", field="tilt_gravity_tol"),
    Param("lockstep", "Take part in the sim bridge's lockstep barrier as node 'particle_filter'.", default=True),
    Param("lockstep_join_settle_s", "Wall time the inputs must stay matched before joining the lockstep.",
          "s", default=0.2),
    Param("reliable_inputs", "Subscribe to sensors with reliable QoS (lockstep determinism needs every "
          "message); false: sensor-data QoS (best effort, REP 2003).", default=True),
    Param("particles_every_n_scans", "Publish /localization/particles every n-th scan (0: never).", default=10,
          runtime=True, check=lambda n: "" if n >= 0 else "must be >= 0"),
    Param("particles_max", "At most this many particles (evenly picked) in /localization/particles: "
          "each pose costs about 30 us to build and send.", default=250,
          runtime=True, check=lambda n: "" if n >= 1 else "must be >= 1"),
    Param("publish_transform", "Publish map -> base_link on /viz/transforms with each pose.", default=True,
          runtime=True),
    Param("warn_throttle_s", "Wall seconds between repeats of the same warning.", "s", default=2.0),
    Param("resume_path", "Crash recovery: each published pose (with its stamp and covariance) is kept in "
          "this file, and a node (re)started with the file present starts from that pose instead of "
          "initial_pose ('' : off; the mission script sets it).", default=""),
    Param("resume_std", "On a resume, the particles' spread is at least this (x, y, yaw): the base may "
          "have moved between the last pose published and the restart.", "m, m, rad",
          default=[0.05, 0.05, 0.03]),
    Param("resume_max_age_s", "A resume pose older than this (sim s) at the first /clock, or stamped after "
          "it, is stale (another run, a world reset): the filter starts from initial_pose.", "s",
          default=30.0),
], LocalizerConfig)

PARAMETER_TABLES = (PARAMS,)
