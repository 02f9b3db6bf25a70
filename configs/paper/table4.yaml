# Sweep spec for the paper's Table 4 (ATEM / MIM of the nominal MPOC scenario against the
# controller gains), docs/sweeps.md:
#   flexarm-sim sweep configs/paper/table4.yaml -d table4 --jobs 2
# Eight cases (one per table column), zipped: lambda_theta = lambda_omega in {3, 4, 5, 6} with
# c_f = 0.05 (cases 0-3), then c_f in {0.03, 0.04, 0.05, 0.06} with lambda = 5 (cases 4-7).
# Cases 2 and 6 are the same column (lambda = 5, c_f = 0.05, the nominal run) as in the paper.
# Each case simulates 5 s of the continuous loop (about a minute of wall time).
base: nominal.yaml
grid:
  zip:
    controller.mpoc.lambda_theta: [3, 4, 5, 6, 5, 5, 5, 5]
    controller.mpoc.lambda_omega: [3, 4, 5, 6, 5, 5, 5, 5]
    controller.mpoc.c_f: [0.05, 0.05, 0.05, 0.05, 0.03, 0.04, 0.05, 0.06]
