#pragma once
// Private to the plant (src/plant/plant.cpp, src/plant/plant_exponential.cpp): the workspace of the
// exponential stepper (integrator.type: exponential, docs/fast-plant.md "Exponential stepping").
#include <Eigen/Dense>
#include <vector>

#include "flexarm/numerics/phi_functions.hpp"

namespace flexarm {

struct PlantExponential {
  // One ETD-RK4 sub-step of length h = dt / 2^j (level j): the exact propagators of the linear
  // part over h and h / 2 and the stage weights of the remainder, on the rate rows only.
  struct Level {
    Eigen::MatrixXd E, E2;      // e^{hA}, e^{hA/2}
    Eigen::MatrixXd Q;          // (h/2) phi_1(hA/2) S
    Eigen::MatrixXd F;          // [F1 F2 F3]: h (phi1 - 3 phi2 + 4 phi3) S, 2h (phi2 - 2 phi3) S, h (4 phi3 - phi2) S
    Eigen::MatrixXd F3top;      // the position rows of F3 (the error estimate)
    bool built = false;
  };
  Eigen::MatrixXd A;          // the plant linearised at rest, integration coordinates
  Eigen::MatrixXd Ap;         // its rate rows
  Eigen::MatrixXd Minv0;      // modal / prescribed: inverse of the rest mass matrix (rate block)
  Eigen::VectorXd u0;         // Minv0 e_hub (Sherman-Morrison for the state-dependent hub inertia)
  double dt = 0;              // the sample length the ladder is built for
  std::vector<PhiSet> sets;   // phi-functions at h_j = dt / 2^j (empty entries: not computed)
  std::vector<Level> levels;
  int finest = -1;            // finest level whose set came from an exponential
  int level = 0;              // current level
  int coarsest = 0;           // the coarsest level allowed (integrator.exp_max_substep)
  int calm = 0;               // consecutive samples whose error allows a coarser level
  bool configured = false;
  // workspace (integration coordinates; N vectors on the rate rows)
  Eigen::VectorXd x0, x, a, b, c, x1, tmp, xp;
  Eigen::VectorXd Nx, Na, Nb, Nc, N1, acc, z, e, stack, err;
};

}  // namespace flexarm
