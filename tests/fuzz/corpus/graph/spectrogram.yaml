# The paper's spectrogram pipeline: per-window reference band-pass (8th-order b/a, each window
# on its own, as the paper's preprocessing), spectrogram features, the spectrogram ConvNet.
#   ingest -> features (filter=reference, sets=spectrogram) -> infer (ConvNet) -> sink
# The model is not shipped; produce it first (as for classify.yaml), e.g. on the bundled recording:
#   mkdir -p models
#   myoflow train --source 'bundled:?split=train' --arch convnet --features spectrogram --filter reference \
#                 --out models/spectrogram-convnet.myom
#   myoflow launch pipeline/graphs/spectrogram.yaml
# or point the graph at another file: myoflow launch pipeline/graphs/spectrogram.yaml infer.model_file=/path/x.myom
graph: spectrogram
settings:
  roudi: auto
nodes:
  - id: sink
    stage: sink
    params: { in: predictions, type: Prediction, in.depth: 64 }
  - id: infer
    stage: infer
    params: { in: features, out: predictions, model_file: models/spectrogram-convnet.myom, wait_for_subscribers_s: 10 }
  - id: features
    stage: features
    params: { in: raw, out: features, sets: spectrogram, filter: reference, window_ms: 150, hop_ms: 50,
              wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "bundled:?split=test&cycles=0", out: raw, pace: x10 }
