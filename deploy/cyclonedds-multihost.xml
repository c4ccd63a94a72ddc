<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 for a myoflow graph across hosts (pipeline/graphs/two-host.yaml).
     NOT used by default: a launcher uses it only when CYCLONEDDS_URI names it, e.g.
       CYCLONEDDS_URI=file:///etc/myoflow/cyclonedds-multihost.xml myoflow launch two-host.yaml (with the host option: compute)
     - one named interface, the one that reaches the other hosts (not every interface the host has);
     - unicast discovery to the listed peers only: no multicast leaves the host;
     - shared memory off: across hosts DDS is the network anyway, and one setting on every host
       keeps the hosts alike (a graph's edges on one host use iceoryx, which needs no DDS).
     Cyclone expands ${VAR:-default}: set MYOFLOW_DDS_INTERFACE, MYOFLOW_DDS_PEER_A and
     MYOFLOW_DDS_PEER_B (e.g. in /etc/myoflow/<graph>.env for myoflow@.service), or edit the
     defaults below. List every host of the graph, this one included (Cyclone ignores itself).
     Large samples: a ModelUpdate (1 MiB, two-host-selfcal.yaml; RELIABLE) crosses with Cyclone's
     defaults for fragments and socket buffers, nothing set here: about 12 ms from adapt's publish
     to infer's check over the test's veth (docs/operating.md). On a slower or lossy link a larger
     receive buffer (net.core.rmem_max, <Internal><SocketReceiveBufferSize min="..."/>) cuts the
     repairs a burst of ~780 fragments can need. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${MYOFLOW_DDS_INTERFACE:-eth0}" multicast="false"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="${MYOFLOW_DDS_PEER_A:-10.77.0.1}"/>
        <Peer address="${MYOFLOW_DDS_PEER_B:-10.77.0.2}"/>
      </Peers>
    </Discovery>
    <SharedMemory>
      <Enable>false</Enable>
    </SharedMemory>
  </Domain>
</CycloneDDS>
