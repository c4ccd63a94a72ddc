graph: bad
nodes:
  - id: ingest
    stage: ingest
    params: { out: raw, out.transport: dds }
  - id: sink
    stage: sink
    params: { in: raw }
