# Benchmark: live classification at the recording's real rate, for `myoflow bench latency`
# (docs/benchmarks.md): the whole bundled test block (44 recordings, 210 s of real EMG) through
#   ingest -> filter (20-495 Hz) -> features (tsd) -> infer (an LDA) -> sink
# The sink records every message's trace when bench latency asks it to (records=). Every edge is
# lossless (overflow: block, 64 deep), so that every window is measured: a stage that falls behind
# shows as queueing in the hops instead of as windows missing. The stages run SCHED_FIFO and the
# launcher holds /dev/cpu_dma_latency at 0 (docs/benchmarks.md: what each buys). The model is not shipped: bench
# latency calibrates it on the train block when models/bench-lda.myom is missing (--calibrate),
# which is the same as, by hand:
#   myoflow extract --source 'bundled:?split=train' --features tsd --out models/bench-train
#   myoflow model fit-lda --features models/bench-train/tsd.npy --labels models/bench-train/labels.npy \
#                         --feature-set tsd --out models/bench-lda.myom
#   myoflow bench latency pipeline/graphs/latency.yaml --stress --out bench/results/latency
#   myoflow bench latency pipeline/graphs/latency.yaml --duration 5 --rate 5     # a short run
graph: latency
settings:
  roudi: auto
  cpu_dma_latency_us: 0   # idle CPUs poll instead of halting while it runs: a hop is not a wake-up from halt
nodes:
  - id: sink
    stage: sink
    params: { sched.policy: fifo, in: predictions, type: Prediction, in.depth: 64, in.overflow: block }
  - id: infer
    stage: infer
    params: { sched.policy: fifo, in: features, out: predictions, model_file: models/bench-lda.myom, in.depth: 64, in.overflow: block,
              out.overflow: block, wait_for_subscribers_s: 10 }
  - id: features
    stage: features
    params: { sched.policy: fifo, in: filtered, out: features, sets: tsd, in.depth: 64, in.overflow: block, out.overflow: block,
              wait_for_subscribers_s: 10 }
  - id: filter
    stage: filter
    params: { sched.policy: fifo, in: raw, out: filtered, in.depth: 64, in.overflow: block, out.overflow: block,
              wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { sched.policy: fifo, source: "bundled:?split=test", out: raw, out.overflow: block, pace: realtime }
