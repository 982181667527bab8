<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of the lockstep leaders' processes, the sim bridge and the bag player
     (navgrasp_common.node_support.use_fastdds_profile(leader=True)): the discovery settings
     of fastdds.xml, and reliable writers that announce their samples every 50 ms instead of
     every 3 s, so readers ack, and a sample lost on the way is repaired, within 50 ms; the
     bridge's final flush (every sample acked before it exits) takes tens of milliseconds.
     A process gone without a word (kill -9) leaves the graph after the 4 s lease (default 20 s;
     20 announcements per lease), well inside the sim bridge's 10 s lockstep_timeout_s, so the
     bridge tells a crashed participant (pause, respawn window) from a slow one. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="navgrasp_leader_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>4</sec></leaseDuration>
          <leaseAnnouncement><sec>0</sec><nanosec>200000000</nanosec></leaseAnnouncement>
          <initialAnnouncements>
            <count>10</count>
            <period><sec>0</sec><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="navgrasp_leader_writers" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
