# Defaults of recorder (navgrasp_bag). Generated from navgrasp_bag/parameters.py: edit that, then run
# python -m navgrasp_common.param_yaml ros_ws/src. Descriptions and units:
# ros2 param describe /recorder <name>, or the package README.
recorder:
  ros__parameters:
    output: ""
    topics: []
    exclude_regex: ""
    discovery_period_s: 0.1
    chunk_size: 1048576
    queue_depth: 1000
    lockstep: false
    lockstep_lead_s: 0.3
