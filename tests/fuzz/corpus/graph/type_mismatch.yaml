graph: bad
nodes:
  - id: ingest
    stage: ingest
    params: { out: raw }
  - id: infer
    stage: infer
    params: { in: raw, model_file: x.myom }
  - id: sink
    stage: sink
    params: { in: predictions, type: Prediction }
