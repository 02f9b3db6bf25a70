inputs:
  type: multisine
  multisine:
    frequencies: [1, 2, 3.5]
