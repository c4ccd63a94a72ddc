graph: bad
nodes:
  - id: ingest
    stage: ingest
  - id: magic
    stage: telepathy
