# Benchmark: the signal stages as fast as they go (pace: fast) on a synthetic stream, lossless
# (every edge blocks instead of dropping, so the source runs at the speed of the slowest stage),
# the sink reporting throughput and each stage's and hop's latency at the end.
#   myoflow launch pipeline/graphs/benchmark.yaml
#   myoflow launch pipeline/graphs/benchmark.yaml ingest.source='synthetic:?duration_s=600' features.sets=tsd
# Latencies under pace: fast include queueing (a block waits while the one before it is worked
# on); for per-message latency at the real rate use ingest.pace=realtime.
graph: benchmark
settings:
  roudi: auto
nodes:
  - id: sink
    stage: sink
    params: { in: features, type: FeatureFrame, in.depth: 64, in.overflow: block, report_s: 1 }
  - id: features
    stage: features
    params: { in: filtered, out: features, sets: spectrogram, in.overflow: block, out.overflow: block,
              wait_for_subscribers_s: 10 }
  - id: filter
    stage: filter
    params: { in: raw, out: filtered, in.overflow: block, out.overflow: block, wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "synthetic:?duration_s=60", out: raw, out.overflow: block, pace: fast }
