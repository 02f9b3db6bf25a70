controller:
  type: mpoc
  mpoc:
    adaptation:
      enabled: true
      lower: 0.5
loop:
  mode: continuous
