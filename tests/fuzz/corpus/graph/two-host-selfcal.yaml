# The self-calibration loop (selfcal.yaml, docs/selfcal.md) across two hosts: the armband host
# runs the live path (ingest -> filter -> features -> infer -> sink); the trainer host runs relabel
# and adapt, and sends each accepted model back to infer over DDS (a 1 MiB ModelUpdate).
#   armband: ingest -raw-> filter -filtered-> features -features-> infer -predictions-> sink
#   trainer:          features, predictions -> relabel -labels-> adapt -model-> (back to infer)
# The edges that cross (features, predictions out; model back) are DDS, so their local ends on
# the armband (infer reads features, the sink reads predictions) are DDS too: a port has one
# transport; raw, filtered and labels stay on iceoryx within their host.
# The model and the source data are not shipped: make them in settings.data_dir (on each host;
# the trainer keeps its store there too), e.g. from the bundled recording's labelled train block:
#   mkdir -p models
#   myoflow train --source 'bundled:?split=train' --features tsd --arch tsd-dnn --out models/selfcal-start.myom
#   myoflow extract --source 'bundled:?split=train' --features tsd --out models/selfcal-source
# then one launcher per host, each with the multi-host Cyclone DDS configuration, trainer first:
#   trainer$ CYCLONEDDS_URI=file:///etc/myoflow/cyclonedds-multihost.xml myoflow launch two-host-selfcal.yaml --host trainer
#   armband$ CYCLONEDDS_URI=file:///etc/myoflow/cyclonedds-multihost.xml myoflow launch two-host-selfcal.yaml --host armband
# Each ends by itself at the end of the stream (the trainer once adapt has had every input's end).
# Addresses are those of the two-namespace test (tests/integration/multihost_test.cpp).
graph: two-host-selfcal
settings:
  roudi: auto
  data_dir: models
  hosts:
    armband: 10.77.0.1
    trainer: 10.77.0.2
nodes:
  - id: adapt
    stage: adapt
    host: trainer
    params: { features: features, predictions: predictions, labels: labels, model: model,
              features.transport: dds, predictions.transport: dds, model.transport: dds,
              features.depth: 256, predictions.depth: 256, labels.depth: 256, model.depth: 4,
              source: "${data_dir}/selfcal-source", model_file: "${data_dir}/selfcal-start.myom",
              store: "${data_dir}/selfcal-store", method: scadann, policy: "every:60", max_epochs: 5 }
    respawn: on-failure
    required: false
  - id: relabel
    stage: relabel
    host: trainer
    params: { in: predictions, in.transport: dds, in.depth: 256, out: labels,
              method: heuristic, look_back: true, threshold: 0.65, wait_for_subscribers_s: 10 }
  - id: sink
    stage: sink
    host: armband
    params: { in: predictions, in.transport: dds, type: Prediction, in.depth: 256 }
  - id: infer
    stage: infer
    host: armband
    params: { in: features, in.transport: dds, in.depth: 256, out: predictions, out.transport: dds,
              out.depth: 256, model: model, model.transport: dds, model.depth: 4,
              model_file: "${data_dir}/selfcal-start.myom", wait_for_subscribers_s: 10 }
  - id: features
    stage: features
    host: armband
    params: { in: filtered, out: features, out.transport: dds, out.depth: 256, sets: tsd, in.depth: 64,
              in.overflow: block, wait_for_subscribers_s: 10 }
  - id: filter
    stage: filter
    host: armband
    params: { in: raw, out: filtered, in.depth: 64, in.overflow: block, out.depth: 64, out.overflow: block,
              wait_for_subscribers_s: 10 }
  - id: ingest
    stage: ingest
    host: armband
    params: { source: "bundled:?split=test", out: raw, out.depth: 64, out.overflow: block, pace: x10 }
