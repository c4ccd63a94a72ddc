graph: bad
settings:
  data_dir: /tmp
nodes:
  - id: sink
    stage: sink
    params: { in: raw }
  - id: ingest
    stage: ingest
    params: { out: raw, source: "${home}/a.csv" }
