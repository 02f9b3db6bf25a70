#pragma once
// Independent reference solutions used by the tests.
#include <cmath>
#include <vector>

namespace flexarm::truth {

/// The first `count` sign changes of f on (x0, inf), scanned with `step` and refined by bisection.
template <typename F>
std::vector<double> sign_change_roots(F f, double x0, double step, int count) {
  std::vector<double> roots;
  double a = x0, fa = f(a);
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

/// Roots L = beta l of the clamped-free beam with tip mass ratio mu (docs/model-interpretation.md R1):
/// 1 + cos L cosh L + mu L (cos L sinh L - sin L cosh L) = 0, found by bisection after
/// scaling the equation by 1/cosh L (well conditioned for large L).
inline std::vector<double> clamped_tip_mass_roots(double mu, int count) {
  auto f = [mu](double L) {
    const double ch = std::cosh(L);
    return 1.0 / ch + std::cos(L) + mu * L * (std::cos(L) * std::tanh(L) - std::sin(L));
  };
  return sign_change_roots(f, 1e-3, 1e-3, count);
}

/// omega_k = L_k^2 sqrt(EI / (rho A l^4))
inline std::vector<double> clamped_tip_mass_frequencies(double rhoA, double EI, double l, double M, int count) {
  auto r = clamped_tip_mass_roots(M / (rhoA * l), count);
  for (double& L : r) L = L * L * std::sqrt(EI / (rhoA * l * l * l * l));
  return r;
}

/// Flexible-mode frequencies of the arm with the hub free (inertia I_h) and a tip mass M,
/// linearised at rest: y = xi theta + w solves the beam equation with y(0) = 0,
/// EI y''(0) = -I_h omega^2 y'(0) (hub moment balance), y''(l) = 0, EI y'''(l) = -M omega^2 y(l).
/// With y = A cos(bx) + B sin(bx) + C cosh(bx) + D sinh(bx) the 4x4 determinant in b vanishes;
/// rows are scaled by 1/cosh(bl) to stay well conditioned. The rigid mode b = 0 is skipped.
inline std::vector<double> free_hub_frequencies(double rhoA, double EI, double l, double M, double Ih, int count) {
  auto det = [&](double b) {
    const double c = std::cos(b * l), s = std::sin(b * l), th = std::tanh(b * l), sech = 1.0 / std::cosh(b * l);
    const double k = Ih * b * b * b / rhoA, m = M * b / rhoA;
    // columns A, B, C, D; rows 3 and 4 divided by cosh(bl)
    const double a[4][4] = {{1, 0, 1, 0},
                            {-1, k, 1, k},
                            {-c * sech, -s * sech, 1, th},
                            {(s + m * c) * sech, (-c + m * s) * sech, th + m, 1 + m * th}};
    // 4x4 determinant by cofactor expansion along the first row
    auto det3 = [](double m00, double m01, double m02, double m10, double m11, double m12, double m20, double m21,
                   double m22) {
      return m00 * (m11 * m22 - m12 * m21) - m01 * (m10 * m22 - m12 * m20) + m02 * (m10 * m21 - m11 * m20);
    };
    const double d0 = det3(a[1][1], a[1][2], a[1][3], a[2][1], a[2][2], a[2][3], a[3][1], a[3][2], a[3][3]);
    const double d2 = det3(a[1][0], a[1][1], a[1][3], a[2][0], a[2][1], a[2][3], a[3][0], a[3][1], a[3][3]);
    return a[0][0] * d0 + a[0][2] * d2;  // a[0][1] = a[0][3] = 0
  };
  std::vector<double> om = sign_change_roots(det, 1e-3 / l, 1e-3 / l, count);
  for (double& b : om) b = b * b * std::sqrt(EI / rhoA);
  return om;
}

}  // namespace flexarm::truth
