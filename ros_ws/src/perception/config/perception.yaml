# Defaults of perception (perception). Generated from perception/parameters.py: edit that, then run
# python -m navgrasp_common.param_yaml ros_ws/src. Descriptions and units:
# ros2 param describe /perception <name>, or the package README.
perception:
  ros__parameters:
    base_frame: base_link
    use_robot_description: true
    camera_mount_xyz: [0.07, 0.0, 1.0]
    camera_mount_rpy: [-1.7707963267948965, 0.0, -1.5707963267948966]
    min_depth_m: 0.25
    max_depth_m: 5.0
    table_max_points: 1500
    table_height_range_m: [0.3, 1.5]
    plane_iterations: 500
    plane_inlier_threshold_m: 0.02
    plane_max_tilt_deg: 5.0
    seed: 0
    target_radius_m: 0.04
    target_height_m: 0.12
    target_max_width_m: 0.14
    target_max_tall_m: 0.2
    target_min_on_table_ratio: 0.6
    cube_size_m: 0.4
    cube_min_pixels: 40
    cube_max_range_m: 3.0
    cube_min_silhouette_iou: 0.7
    min_target_confidence: 0.2
    target_process_noise_m: 0.002
    cube_process_noise_m: 0.005
    gate_chi2: 0.0
    reinit_after: 3
    max_pose_gap_s: 0.25
    max_pending_frames: 5
    late_tolerance_s: 0.5
    max_stamp_offset_s: 5.0
    lockstep: true
    lockstep_join_settle_s: 0.2
    reliable_inputs: true
    marker_lifetime_s: 0.0
    warn_throttle_s: 2.0
    hsv_red: [170, 6, 200, 255, 50, 255]
    hsv_blue: [105, 125, 200, 255, 50, 255]
    hsv_pink: [150, 170, 100, 210, 50, 255]
    hsv_orange: [14, 20, 245, 255, 50, 255]
    hsv_yellow: [22, 34, 200, 255, 50, 255]
    hsv_black: [0, 179, 0, 255, 0, 20]
    hsv_brown: [10, 15, 130, 210, 40, 200]
