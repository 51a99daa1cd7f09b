<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS 0.10 configuration for one host (the default of tdaher::dds::Participant; other
  tools join with CYCLONEDDS_URI=file://$PWD/deploy/dds/cyclonedds_local.xml). Keeps DDS on this
  machine: the loopback interface only, no multicast, discovery by unicast to 127.0.0.1 on the
  well-known ports (ParticipantIndex auto, which is also what Fast DDS's initial peers probe).
  Numbers from research/dds_probe.md §4: 1 MiB samples take about 9 ms with the defaults
  (14720 B messages, 1344 B fragments, 1 MB receive buffer) and 1.3 ms with these settings.
  The 4 MB socket buffers need net.core.rmem_max / wmem_max >= 4194304. No iceoryx shared memory:
  it needs a RouDi daemon and fixed-size types, and tdaher's types hold unbounded sequences.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>64000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- One index per process and domain; a run has more than the default 10 processes. -->
      <MaxAutoParticipantIndex>127</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="4MB"/>
      <SocketSendBufferSize min="4MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
