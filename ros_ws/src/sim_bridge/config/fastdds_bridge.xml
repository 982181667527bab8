<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of the sim bridge's process (loaded by sim_bridge_node unless
     FASTRTPS_DEFAULT_PROFILES_FILE is already set). Reliable writers announce their
     samples every 50 ms instead of every 3 s, so readers ack, and repair a lost
     fragment, within 50 ms: the bridge's final flush (every sample acked before it
     exits) then takes tens of milliseconds instead of 3 s. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="navgrasp_sim_bridge_writers" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
