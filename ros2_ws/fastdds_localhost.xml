<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile used by every fdsim command, test and CI run: traffic stays on this machine.
  Transports: shared memory plus UDPv4 bound to the loopback interface only (127.0.0.1).
  The built-in transports (which would open sockets on every interface) are disabled.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>fd_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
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
        <transport_id>fd_shm</transport_id>
        <transport_id>fd_udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <!-- announce every 0.5 s (default 3 s): a restarted node is discovered, and rejoins the
           graph, within about a second -->
      <builtin>
        <discovery_config>
          <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
