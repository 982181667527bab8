# Defaults of fsm (fsm). Generated from fsm/parameters.py: edit that, then run
# python -m navgrasp_common.param_yaml ros_ws/src. Descriptions and units:
# ros2 param describe /fsm <name>, or the package README.
fsm:
  ros__parameters:
    mission_budget_s: 150.0
    idle_timeout_s: 20.0
    search_timeout_s: 90.0
    navigate_timeout_s: 75.0
    approach_timeout_s: 40.0
    grasp_timeout_s: 40.0
    lift_timeout_s: 20.0
    place_timeout_s: 40.0
    search_distance_m: 1.6
    search_dwell_s: 2.0
    room_margin_m: 0.6
    head_start_m: 1.0
    goal_resend_m: 0.05
    goal_resend_rad: 0.05235987755982989
    approach_max_adjust: 2
    approach_look_s: 3.0
    recovery_pause_s: 1.5
    max_failures_without_progress: 5
    goal_lost_s: 1.5
    resume_path: ""
    gripper_closed_m: 0.03
    gripper_open_m: 0.11
    reach_tolerance_m: 0.05
    reach_tolerance_rad: 0.0523599
    on_table_tolerance_m: 0.2
    step_period_s: 0.05
    pose_source: particle_filter
    target_source: perception
    nav_source: planner
    arm_source: arm_control
    pose_delay_s: 0.1
    target_delay_s: 0.2
    status_delay_s: 0.02
    state_period_s: 1.0
    knowledge_period_s: 1.0
    run_dir: ""
    lockstep: true
    lockstep_join_settle_s: 0.5
    warn_throttle_s: 2.0
