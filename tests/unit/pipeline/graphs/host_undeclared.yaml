graph: bad
nodes:
  - id: ingest
    stage: ingest
    host: far-away
