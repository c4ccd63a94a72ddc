graph: bad
settings:
  log_dir: ""
nodes:
  - id: sink
    stage: sink
    params: { in: raw }
