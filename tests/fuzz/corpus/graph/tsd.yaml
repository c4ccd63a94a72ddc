# The paper's TSD pipeline: per-window reference band-pass, the TSD features, the TSD DNN.
#   ingest -> features (filter=reference, sets=tsd) -> infer (TSD DNN) -> sink
# The model is not shipped; produce it first (as for classify.yaml), e.g. on the bundled recording:
#   mkdir -p models
#   myoflow train --source 'bundled:?split=train' --arch tsd-dnn --features tsd --filter reference \
#                 --out models/tsd-dnn.myom
#   myoflow launch pipeline/graphs/tsd.yaml
# A TSD DNN imported from PyTorch works the same: myoflow model import --architecture tsd-dnn ...
graph: tsd
settings:
  roudi: auto
nodes:
  - id: sink
    stage: sink
    params: { in: predictions, type: Prediction, in.depth: 64 }
  - id: infer
    stage: infer
    params: { in: features, out: predictions, model_file: models/tsd-dnn.myom, wait_for_subscribers_s: 10 }
  - id: features
    stage: features
    params: { in: raw, out: features, sets: tsd, filter: reference, window_ms: 150, hop_ms: 50,
              wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "bundled:?split=test&cycles=0", out: raw, pace: x10 }
