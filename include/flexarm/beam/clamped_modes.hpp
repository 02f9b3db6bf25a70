#pragma once
/// @file clamped_modes.hpp
/// The clamped modes of the beam's discrete operator, shared by the modal observer
/// (observer/modal_observer.hpp) and the modal plant (plant.model: modal, docs/fast-plant.md):
/// one computation in long double, so that the plant and the observer use the same shapes.
#include <Eigen/Dense>

#include "flexarm/beam/beam_dynamics.hpp"

namespace flexarm {

namespace detail {
/// The clamped modes of K phi = omega^2 diag(mu) phi in long double (clamped_modes below):
/// Phi (columns mass-normalised, phi(l) > 0, ascending omega), omega and max |Im lambda| / |lambda|.
/// Compiled once (src/beam/clamped_modes.cpp) for every Scalar and size. Throws
/// std::runtime_error when the spectrum is not real and positive. Not RT.
void clamped_modes_ld(const MatLD& K, const VecLD& mu, MatLD& Phi, VecLD& omega, LD& imag_ratio);
}  // namespace detail

/// All N clamped modes of the beam's discrete operator, EI S phi = omega^2 diag(mu) phi, in long
/// double (file comment above): Phi (N x N, columns mass-normalised, phi(l) > 0, ascending
/// omega), omega [rad/s] and max |Im lambda| / |lambda|. Shared by the modal observer and the
/// modal plant (plant.model: modal). Allocates, O(N^3); throws std::runtime_error when the
/// clamped spectrum is not real and positive. Not RT.
template <typename Scalar, int N>
void clamped_modes(const BeamDynamics<Scalar, N>& beam, typename BeamDynamics<Scalar, N>::DofMatrix& Phi_all,
                   typename BeamDynamics<Scalar, N>::DofVector& omega_all, Scalar& imag_ratio_out) {
  using detail::LD;
  detail::MatLD Phi;
  detail::VecLD omega;
  LD imag_ratio = 0;
  detail::clamped_modes_ld(LD(beam.model().EI()) * beam.op().stiffness.template cast<LD>(),
                           beam.node_masses().template cast<LD>(), Phi, omega, imag_ratio);
  Phi_all = Phi.template cast<Scalar>();
  omega_all = omega.template cast<Scalar>();
  imag_ratio_out = Scalar(imag_ratio);
}

// compiled once at run-time size (src/beam/clamped_modes.cpp), as BeamDynamics<double>
extern template void clamped_modes<double, Eigen::Dynamic>(const BeamDynamics<double, Eigen::Dynamic>&,
                                                           BeamDynamics<double, Eigen::Dynamic>::DofMatrix&,
                                                           BeamDynamics<double, Eigen::Dynamic>::DofVector&, double&);

}  // namespace flexarm
