graph: settings-shm-group
settings:
  shm_group: myoflow
nodes:
  - id: sink
    stage: sink
    params: { in: raw }
  - id: ingest
    stage: ingest
    params: { out: raw, source: "bundled:" }
