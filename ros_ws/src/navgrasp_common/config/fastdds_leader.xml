<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of the lockstep leaders' processes, the sim bridge and the bag
     player (navgrasp_common.node_support.use_leader_profile, unless
     FASTRTPS_DEFAULT_PROFILES_FILE is already set). Reliable writers announce their
     samples every 50 ms instead of every 3 s, so readers ack, and a sample lost on the
     way (measured: a replayed camera_info) is repaired, within 50 ms instead of up to
     3 s; the bridge's final flush (every sample acked before it exits) takes tens of
     milliseconds. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="navgrasp_leader_writers" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
