<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The localhost profile without shared memory: UDPv4 on 127.0.0.1 only. A node the fault
  injector restarts after killing it joins the running graph with this profile. The live
  participants still hold the killed node's shared-memory port, under the number the new
  process would get for the same participant id, and Fast DDS 2.14 can keep writing to that
  stale port (eProsima/Fast-DDS #4728). Over UDP the restarted node is reached at its new
  locators. Everything else as in fastdds_localhost.xml.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>fd_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="fd_localhost_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>fd_udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
