graph: bad
nodes:
  - id: ingest
    stage: ingest
    hots: far-away
