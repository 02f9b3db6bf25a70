// The implicit (backward-Euler) sampled MPOC (include/flexarm/control/mpoc.hpp, docs/mpoc-implicit.md):
// the implicit boundary layer is the resolvent of the saturation (a contraction for every gain),
// and the per-sample law tends to the continuous law (law()) as the period T goes to zero.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "flexarm/control/mpoc.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"

using namespace flexarm;

// Property test over random gains g (1e-6 .. 1e6), errors e and layer widths zeta (zeta = 0
// included): the implicit map x(e) solves x = e - step sat(x / zeta) (the set-valued sign for
// zeta = 0) to round-off, never grows (|x| <= |e|), is non-expansive (|x(e) - x(e')| <= |e - e'|)
// and inside the layer is x = e / (1 + g), g = step / zeta, where the explicit map (1 - g) e
// expands for every g > 2.
TEST(ImplicitLayer, IsAContractionForAnyGain) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> lg(-6.0, 6.0), ue(-10.0, 10.0), uz(0.0, 1.0), u01(0.0, 1.0);
  int inside = 0, outside = 0, sign_cases = 0;
  for (int n = 0; n < 20000; ++n) {
    const double g = std::pow(10.0, lg(rng));
    const double zeta = u01(rng) < 0.1 ? 0.0 : uz(rng);
    const double step = zeta > 0 ? g * zeta : g * 1e-2;
    const double e = u01(rng) < 0.5 ? ue(rng) : ue(rng) * 1e-3;
    const double e2 = e + ue(rng) * (u01(rng) < 0.5 ? 1.0 : 1e-3);
    const double x = implicit_layer(e, step, zeta), x2 = implicit_layer(e2, step, zeta);
    const double tol = 1e-12 * (std::abs(e) + step + 1e-300);
    ASSERT_LE(std::abs(x), std::abs(e) * (1 + 1e-15)) << "g " << g << " e " << e << " zeta " << zeta;
    ASSERT_LE(std::abs(x - x2), std::abs(e - e2) * (1 + 1e-12) + 1e-15) << "g " << g << " zeta " << zeta;
    if (zeta > 0) {
      const double sat = std::abs(x) > zeta ? (x > 0 ? 1.0 : -1.0) : x / zeta;
      ASSERT_NEAR(x + step * sat, e, tol) << "g " << g << " e " << e << " zeta " << zeta;
      if (std::abs(x) < zeta) {
        ASSERT_NEAR(x, e / (1 + g), 1e-14 * std::abs(e) + 1e-300);
        ++inside;
      } else {
        ++outside;
      }
    } else {
      ++sign_cases;
      if (x == 0) ASSERT_LE(std::abs(e), step * (1 + 1e-15));                       // 0 in e - step Sgn(0)
      else ASSERT_NEAR(x + step * (x > 0 ? 1.0 : -1.0), e, tol);                   // x = e - step sgn(x)
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);
  EXPECT_GT(sign_cases, 500);
  // step 0 (no gain) is the identity; the explicit map of the same gain expands for g > 2
  EXPECT_EQ(implicit_layer(0.3, 0.0, 0.05), 0.3);
  const double g = 18.0, zeta = 0.05, e = 0.01;
  EXPECT_GT(std::abs((1 - g) * e), std::abs(e));
  EXPECT_LT(std::abs(implicit_layer(e, g * zeta, zeta)), std::abs(e) / 10);
}

namespace {
struct Beam {
  Eigen::VectorXd w, v;
};
// a deflected, moving beam state (tip deflection a, tip rate b)
Beam beam_state(const SpatialOperator<double>& op, double a, double b) {
  const Eigen::ArrayXd x = op.xi.array() / op.length;
  Beam s;
  s.w = (a * (0.5 * x.square() * (3 - x) - 0.1 * x.square() * (1 - x) * (2 - x))).matrix();
  s.v = (b * (0.5 * x.square() * (3 - x) + 0.2 * x.cube() * (1 - x))).matrix();
  return s;
}
}  // namespace

