graph: bad values
nodes:
  - id: ingest
    stage: ingest
    params: { out: raw, pace: fast, session_ids: forget }
  - id: sink
    stage: sink
    params: { in: raw, in.depth: 300, count: many }
