# Sweep spec for the paper's Figure 8: tracking error and endpoint deflection against the
# parametric uncertainty percentage, with adaptation on (configs/paper/uncertainty.yaml: the
# controller's and observer's rho_A, EI, tip_mass and hub_inertia are uncertainty.percent
# above the plant's; s_hat adapts inside Q = [0.5, 1.5] x nominal).
#   flexarm-sim sweep configs/paper/figure8.yaml -d figure8 --jobs 2
#   tools/plot_sweep.py figure8 figure8 -o figure8.png
# The paper does not list its percentages; 0, 5, 10, 20 and 30 % are used here. 5 s per case.
base: uncertainty.yaml
grid:
  cartesian:
    uncertainty.percent: [0, 5, 10, 20, 30]
