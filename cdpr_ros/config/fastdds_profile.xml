<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of the CDPR nodes. cdpr_ros.dds_profile points FASTRTPS_DEFAULT_PROFILES_FILE
     (and FASTDDS_DEFAULT_PROFILES_FILE) here unless the user chose a file of their own.

     User data over UDPv4 only, never over shared memory. Fast DDS 2.14's shared-memory transport
     does not survive a peer killed mid-run: the killed process's port stays behind, a writer that
     kept writing to it went from 10 us to 115 us per publish at 1 kHz until the lease ran out, and a
     restarted peer sometimes never received (README, "The Fast DDS profile"). rmw_fastrtps adds the
     shared-memory transport itself under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, so it is not
     removed here; instead every participant gets a default unicast locator of kind UDPv4 (any
     interface, port by the RTPS rules), announces no shared-memory locator, and is never written to
     through shared memory. Discovery is untouched (multicast, or the localhost peers of LOCALHOST),
     so other machines still see the nodes. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="cdpr_participant" is_default_profile="true">
      <rtps>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4/>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
