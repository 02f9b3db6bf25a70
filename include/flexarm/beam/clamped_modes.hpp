#pragma once
/// @file clamped_modes.hpp
/// The clamped modes of the beam's discrete operator, shared by the modal observer
/// (observer/modal_observer.hpp) and the modal plant (plant.model: modal, docs/fast-plant.md):
/// one computation in long double, so that the plant and the observer use the same shapes.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "flexarm/beam/beam_dynamics.hpp"
#include "flexarm/numerics/eigen_decomposition.hpp"

namespace flexarm {

/// All N clamped modes of the beam's discrete operator, EI S phi = omega^2 diag(mu) phi, in long
/// double (file comment above): Phi (N x N, columns mass-normalised, phi(l) > 0, ascending
/// omega), omega [rad/s] and max |Im lambda| / |lambda|. Shared by the modal observer and the
/// modal plant (plant.model: modal). Allocates, O(N^3); throws std::runtime_error when the
/// clamped spectrum is not real and positive. Not RT.
template <typename Scalar, int N>
void clamped_modes(const BeamDynamics<Scalar, N>& beam, typename BeamDynamics<Scalar, N>::DofMatrix& Phi_all,
                   typename BeamDynamics<Scalar, N>::DofVector& omega_all, Scalar& imag_ratio_out) {
    using LD = long double;
    using MatLD = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
    using VecLD = Eigen::Matrix<LD, Eigen::Dynamic, 1>;
    const int n = beam.dofs();
    const MatLD K = LD(beam.model().EI()) * beam.op().stiffness.template cast<LD>();
    const VecLD mu = beam.node_masses().template cast<LD>();
    if (!(mu.minCoeff() > 0)) throw std::runtime_error("clamped modes: node masses must be positive");
    const MatLD A = K.fullPivLu().solve(MatLD(mu.asDiagonal()));  // eigenvalues 1/omega^2
    const EigenDecomposition<LD> es = eigen_decompose(A, true);
    if (!es.ok) throw std::runtime_error("clamped modes: eigenvalue computation failed");
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    const auto& ev = es.values;
    const auto& vecs = es.vectors;
    std::sort(order.begin(), order.end(), [&](int a, int c) { return ev(a).real() > ev(c).real(); });
    Phi_all.resize(n, n);
    omega_all.resize(n);
    LD imag_ratio = 0;
    for (int k = 0; k < n; ++k) {
      const int i = order[k];
      const LD lam = ev(i).real();
      if (!(lam > 0)) throw std::runtime_error("clamped modes: clamped spectrum not positive");
      imag_ratio = std::max(imag_ratio, std::abs(ev(i).imag()) / std::abs(ev(i)));
      VecLD phi = vecs.col(i).real();
      const LD norm2 = phi.dot(mu.cwiseProduct(phi));
      if (!(norm2 > 0)) throw std::runtime_error("clamped modes: degenerate mode shape");
      phi /= std::sqrt(norm2);
      Eigen::Index jmax = 0;
      phi.cwiseAbs().maxCoeff(&jmax);
      const LD sgn_ref = std::abs(phi(n - 1)) > LD(1e-6) * std::abs(phi(jmax)) ? phi(n - 1) : phi(jmax);
      if (sgn_ref < 0) phi = -phi;
      Phi_all.col(k) = phi.template cast<Scalar>();
      omega_all(k) = Scalar(LD(1) / std::sqrt(lam));
    }
    imag_ratio_out = Scalar(imag_ratio);
}

}  // namespace flexarm
