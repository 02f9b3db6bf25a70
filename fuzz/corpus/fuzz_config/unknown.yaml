plnt:
  EI: 1
