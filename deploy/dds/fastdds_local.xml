<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.9 profile for one host (the default of tdaher::dds::Participant, participant
  profile "tdaher"). Keeps DDS on this machine: shared memory, plus UDPv4 restricted to 127.0.0.1
  (needed for Cyclone DDS interop, which never shares Fast DDS's shared memory), discovery by
  unicast to 127.0.0.1. Numbers from research/dds_probe.md §3:
  - SHM segment 8 MB (default 512 KB) and port queue 1024: 1 MiB samples in about 1 ms, not 12-23 ms.
  - UDP socket buffers 4 MB (default about 208 KB overflows on Cyclone's bursts); the kernel caps
    them at net.core.rmem_max / wmem_max, which must be at least 4194304.
  - Initial peers 127.0.0.1: `lo` is not multicast-capable here and Cyclone runs with multicast
    off, so both sides announce by unicast; 32 participant ids are probed per host.
  Other tools join with FASTRTPS_DEFAULT_PROFILES_FILE=deploy/dds/fastdds_local.xml (the profile
  is also the default one). Topic QoS is set in code (dds/src/dds.cc), not here.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>tdaher_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
        <port_queue_capacity>1024</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>tdaher_udp_lo</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="tdaher" is_default_profile="true">
      <rtps>
        <builtin>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>tdaher_shm</transport_id>
          <transport_id>tdaher_udp_lo</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
