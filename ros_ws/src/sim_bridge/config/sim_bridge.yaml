# Defaults of sim_bridge (sim_bridge). Generated from sim_bridge/parameters.py: edit that, then run
# python -m navgrasp_common.param_yaml ros_ws/src. Descriptions and units:
# ros2 param describe /sim_bridge <name>, or the package README.
sim_bridge:
  ros__parameters:
    seed: 0
    mode: lockstep
    lockstep_participants: []
    lockstep_followers: []
    lockstep_follower_lead_s: 0.3
    actuation_latency_steps: 2
    lockstep_timeout_s: 10.0
    lockstep_respawn_window_s: 60.0
    lockstep_settle_s: 0.3
    duration_s: 0.0
    exit_flush_timeout_s: 2.0
    realtime_factor: 1.0
    control_rate_hz: 100
    free_run_poll_hz: 20.0
    camera_rate_hz: 10.0
    camera_render_unsubscribed: false
    scan_rate_hz: 20.0
    imu_rate_hz: 100.0
    joint_states_rate_hz: 50.0
    touch_rate_hz: 50.0
    ground_truth_rate_hz: 50.0
    target_pose_rate_hz: 2.0
    scene_markers_rate_hz: 2.0
    diagnostics_rate_hz: 1.0
    cmd_vel_timeout_s: 0.5
    grip_force: 20.0
    wheel_lateral_friction_scale: 0.1
    wheel_separation_multiplier: 1.0
    camera_near: 0.25
    camera_far: 6.0
    depth_buffer_noise: 0.005
    lidar_noise: 0.02
    gyro_noise: 0.01
    accel_noise: 0.05
    joint_position_noise: 0.002
    joint_velocity_noise: 0.005
    spawn_x: 0.0
    spawn_y: 0.0
    spawn_yaw: 0.0
    initial_arm: [0.1, 0.0, -1.5, 2.5, 0.0, 0.0]
    initial_map_path: initial_map.json
    error_throttle_s: 1.0
    world_edits: ""
    gui: false
    gui_rate_hz: 25.0
    gui_start_timeout_s: 60.0
    stats_path: ""
