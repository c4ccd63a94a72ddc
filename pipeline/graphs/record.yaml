# Record the raw and the filtered blocks of the bundled recording, losslessly (blocking edges).
#   myoflow launch pipeline/graphs/record.yaml
#   myoflow record info recordings/bundled
#   myoflow-ingest source='rec:recordings/bundled?topic=raw' pace=x10   # replays the raw blocks (docs/record.md)
#   myoflow record export recordings/bundled --out out/ --format csv
# The folder is relative to where the graph is launched; record.dir=<folder> moves it.
graph: record
settings:
  roudi: auto
nodes:
  - id: record
    stage: record
    params: { in0: raw, in0.overflow: block, in1: filtered, in1.type: SampleBlock, in1.overflow: block,
              dir: recordings/bundled, fsync: "interval:200", rotate_mb: 64 }
  - id: filter
    stage: filter
    params: { in: raw, in.overflow: block, in.depth: 64, out: filtered, out.overflow: block, out.depth: 64,
              wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "bundled:?split=test&cycles=0", out: raw, out.overflow: block, out.depth: 64, pace: x10 }
