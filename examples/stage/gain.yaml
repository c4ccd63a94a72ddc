# The example stage in a graph: ingest -> gain -> sink. With myoflow-gain beside myoflow:
#   myoflow launch examples/stage/gain.yaml
graph: gain
settings:
  roudi: auto
nodes:
  - id: sink
    stage: sink
    params: { in: scaled }
  - id: gain
    stage: gain
    params: { in: raw, out: scaled, gain: 0.5, wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "bundled:?split=test&cycles=0", out: raw, pace: fast }
