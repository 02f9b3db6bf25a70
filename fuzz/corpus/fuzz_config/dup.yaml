plant:
  EI: 1
  EI: 2
