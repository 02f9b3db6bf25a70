#pragma once
/// @file linear_arm.hpp
/// Linearisation of the arm's semi-discrete equations (beam/beam_dynamics.hpp) at rest
/// (theta = 0, w = 0, gravity off: gravity shifts the equilibrium, see gravity_load()), and the
/// arm's free-hub modes. Used at design time by the LQG (control/lqg.hpp) and by the linear
/// analysis of sampled loops (loop/linear_analysis.hpp). Not real-time (allocates).
#include <Eigen/Dense>
#include "flexarm/model/parameters.hpp"
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {

/// x' = A x + B u, y = C x with x = [theta, w(N), thd, v(N)], u = [tau, F_b],
/// y = [theta, thd, w(l), w_t(l), w'''(l)]. Second-order form: Mm qdd + D qd + K q = Bq u,
/// q = [theta, w]. D is the structural damping of the plant's extensions (plant.kelvin_voigt,
/// plant.air_damping: the node block c_kv EI S + c_a diag(q), as beam_dynamics.hpp); zero without.
struct LinearArm {
  Eigen::MatrixXd A, B, C;
  Eigen::MatrixXd Mm, D, K, Bq;  ///< mass, damping, stiffness and input matrices of the second-order form
};

LinearArm linearize_at_rest(const Model& model, const SpatialOperator<double>& op);

/// Generalised gravity load per unit g cos(theta) on q = [theta, w] (left side of Mm qdd + K q +
/// g cos(theta) G = Bq u): G = [(m/2 + M) l, 0, ..., M] plus rho A q_j on the nodes with
/// plant.distributed_gravity (beam/beam_dynamics.hpp (11)-(13)).
Eigen::VectorXd gravity_load(const Model& model, const SpatialOperator<double>& op);

/// Free-hub modes of Mm qdd + K q = 0: omega (ascending, rigid mode omega = 0 first) and the
/// shapes Phi (columns over q, the rigid mode is [1, 0, ..., 0]), mass-normalised
/// (Phi^T Mm Phi = I).
struct ArmModes {
  Eigen::VectorXd omega;  ///< [rad/s]
  Eigen::MatrixXd Phi;    ///< (N + 1) x (N + 1)
};
ArmModes free_hub_modes(const LinearArm& lin);

}  // namespace flexarm
