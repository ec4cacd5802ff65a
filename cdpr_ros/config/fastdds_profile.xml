<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of the CDPR nodes. cdpr_ros.dds_profile points FASTRTPS_DEFAULT_PROFILES_FILE
     (and FASTDDS_DEFAULT_PROFILES_FILE) here unless the user chose a file of their own.

     1. User data over UDPv4 only, never over shared memory. Fast DDS 2.14's shared-memory transport
        does not survive a peer killed mid-run: its port mutexes and segments are left behind, and the
        others can block on them or stop receiving from a restarted peer (see docs/experiment.md,
        "A crashed node"). With a default unicast locator of kind UDPv4 (any interface, port chosen
        by the RTPS rules) a participant announces no shared-memory locator, so nobody writes to it
        through shared memory. Discovery is untouched (multicast, or the localhost peers of
        ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), so other machines still see the nodes.
     2. A participant lease of 2 s, announced every 0.5 s: a process that dies without a clean DDS
        shutdown stays matched until its lease runs out (Fast DDS default 20 s), and every writer it
        read from pays for it on each publish meanwhile (measured: 12 us -> 110-480 us per publish
        at 1 kHz). -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="cdpr_participant" is_default_profile="true">
      <rtps>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4/>
          </locator>
        </defaultUnicastLocatorList>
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
