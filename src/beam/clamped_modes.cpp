// The clamped modes in long double, compiled once for every Scalar and size, and clamped_modes at
// run-time size (beam/clamped_modes.hpp).
#include "flexarm/beam/clamped_modes.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "flexarm/numerics/eigen_decomposition.hpp"

namespace flexarm {
namespace detail {

void clamped_modes_ld(const MatLD& K, const VecLD& mu, MatLD& Phi_all, VecLD& omega_all, LD& imag_ratio_out) {
  const int n = static_cast<int>(mu.size());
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
    Phi_all.col(k) = phi;
    omega_all(k) = LD(1) / std::sqrt(lam);
  }
  imag_ratio_out = imag_ratio;
}

}  // namespace detail

template void clamped_modes<double, Eigen::Dynamic>(const BeamDynamics<double, Eigen::Dynamic>&,
                                                    BeamDynamics<double, Eigen::Dynamic>::DofMatrix&,
                                                    BeamDynamics<double, Eigen::Dynamic>::DofVector&, double&);

}  // namespace flexarm
