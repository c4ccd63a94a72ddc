graph: bad
nodes:
  - id: ingest
    stage: ingest
    params: { out: raw
