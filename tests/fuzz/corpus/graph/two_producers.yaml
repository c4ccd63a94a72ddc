graph: bad
nodes:
  - id: a
    stage: ingest
    params: { out: raw }
  - id: b
    stage: ingest
    params: { out: raw }
  - id: sink
    stage: sink
    params: { in: raw }
