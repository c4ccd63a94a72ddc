graph: bad
nodes:
  - id: filter
    stage: filter
    params: { in: nothing, out: filtered }
  - id: sink
    stage: sink
    params: { in: filtered }
