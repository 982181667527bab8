<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of every navgrasp process (navgrasp_common.node_support.use_fastdds_profile,
     unless FASTRTPS_DEFAULT_PROFILES_FILE names another file). Participants announce
     themselves every 50 ms for the first half second and every 200 ms after that (default:
     5 x 100 ms, then every 3 s), so a node started a moment after another is discovered at
     once instead of up to 3 s later (measured between two processes started 1.5 s apart:
     matched 0.0-2.4 s after the second one's start with the defaults, 0.0 s with these).
     A process gone without a word (kill -9) leaves the graph after the 4 s lease (default 20 s;
     20 announcements per lease), well inside the sim bridge's 10 s lockstep_timeout_s, so the
     bridge tells a crashed participant (pause, respawn window) from a slow one. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="navgrasp_participant" is_default_profile="true">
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
</profiles>
