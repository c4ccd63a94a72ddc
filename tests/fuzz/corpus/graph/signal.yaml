# The signal stages on the bundled recording: ingest -> filter -> features -> sink.
#   myoflow launch pipeline/graphs/signal.yaml
#   myoflow launch pipeline/graphs/signal.yaml ingest.pace=realtime features.sets=tsd
graph: signal
settings:
  roudi: auto
nodes:
  - id: sink
    stage: sink
    params: { in: features, type: FeatureFrame, in.depth: 64 }
  - id: features
    stage: features
    params: { in: filtered, out: features, sets: "spectrogram,tsd", wait_for_subscribers_s: 10 }
  - id: filter
    stage: filter
    params: { in: raw, out: filtered, wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "bundled:?split=test&cycles=0", out: raw, pace: x10 }
