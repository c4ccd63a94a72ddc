# The self-calibration loop across days on the long-term dataset (Kanoga et al. 2020, one subject,
# an 8-channel armband at 200 Hz): day 1 labelled (calibration, done beforehand), then later days
# streamed unlabelled through the live graph, each day a new session and a new donning. relabel
# restarts per day; adapt serves the calibration model again at each new day, publishes a first
# response after 5 s of the day's data (its batch-norm statistics), then adapts the calibration
# model on the day so far after 10 s and every 5 s (policy start:10,every:5), each candidate
# swapped in while the day streams; a day's pseudo-labels join the replay side for the later days.
# A second infer serves the day-1 model unchanged (no model updates reach it), so the two sinks
# print the served and the no-recalibration accuracy side by side, with the versions swapped:
# per model version, in total, and one `session <day>: ...; served by v<N> ...` line per day
# (docs/selfcal.md, The sink's accuracy report; measured in docs/results.md).
# Edges as in selfcal.yaml: raw blocks, the edges adapt reads drop-oldest (256 deep), adapt respawns.
#   ingest -> features (tsd, no filter) -> infer -> relabel -> adapt -> (model) -> infer -> sink
#                                       \-> infer_static -> sink_static
# Produce the day-1 model and source data first (as the kanoga-crossday protocol, docs/adaptation.md):
#   mkdir -p models
#   K=../shared/data/longterm-myo-kanoga2020
#   myoflow train --source "kanoga:$K?subject=1&day=1" --features tsd --filter none --arch tsd-dnn --batch 64 \
#                 --out models/kanoga-s1-day1.myom
#   myoflow extract --source "kanoga:$K?subject=1&day=1" --features tsd --filter none --out models/kanoga-s1-day1
#   myoflow launch pipeline/graphs/kanoga-selfcal.yaml
graph: kanoga-selfcal
settings:
  roudi: auto
nodes:
  - id: sink
    stage: sink
    params: { in: predictions, type: Prediction, in.depth: 256 }
  - id: sink_static
    stage: sink
    params: { in: predictions_static, type: Prediction, in.depth: 256 }
  - id: adapt
    stage: adapt
    params: { features: features, predictions: predictions, labels: labels, model: model,
              features.depth: 256, predictions.depth: 256, labels.depth: 256,
              source: models/kanoga-s1-day1, model_file: models/kanoga-s1-day1.myom, store: models/kanoga-s1-store,
              method: scadann, policy: "start:10,every:5", max_epochs: 30, min_windows: 200,
              window_s: 0.5, max_unstable_s: 1, look_back_s: 0.25 }
    respawn: on-failure
    required: false
  - id: relabel
    stage: relabel
    params: { in: predictions, out: labels, in.depth: 256,
              method: heuristic, look_back: true, window_s: 0.5, max_unstable_s: 1, look_back_s: 0.25,
              wait_for_subscribers_s: 10 }
  - id: infer
    stage: infer
    params: { in: features, out: predictions, model: model, model_file: models/kanoga-s1-day1.myom,
              in.depth: 256, wait_for_subscribers_s: 10 }
  - id: infer_static
    stage: infer
    params: { in: features, out: predictions_static, model: model_static, model_file: models/kanoga-s1-day1.myom,
              in.depth: 256, wait_for_subscribers_s: 10 }
  - id: features
    stage: features
    params: { in: raw, out: features, sets: tsd, filter: none, window_ms: 150, hop_ms: 50, in.depth: 64,
              in.overflow: block, wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { source: "kanoga:../shared/data/longterm-myo-kanoga2020?subject=1&day=2,3,4,5,6&order=shuffled",
              out: raw, out.depth: 64, out.overflow: block, pace: x10 }
