# Discretisation check for the nominal scenario's numbers (Table 4, lambda = 5 column):
# the same run with N = 12, 16, 20 (the default) and 28 Chebyshev nodes, and with the
# finite-difference operator at N = 40 (a second spatial method). If the inputs' peaks were a
# discretisation artefact (high, unresolved modes) they would move with N.
#   flexarm-sim sweep configs/paper/convergence.yaml -d convergence --jobs 2
base: nominal.yaml
grid:
  zip:
    discretization.method: [chebyshev, chebyshev, chebyshev, chebyshev, fd]
    discretization.nodes: [12, 16, 20, 28, 40]
