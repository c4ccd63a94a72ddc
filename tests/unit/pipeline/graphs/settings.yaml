graph: settings
settings:
  log_dir: logs/settings
  data_dir: /tmp
nodes:
  - id: sink
    stage: sink
    params: { in: raw }
  - id: ingest
    stage: ingest
    params: { out: raw, source: "${data_dir}/a.csv" }
