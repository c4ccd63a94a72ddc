graph: bad
nodes:
  - id: ingest
    stage: ingest
    params: { out: raw }
  - id: ingest
    stage: sink
    params: { in: raw }
