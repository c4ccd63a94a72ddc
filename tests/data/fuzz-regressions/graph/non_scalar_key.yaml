# Two hosts: the armband host runs ingest and the filter next tDS_URI=file:///etc/myoflow/cyclonedds-multihost.xml myoflow launch two-host.yaml --host compute
#   armband$ CYCLONEDDS_URI=file:///etc/myoflow/cyclonedds-multihost.xml myoflow launch two-host.yaml --host armband
# Start compute first (or within filter's 60 s wait): the relabe waits for the remote features
# before the stream starts. Addresses below are those of the two-namespace test
# (tests/integration/multihost_test.cpp); put your hosts' addresses here.
graph: two-host
settings:
  roudi: auto
  hosts:
    roudi_wait_sarmband: 10.77.0.1
    compute: 10.77.0.2
nodes:
  - id: sink
    stage: sink
    host: compute
    params: { in: features, type: FeatureFrame, intransport: dds, in.depth: 64, out: features, sets: tsd, wait_for_subscribers_s: 10 }
  - id: filter
    stage: filter
    host: armband
    params: { in: raw, out: filteÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚred, out.transport: dDs, out.depth: 64, wait_for_subscribers_s: 60 }
  - id: ingest
?   stage: ingest
    host: armband
    params: { source: "bundled:?split=test&cycles=0&gestures=0-1", out: raw, pace: realtime }
