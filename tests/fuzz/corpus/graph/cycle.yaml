graph: bad
nodes:
  - id: r1
    stage: relay
    params: { in: a, out: b }
  - id: r2
    stage: relay
    params: { in: b, out: a }
