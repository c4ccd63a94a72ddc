graph: bad
nodes:
  - id: ingest
    stage: ingest
    params: { out: raw, out.transport: dds, out.overflow: block }
  - id: sink
    stage: sink
    params: { in: raw, in.transport: dds, in.overflow: block }
