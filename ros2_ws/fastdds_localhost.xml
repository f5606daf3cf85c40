<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile used by every fdsim command, test and CI run: traffic stays on this machine.

  Transport: UDPv4 bound to the loopback interface only (127.0.0.1). The built-in transports
  (which would open sockets on every interface and a shared-memory port) are disabled.

  Why no shared-memory (SHM) transport: the graph's fault schedules SIGKILL nodes, and a
  process that dies without closing its participant leaves its SHM port segment
  (/dev/shm/fastrtps_port<N>) behind. <N> depends only on the domain and the participant
  index, so the next run in that domain opens the same port. Fast DDS 2.14 (Jazzy) sometimes
  then matches the endpoints but never delivers over that port (eProsima/Fast-DDS issues
  #5053, #5469, #2811). Here a drive matched its controller and then got no command for
  600 s. The kernel frees a UDP port as soon as its process dies, so UDP has no such state.
  Measured here: the per-node lockstep exchange (fd_bringup.perf.ipc_floor, 3000 steps, three
  alternating runs each) reached 1265-1461 steps/s with SHM and 1272-1371 without, the same
  within the machine's noise (the exchange's messages are a header and a few numbers).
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
