<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile used by every fdsim command, test and CI run: traffic stays on this machine.
  Transports: shared memory plus UDPv4 bound to the loopback interface only (127.0.0.1).
  The built-in transports (which would open sockets on every interface) are disabled.

  Shared memory stays: the recorded main job ran 55-62 s with it and 67-95 s over UDP alone
  (two alternating `fdsim demo` runs each, 2026-12-17, load average 7-8). A participant that
  is killed leaves its shared-memory port behind (/dev/shm/fastrtps_port<N>, N fixed by the
  domain and the participant id), and one reopened that way can match and never deliver
  (Fast DDS 2.14: eProsima/Fast-DDS #5053, #5469, #2811). So fdsim removes a domain's stale
  ports before a run uses the domain (fd_common.ddsports.clean_stale_shm_ports).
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
