"""The QoS profiles of the topic contract (DESIGN.md section 4), defined once.

Publishers of sensor data are reliable; subscribers that must see every message (every
lockstep participant, for determinism) are reliable with a queue deep enough for the
lead the lockstep allows; consumers that may drop use REP 2003's sensor-data profile.
"""
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

#: sensor streams from the bridge: 0.5 s of the fastest (100 Hz) streams, so a consumer the
#: lockstep lets run up to 0.3 s behind (the recorder's lead) loses nothing
SENSOR = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
#: camera images: 1 s at 10 Hz
IMAGES = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
#: latched state (map, robot description, costmap): the last message reaches late joiners
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: fixed frames, sent once per world (like /tf_static)
STATIC_FRAMES = QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: what a node publishes for other nodes (poses, detections, paths, status) and what a
#: participant subscribes to: every message, with room for a lockstep lead
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
#: commands to the bridge (cmd_vel, trajectories, gripper): 0.5 s at the 100 Hz control rate,
#: as SENSOR. A reliable writer repairs a lost sample only while it still holds it, and a
#: reader the lockstep lets run 0.3 s behind (the recorder) must be able to ask for one
COMMAND = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
#: /clock and /lockstep/ack: every instant counts
CLOCK = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
#: /lockstep/ack: as /clock, and transient_local: a node that (re)joins mid-run hears the
#: last acks of every participant (crash recovery: a restarted planner needs the FSM's
#: progress, and the FSM waits for the planner's: without them, a deadlock)
ACK = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: REP 2003 consumers of sensor streams that may drop (best effort)
SENSOR_DATA = qos_profile_sensor_data
