<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for running the graph across hosts (docs/deployment.md):
    export FASTRTPS_DEFAULT_PROFILES_FILE=/path/to/scripts/fastdds_cross_host.xml
  Every data writer sends its reliability heartbeat every 0.1 s instead of Fast DDS's default
  3 s. A reliable reader delivers in order, so after samples are lost (a cut link) the newer
  ones wait until the lost ones are repaired, which starts at the writer's next heartbeat.
  Measured with scripts/netns_split.sh (docs/deployment.md): after a 2 s cut the commands
  came back 0.45-2.8 s after the link did with the default, 0.02-0.08 s with this profile. The ROS
  QoS of each topic (reliability, durability, history, depth) still comes from the nodes.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="kite_gu_cross_host_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
