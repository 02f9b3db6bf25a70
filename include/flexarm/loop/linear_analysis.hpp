#pragma once
/// @file linear_analysis.hpp
/// Linearisation of the arm at rest (theta = 0, w = 0, no gravity: gravity only shifts the
/// equilibrium) and the stability of the PDS loop, continuous and sampled with a zero-order
/// hold. Independent of the nonlinear simulation: used to predict (and test) the sampled
/// stability limit of the paper's high-gain PDS (docs/model-interpretation.md R7, docs/pds-sampling.md).
/// Not real-time.
#include <Eigen/Dense>
#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {

/// x' = A x + B u, y = C x with x = [theta, w(N), thd, v(N)], u = [tau, F_b],
/// y = [theta, thd, w(l), w_t(l), w'''(l)].
struct LinearArm {
  Eigen::MatrixXd A, B, C;
};

LinearArm linearize_at_rest(const Model& model, const SpatialOperator<double>& op);

/// PDS output-feedback gain: u = -K y (integral term not included: ki = 0).
Eigen::MatrixXd pds_output_gain(const PdsSettings& g);

/// Largest real part of the continuous closed loop A - B K C.
double pds_continuous_abscissa(const LinearArm& lin, const PdsSettings& g);

/// Spectral radius of the sampled closed loop Phi - Gamma K C with a zero-order hold of period T.
double pds_sampled_spectral_radius(const LinearArm& lin, const PdsSettings& g, double T);

}  // namespace flexarm