// As T -> 0 the implicit per-sample law (no gain bounds, no filter, no root damping) is the
// continuous law: for states inside and outside both layers, |u_T - u_cont| falls linearly with T
// over three periods (1e-6, 1e-7, 1e-8 s: the Table 2 gains reach 1e5-1e6 here, so T K / zeta
// is small only below 1e-6 s) and is below 1e-3 of |u_cont| at 1e-8 s.
TEST(ImplicitLaw, TendsToTheContinuousLawAsTheSamplePeriodVanishes) {
  const Model model;
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 16);
  MpocSettings s;
  s.discretization = MpocDiscretization::Implicit;
  s.reach_min1 = s.reach_min2 = s.reach_max1 = s.reach_max2 = 0;
  s.layer_gain_max = 0;
  s.equivalent_bandwidth = 0;
  s.root_damping = 0;
  MpocController<double> ctl(model, op);
  ctl.configure(s, 1e-3);
  const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
  struct Case {
    double theta, thd, a, b;
  };
  // e1 = thd - rd + 5 (theta - r) and e2 = w_t(l) + 5 w(l) inside and outside the 0.05 layers
  const Case cases[] = {{0.3, 0.7, 0.002, -0.02}, {0.3, -0.15, 1e-3, -4.9e-3}, {0.1, 2.0, -0.01, 0.3}, {0.5, -0.8, 0.004, 0.01}};
  int checked = 0;
  for (const Case& c : cases) {
    const Beam x = beam_state(op, c.a, c.b);
    const ReferenceSample r = ref.evaluate(0.4);
    const BeamKinematics<double> k = ctl.kinematics(c.theta, c.thd, x.w, x.v, 0.0);
    const double bend = op.bending_integral(x.w);
    const MpocOutput cont = ctl.law(k, ctl.nominal(), r, bend);
    double err[3];
    const double Ts[3] = {1e-6, 1e-7, 1e-8};
    for (int i = 0; i < 3; ++i) {
      const MpocOutput o = ctl.law_implicit(k, ctl.nominal(), r, bend, Ts[i], k.hub, ctl.hub_term(x.v));
      err[i] = std::hypot(o.tau - cont.tau, o.F_b - cont.F_b);
      EXPECT_NEAR(o.e1, cont.e1, 1e-12);
      EXPECT_NEAR(o.e2, cont.e2, 1e-12);
    }
    const double scale = std::hypot(cont.tau, cont.F_b);
    std::printf("e1 %.3g e2 %.3g |u| %.4g: |u_T - u| = %.3g, %.3g, %.3g at T = 1e-6, 1e-7, 1e-8\n", cont.e1, cont.e2, scale,
                err[0], err[1], err[2]);
    EXPECT_LT(err[2], 1e-3 * scale);
    // first order: a factor ~10 per decade (allow 5) until the round-off floor (1e-9 |u|)
    if (err[0] > 1e-9 * scale) {
      EXPECT_LT(err[1], std::max(err[0] / 5, 1e-9 * scale));
      EXPECT_LT(err[2], std::max(err[1] / 5, 1e-9 * scale));
      ++checked;
    }
  }
  EXPECT_GE(checked, 2);
}

// The sampled layer (controller.mpoc.layer_gain_max, docs/mpoc-implicit.md "The sampled layer
// gain"): for random reaching steps T K and errors, the widened map still solves its backward-Euler
// equation with width max(zeta, T K / g_max), never grows, and inside the layer contracts by
// exactly 1 / (1 + g) with g = T K / width <= g_max; a step below g_max zeta keeps the Table 2
// layer (x = e / (1 + T K / zeta)); g_max = 0 is the unbounded map.
TEST(ImplicitLaw, SampledLayerBoundsThePerSampleGain) {
  const Model model;
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 8);
  MpocSettings s;
  s.discretization = MpocDiscretization::Implicit;
  s.layer_gain_max = 0.5;
  MpocController<double> ctl(model, op);
  ctl.configure(s, 1e-3);
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> lg(-4.0, 3.0), ue(-1.0, 1.0);
  const double zeta = 0.05, gmax = 0.5;
  int inside = 0, widened = 0;
  for (int n = 0; n < 5000; ++n) {
    const double step = std::pow(10.0, lg(rng)), e = ue(rng) * (n % 2 ? 1.0 : 1e-2);
    const double width = ctl.sampled_layer(zeta, step);
    ASSERT_DOUBLE_EQ(width, std::max(zeta, step / gmax));
    const double x = implicit_layer(e, step, width);
    ASSERT_LE(std::abs(x), std::abs(e));
    const double sat = std::abs(x) > width ? (x > 0 ? 1.0 : -1.0) : x / width;
    ASSERT_NEAR(x + step * sat, e, 1e-12 * (std::abs(e) + step));
    if (std::abs(x) < width) {
      const double g = step / width;
      ASSERT_LE(g, gmax * (1 + 1e-12));
      ASSERT_NEAR(x, e / (1 + g), 1e-14);
      ++inside;
      if (width > zeta) ++widened;
    }
  }
  EXPECT_GT(inside, 500);
  EXPECT_GT(widened, 200);
  // a deadbeat-like Table 2 gain (g = 15 at T = 1 ms, K = 750, zeta = 0.05) is limited to g_max
  EXPECT_NEAR(implicit_layer(0.01, 0.75, ctl.sampled_layer(zeta, 0.75)), 0.01 / 1.5, 1e-15);
  EXPECT_NEAR(implicit_layer(0.01, 0.75, zeta), 0.01 / 16, 1e-15);
  s.layer_gain_max = 0;
  ctl.configure(s, 1e-3);
  EXPECT_EQ(ctl.sampled_layer(zeta, 0.75), zeta);
}
