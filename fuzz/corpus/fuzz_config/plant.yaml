plant:
  EI: 4500
  length: 1
discretization:
  nodes: 12
