"""The sim bridge's parameters, defined once (see navgrasp_common.core.params).

Physics, sensor noise and actuation parameters set fields of :class:`~sim_bridge.core.sim.SimConfig`
(whose defaults are these parameters' defaults); the rest belong to the node.
"""
from navgrasp_common.core.params import Param, ParamTable

from .core.sim import SimConfig

PARAMS = ParamTable("sim_bridge", [
    Param("seed", "World seed: table pose, target spot, cubes and all sensor noise derive from it; "
          "a runtime set takes effect at the next /sim/reset.", default=0,
          runtime=True, check=lambda s: "" if s >= 0 else "must be >= 0"),
    Param("mode", "'lockstep' (step when the participants allow, see the package README) or 'realtime'.",
          default="lockstep"),
    Param("lockstep_participants", "Node names that must ack on /lockstep/ack (done up to an instant): "
          "each command the simulation (actors) unless also listed in lockstep_followers.", default=[]),
    Param("lockstep_followers", "Participants that command nothing (their outputs are read by other "
          "nodes, which wait for their acks): the bridge may run lockstep_follower_lead_s ahead of them.",
          default=[]),
    Param("lockstep_follower_lead_s", "How far (sim time) the bridge may run ahead of a follower; "
          "bounded by the publishers' history (0.5 s at 100 Hz).", "s", default=0.3),
    Param("actuation_latency_steps", "A command stamped with instant t is applied from control instant "
          "t + this many control periods on; the bridge runs at most that far ahead of an actor. "
          "0: the old barrier (every participant acks each instant before the next step).", default=2),
    Param("lockstep_timeout_s", "Wall seconds to wait for the ack of a participant that is in the graph "
          "before failing loudly (not counted while one has left it: see lockstep_respawn_window_s).",
          "s", default=10.0),
    Param("lockstep_respawn_window_s", "Wall seconds the bridge pauses for a participant that left the "
          "graph (no /lockstep/ack publisher any more: crashed, killed) to come back (a restart) before "
          "failing loudly; 0: fail at once.", "s", default=60.0,
          check=lambda s: "" if s >= 0 else "must be >= 0"),
    Param("lockstep_settle_s", "Before the first instant, wall seconds the graph's topics and endpoint "
          "counts must stay unchanged (every output matched by its consumers); across hosts 3 s, the "
          "time a remote node may take to learn of this host's subscriptions.", "s", default=0.3),
    Param("duration_s", "Sim seconds to run, then exit cleanly; 0 runs until shutdown.", "s", default=0.0),
    Param("exit_flush_timeout_s", "At the end of duration_s, wait up to this long (wall s) for every "
          "reliable reader to acknowledge every sample, so none is lost at exit.", "s", default=2.0),
    Param("realtime_factor", "In realtime mode, sim seconds per wall second.", default=1.0),
    Param("control_rate_hz", "Control instants per sim second; sensor rates must divide it.", "Hz",
          default=100),
    Param("free_run_poll_hz", "Lockstep without participants: how often (sim Hz) incoming commands "
          "are taken; each executor poll costs about 0.3 ms of wall time.", "Hz", default=20.0),
    Param("camera_rate_hz", "Color + depth image rate.", "Hz", default=10.0),
    Param("camera_render_unsubscribed", "Render camera frames also while nobody subscribes to the images "
          "(benchmarks: the bridge's full load without readers).", default=False),
    Param("scan_rate_hz", "LaserScan rate.", "Hz", default=20.0),
    Param("imu_rate_hz", "Imu rate.", "Hz", default=100.0),
    Param("joint_states_rate_hz", "JointState rate.", "Hz", default=50.0),
    Param("touch_rate_hz", "/gripper/touch rate.", "Hz", default=50.0),
    Param("ground_truth_rate_hz", "/ground_truth/odom rate, evaluation only.", "Hz", default=50.0),
    Param("target_pose_rate_hz", "/ground_truth/target_pose rate, evaluation only.", "Hz", default=2.0),
    Param("scene_markers_rate_hz", "/viz/scene (room, table, cubes, target, robot as true poses) "
          "rate, for viewers and recordings only.", "Hz", default=2.0),
    Param("diagnostics_rate_hz", "/diagnostics (joint effort vs limit) rate.", "Hz", default=1.0),
    Param("cmd_vel_timeout_s", "Base stops when no /cmd_vel arrived for this many sim seconds.", "s",
          default=0.5),
    Param("grip_force", "Maximum squeezing force per finger, capped at the finger effort limit.", "N",
          field="grip_force"),
    Param("wheel_lateral_friction_scale", "Wheel friction along the axle relative to rolling (tyre "
          "scrub).", field="wheel_lateral_friction_scale"),
    Param("wheel_separation_multiplier", "Effective track / geometric track for cmd_vel -> wheel rates.",
          field="wheel_separation_multiplier"),
    Param("camera_near", "Depth buffer near plane.", "m", field="camera.near"),
    Param("camera_far", "Depth buffer far plane; beyond it depth is +inf.", "m", field="camera.far"),
    Param("depth_buffer_noise", "Gaussian std dev added to the normalised depth buffer.",
          field="camera.depth_buffer_noise"),
    Param("lidar_noise", "Gaussian std dev of LiDAR ranges.", "m", field="lidar.noise"),
    Param("gyro_noise", "Gaussian std dev of the gyro.", "rad/s", field="noise.gyro"),
    Param("accel_noise", "Gaussian std dev of the accelerometer.", "m/s^2", field="noise.accel"),
    Param("joint_position_noise", "Gaussian std dev of joint positions.", "rad or m",
          field="noise.joint_position"),
    Param("joint_velocity_noise", "Gaussian std dev of joint velocities.", "rad/s or m/s",
          field="noise.joint_velocity"),
    Param("spawn_x", "Robot spawn x in map; tests may move it, missions keep 0.", "m", default=0.0),
    Param("spawn_y", "Robot spawn y in map.", "m", default=0.0),
    Param("spawn_yaw", "Robot spawn heading in map.", "rad", default=0.0),
    Param("initial_arm", "Start positions of lift_joint and the five arm joints (stowed).", "m, rad",
          default=[0.10, 0.0, -1.5, 2.5, 0.0, 0.0]),
    Param("initial_map_path", "Where the semantic map of each world is written (initial_map.json).",
          default="initial_map.json"),
    Param("error_throttle_s", "Minimum wall seconds between repeats of the same input error.", "s",
          default=1.0),
    Param("world_edits", "Test-only world changes, one JSON object ('' : none): cubes moved in map "
          "and physics, unmapped_cubes moved in physics only (the map lies), target_moves "
          "[[t_s, dx, dy]] (see sim_bridge/core/world_edits.py).", default=""),
    Param("gui", "Open PyBullet's own window (pybullet.GUI) to watch the run; read at start. The "
          "simulation stays in its DIRECT client (same physics, sensors and lockstep results): the "
          "window is a copy of the world in a child process, moved to the simulation's poses. Needs an "
          "X display ($DISPLAY): without one the bridge stops at start (FATAL, exit status 2).",
          default=False),
    Param("gui_rate_hz", "With gui: how often (wall Hz) the window's bodies are moved to the simulation's "
          "poses; a window still busy with the last ones skips a turn.", "Hz", default=25.0),
    Param("gui_start_timeout_s", "With gui: wall seconds to wait for the window to show the world "
          "before the first instant (then a warning, and the run goes on without waiting).", "s",
          default=60.0),
    Param("stats_path", "At exit, write the run's lockstep and timing figures (JSON) to this file "
          "('' : none).", default=""),
], SimConfig)

PARAMETER_TABLES = (PARAMS,)
