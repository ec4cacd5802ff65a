<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of the CDPR nodes (cdpr_ros.dds_profile points FASTDDS_DEFAULT_PROFILES_FILE here
     unless the user set a file of their own). Only the participant lease is changed: a process that
     dies without a clean DDS shutdown stays matched until its lease runs out (Fast DDS default 20 s),
     and every writer it read from pays for it on each publish meanwhile (measured: 12 us -> 110-480 us
     per publish at 1 kHz). 2 s, announced every 0.5 s. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="cdpr_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>2</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>500000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
