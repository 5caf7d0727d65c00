<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of the loopback-UDP transport (kite_gu.graph.processes, TRANSPORTS):
  every participant of the process sends and receives over UDPv4 on 127.0.0.1 only, with no
  shared-memory transport. It is what `rmw_fastrtps` sets up for
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (unicast discovery to 127.0.0.1, up to 32
  participants probed, no multicast), without the shared memory that range always adds; so it
  goes with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT, under which the rmw applies the
  profile as it is:
    export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
    export FASTRTPS_DEFAULT_PROFILES_FILE=/path/to/share/kite_gu/config/fastdds_loopback_udp.xml
  Why: Fast DDS 2.14's shared memory can stop delivering to a process for good once a peer
  that was writing to it is killed with SIGKILL (docs/faults.md, docs/benchmarks.md).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>kite_gu_loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="kite_gu_loopback_udp" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>kite_gu_loopback_udp</transport_id>
      </userTransports>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator/>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
