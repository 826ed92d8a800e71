<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS participant defaults for the rig's graph (run.sh exports this file as
     FASTRTPS_DEFAULT_PROFILES_FILE unless one is set). A participant that dies without
     saying so (SIGKILL, a crash, a pulled cable) leaves the graph when its lease runs out:
     Fast DDS's 20 s default would let a client wait that long on a dead server; with a 2 s
     lease renewed every 0.5 s, clients notice within about 2 s. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="ipmc_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>2</sec></leaseDuration>
          <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
