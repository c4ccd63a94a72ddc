graph: bad
nodes:
  - id: ingest
    stage: ingest
    params: { out: raw }
  - id: sink
    stage: sink
    params: { in: raw, in.overflow: block }
