# Defaults of particle_filter (localization). Generated from localization/parameters.py: edit that, then run
# python -m navgrasp_common.param_yaml ros_ws/src. Descriptions and units:
# ros2 param describe /particle_filter <name>, or the package README.
particle_filter:
  ros__parameters:
    n_particles: 500
    seed: 0
    initial_pose: [0.0, 0.0, 0.0]
    initial_std: [0.1, 0.1, 0.05]
    resample_ess_ratio: 0.5
    regularization: 0.2
    min_update_ess_ratio: 0.1
    use_gyro: true
    gyro_timeout_s: 0.1
    max_input_gap_s: 1.0
    late_tolerance_s: 0.5
    max_stamp_offset_s: 5.0
    wheel_joints: [FL, FR, BL, BR]
    wheel_radius: 0.1
    wheel_track: 0.45
    lidar_offset: [0.0, 0.0]
    icr_offset: 0.117
    scan_height: 0.3
    map_wait_s: 2.0
    motion_trans_per_m: 0.1
    motion_trans_per_rad: 0.02
    motion_lateral_per_m: 0.02
    motion_lateral_per_rad: 0.1
    motion_rot_per_rad: 0.05
    motion_rot_per_m: 0.02
    motion_trans_floor: 0.002
    motion_lateral_floor: 0.002
    motion_rot_floor: 0.002
    motion_slip_per_m: 1.0
    sigma_hit: 0.025
    z_hit: 0.8
    z_short: 0.1
    z_max: 0.05
    z_rand: 0.05
    lambda_short: 1.0
    p_moved: 0.5
    beam_exponent: 1.0
    free_space: true
    footprint_front: 0.25
    footprint_back: 0.25
    footprint_half_width: 0.275
    footprint_margin: 0.02
    movable_overlap_weight: 1.0
    stall_detection: true
    stall_window_s: 0.25
    stall_min_travel: 0.03
    stall_threshold: 10.0
    stall_release: 0.0
    stall_slip_fraction: 0.5
    stall_max_spread: 0.1
    level_tilted_scans: true
    tilt_min: 0.02
    tilt_max: 0.26
    tilt_steady: 0.035
    tilt_window_s: 0.25
    tilt_gravity_tol: 0.3
    lockstep: true
    lockstep_join_settle_s: 0.2
    reliable_inputs: true
    particles_every_n_scans: 10
    particles_max: 250
    publish_transform: true
    warn_throttle_s: 2.0
    resume_path: ""
    resume_std: [0.05, 0.05, 0.03]
    resume_max_age_s: 30.0
