graph: bad
nodes:
  - id: settings
    stage: sink
    params: { in: raw }
