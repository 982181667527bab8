# Defaults of referee (navgrasp_eval). Generated from navgrasp_eval/parameters.py: edit that, then run
# python -m navgrasp_common.param_yaml ros_ws/src. Descriptions and units:
# ros2 param describe /referee <name>, or the package README.
referee:
  ros__parameters:
    lift_min_m: 0.05
    hold_s: 3.0
    slip_max_m: 0.01
    target_radius_m: 0.04
    target_half_height_m: 0.06
    effort_limit: 1.0
    ignore_effort_joints: [FL, FR, BL, BR]
    place_height_tolerance_m: 0.01
    upright_max_rad: 0.17453292519943295
    released_m: 0.06
    duration_s: 0.0
    end_after_s: 1.0
    summary_path: ""
    lockstep: true
    lockstep_lead_s: 0.3
