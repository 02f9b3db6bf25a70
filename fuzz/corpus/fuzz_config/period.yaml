sampling:
  period: 2
simulation:
  t_end: 1
