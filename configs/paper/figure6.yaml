# Sweep spec for the paper's Figure 6: effect of c_delta (delta1 = c_delta sqrt|e1 v1|,
# delta2 = c_delta sqrt|xi0|) on the convergence time t_c (first |e1| <= 0.05 |e1(0)|) and on
# the largest |tau| on (0, t_c), in the nominal MPOC scenario (configs/paper/nominal.yaml).
#   flexarm-sim sweep configs/paper/figure6.yaml -d figure6 --jobs 2
#   tools/plot_sweep.py figure6 figure6 -o figure6.png
# t_c is reached within milliseconds (docs/paper-reproduction.md): each case simulates 50 ms
# with an output (and metrics) spacing of 10 us, so t_c is resolved to 10 us and the peak torque
# on (0, t_c) is taken over 10 us samples (the continuous law needs no sampling period).
base: nominal.yaml
set:
  simulation.t_end: 0.05
  sampling.period: 1.0e-5
grid:
  zip:
    controller.mpoc.c_delta1: [0.1, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5]
    controller.mpoc.c_delta2: [0.1, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5]
