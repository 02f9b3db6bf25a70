#pragma once
// Independent reference solutions used by the tests.
#include <cmath>
#include <vector>

namespace flexarm::truth {

/// Roots L = beta l of the clamped-free beam with tip mass ratio mu (notes section 1):
/// 1 + cos L cosh L + mu L (cos L sinh L - sin L cosh L) = 0, found by bisection after
/// scaling the equation by 1/cosh L (well conditioned for large L).
inline std::vector<double> clamped_tip_mass_roots(double mu, int count) {
  auto f = [mu](double L) {
    const double ch = std::cosh(L);
    return 1.0 / ch + std::cos(L) + mu * L * (std::cos(L) * std::tanh(L) - std::sin(L));
  };
  std::vector<double> roots;
  const double step = 1e-3;
  double a = 1e-3, fa = f(a);
  while ((int)roots.size() < count) {
    const double b = a + step, fb = f(b);
    if (fa == 0 || fa * fb < 0) {
      double lo = a, hi = b, flo = fa;
      for (int i = 0; i < 200; ++i) {
        const double m = 0.5 * (lo + hi), fm = f(m);
        if ((flo < 0) == (fm < 0)) {
          lo = m;
          flo = fm;
        } else {
          hi = m;
        }
      }
      roots.push_back(0.5 * (lo + hi));
    }
    a = b;
    fa = fb;
  }
  return roots;
}

/// omega_k = L_k^2 sqrt(EI / (rho A l^4))
inline std::vector<double> clamped_tip_mass_frequencies(double rhoA, double EI, double l, double M, int count) {
  auto r = clamped_tip_mass_roots(M / (rhoA * l), count);
  for (double& L : r) L = L * L * std::sqrt(EI / (rhoA * l * l * l * l));
  return r;
}

}  // namespace flexarm::truth
