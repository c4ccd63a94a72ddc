# Live classification: ingest -> filter -> features -> infer -> sink, with a model file, e.g. an
# LDA calibrated on the train block:
#   myoflow extract --source 'bundled:?split=train' --features tsd --out /tmp/train
#   myoflow model fit-lda --features /tmp/train/tsd.npy --labels /tmp/train/labels.npy --feature-set tsd --out /tmp/lda.myom
#   myoflow launch pipeline/graphs/classify.yaml infer.model_file=/tmp/lda.myom
# New models reach infer on topic `model` (myoflow model publish <file>) and are swapped in live.
graph: classify
nodes:
  - id: sink
    stage: sink
    params: { in: predictions, type: Prediction, in.depth: 64 }
  - id: infer
    stage: infer
    params: { in: features, out: predictions, model_file: models/current.myom, wait_for_subscribers_s: 10 }
  - id: features
    stage: features
    params: { in: filtered, out: features, sets: tsd, wait_for_subscribers_s: 10 }
  - id: filter
    stage: filter
    params: { in: raw, out: filtered, wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "bundled:?split=test&cycles=0", out: raw, pace: x10 }
