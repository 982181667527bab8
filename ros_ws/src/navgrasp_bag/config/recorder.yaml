# Defaults of the recorder node (descriptions: DESCRIPTIONS in navgrasp_bag/recorder_node.py).
recorder:
  ros__parameters:
    output: ""
    topics: []
    exclude_regex: ""
    discovery_period_s: 0.5
    chunk_size: 1048576
    queue_depth: 1000
    lockstep: false
    lockstep_lead_s: 0.3
