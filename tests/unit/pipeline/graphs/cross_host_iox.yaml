graph: bad
settings:
  hosts: { a: 10.0.0.1, b: 10.0.0.2 }
nodes:
  - id: sink
    stage: sink
    host: b
    params: { in: raw }
  - id: ingest
    stage: ingest
    host: a
    params: { out: raw }
