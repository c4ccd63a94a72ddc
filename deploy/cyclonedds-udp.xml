<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS 0.10 for myoflow without shared memory: loopback only, multicast on loopback.
     Used where no RouDi runs and to measure the copying UDP path. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
    </General>
    <SharedMemory>
      <Enable>false</Enable>
    </SharedMemory>
  </Domain>
</CycloneDDS>
