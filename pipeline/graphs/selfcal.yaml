# The online self-calibration loop (issue 6, docs/selfcal.md): the bundled recording's test block
# streams through the live graph as a new, unlabelled session; relabel turns the served predictions
# into pseudo-label spans; adapt keeps the session on disk, adapts the model in the background
# (SCADANN), guards it and publishes it on `model`, which infer swaps in between two windows.
#   ingest -> filter -> features (tsd) -> infer -> relabel -> adapt -> (model) -> infer
#                                  \-------------------------------^   predictions -> sink
# The model and the source data are not shipped; produce them first (labelled train block):
#   mkdir -p models
#   myoflow train --source 'bundled:?split=train' --features tsd --arch tsd-dnn --out models/selfcal-start.myom
#   myoflow extract --source 'bundled:?split=train' --features tsd --out models/selfcal-source
#   myoflow launch pipeline/graphs/selfcal.yaml
# The signal edges (raw, filtered) are lossless (overflow: block); the edges adapt reads (features,
# predictions, labels) drop the oldest message of a 256-deep queue instead of blocking, so the live
# path never waits for adapt (a stalled or killed adapt would hold a blocking publisher): adapt
# trains on its own thread and keeps up, so nothing is dropped; a loss would be counted as a gap.
# adapt is respawned if it dies (it resumes from its store) and is not required: the live path
# goes on without it. The live stages run SCHED_FIFO (sched.policy: fifo, falling back to normal
# scheduling where that is not allowed), so neither adapt's training (SCHED_IDLE) nor anything
# else on the machine delays a window or starves a stage's keep-alive to RouDi.
# adapt.policy=every:<s> adapts the calibration model on the session so far every <s> seconds of
# its data, after a first response once the session has shown one gesture (adapt.first_response_s);
# end: once at the end of the stream.
graph: selfcal
settings:
  roudi: auto
nodes:
  - id: sink
    stage: sink
    params: { sched.policy: fifo, in: predictions, type: Prediction, in.depth: 256 }
  - id: adapt
    stage: adapt
    params: { features: features, predictions: predictions, labels: labels, model: model,
              features.depth: 256, predictions.depth: 256, labels.depth: 256,
              source: models/selfcal-source, model_file: models/selfcal-start.myom, store: models/selfcal-store,
              method: scadann, policy: "every:60", max_epochs: 5 }
    respawn: on-failure
    required: false
  - id: relabel
    stage: relabel
    params: { sched.policy: fifo, in: predictions, out: labels, in.depth: 256,
              method: heuristic, look_back: true, threshold: 0.65, wait_for_subscribers_s: 10 }
  - id: infer
    stage: infer
    params: { sched.policy: fifo, in: features, out: predictions, model: model, model_file: models/selfcal-start.myom,
              in.depth: 256, wait_for_subscribers_s: 10 }
  - id: features
    stage: features
    params: { sched.policy: fifo, in: filtered, out: features, sets: tsd, in.depth: 64, in.overflow: block,
              wait_for_subscribers_s: 10 }
  - id: filter
    stage: filter
    params: { sched.policy: fifo, in: raw, out: filtered, in.depth: 64, in.overflow: block, out.depth: 64, out.overflow: block,
              wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    params: { sched.policy: fifo, source: "bundled:?split=test", out: raw, out.depth: 64, out.overflow: block, pace: x10 }
