<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 for myoflow on one host: loopback only, multicast on loopback (no
     9-participant limit of unicast discovery), and iceoryx shared memory for local readers
     and writers (needs RouDi). Nothing is ever sent on another interface. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
    </General>
    <SharedMemory>
      <Enable>true</Enable>
      <LogLevel>warn</LogLevel>
    </SharedMemory>
  </Domain>
</CycloneDDS>
