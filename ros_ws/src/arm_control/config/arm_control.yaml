# Defaults of arm_control (arm_control). Generated from arm_control/parameters.py: edit that, then run
# python -m navgrasp_common.param_yaml ros_ws/src. Descriptions and units:
# ros2 param describe /arm_control <name>, or the package README.
arm_control:
  ros__parameters:
    ik_lift_samples: 16
    ik_position_tolerance: 0.005
    ik_orientation_tolerance_deg: 2.0
    ik_joint_margin: 0.02
    ik_revolute_lever: 0.2
    ik_self_clearance: 0.01
    ik_table_clearance: 0.02
    ik_floor_clearance: 0.05
    ik_object_clearance: 0.005
    clearance_cap: 0.15
    clearance_iterations: 16
    visual_obstacle_links: [rgbd_camera_link, lidar_link]
    grasp_candidates: [side/above, side/behind, angled/above, top_down/above]
    target_radius: 0.04
    target_height: 0.12
    pregrasp_height: 0.1
    pregrasp_clearance: 0.02
    lift_height: 0.1
    min_lift_height: 0.05
    side_grasp_height: 0.0
    side_grasp_depth: 0.01
    min_grip_height: 0.02
    top_down_depth: 0.03
    angled_pitch_deg: 30.0
    path_step: 0.02
    transit_step: 0.05
    open_opening: 0.11
    close_opening: 0.03
    min_front_gap: 0.08
    max_front_gap: 0.4
    gap_step: 0.02
    footprint_front: 0.25
    footprint_back: 0.25
    footprint_half_width: 0.25
    base_position_tolerance: 0.05
    base_yaw_tolerance_deg: 3.0
    tolerance_samples: 3
    long_edges_only: true
    obstacle_clearance: 0.05
    approach_room: 0.9
    turn_room: 0.42
    replan_distance: 0.025
    velocity_scale: 0.8
    ramp_time: 0.4
    sample_period: 0.1
    min_duration: 0.2
    joint_tolerance: [0.01, 0.03, 0.03, 0.03, 0.03, 0.05]
    motion_slack: 3.0
    planning_timeout: 2.0
    closing_timeout: 3.0
    release_timeout: 3.0
    settle_time: 0.3
    hold_time: 3.0
    verify_timeout: 2.0
    opening_tolerance: 0.01
    open_tolerance: 0.01
    missed_opening: 0.04
    effort_limit: 0.99
    effort_joints: [lift_joint, arm_base_joint, shoulder_joint, elbow_joint, wrist_pitch_joint, wrist_roll_joint, left_finger_joint, right_finger_joint]
    refine_threshold: 0.01
    refine_wait: 1.0
    max_refinements: 2
    touch_aborts_approach: true
    carry_pose: [0.45, 0.0, -1.5, 2.5, 0.0, 0.0]
    control_rate_hz: 50.0
    status_period_s: 1.0
    target_max_age_s: 2.0
    publish_base_goal: true
    base_frame: base_link
    map_frame: map
    effort_key_suffix: .peak_ratio
    trajectory_topic: /arm_controller/joint_trajectory
    gripper_topic: /gripper_controller/command
    status_topic: /arm/status
    base_goal_topic: /arm/base_goal
    goal_topic: /arm/goal
    command_topic: /arm/command
    target_topic: /perception/target_pose
    pose_topic: /localization/pose
    placement_delay_s: 2.0
    placement_worker: true
    placement_timeout_s: 60.0
    lockstep: true
    pose_sources: [particle_filter]
    pose_delay_s: 0.1
    target_sources: [perception]
    target_delay_s: 0.2
    goal_sources: []
    goal_delay_s: 0.02
    joint_states_period_s: 0.02
    sample_wait_s: 1.0
    lockstep_join_settle_s: 0.5
    reliable_inputs: true
    warn_throttle_s: 2.0
