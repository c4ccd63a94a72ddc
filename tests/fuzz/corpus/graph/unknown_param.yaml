graph: bad
nodes:
  - id: ingest
    stage: ingest
    params: { out: raw, speed: 11 }
  - id: sink
    stage: sink
    params: { in: raw }
