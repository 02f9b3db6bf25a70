#define EIGEN_RUNTIME_NO_MALLOC
// Allocation guard for SensorModel::measure. EIGEN_RUNTIME_NO_MALLOC must come before any Eigen
// include (hence the first line). Eigen reports a forbidden heap allocation through
// eigen_assert, which is compiled out under NDEBUG (Release); this file therefore defines
// eigen_assert itself, to count failures instead of aborting. Limits of the guard:
//  - it sees only Eigen's own allocations (aligned_malloc & co.), not operator new elsewhere
//    (std::string, std::vector, ...); a global operator new counter would affect the whole
//    test binary, so it is not used;
//  - Eigen's inline functions are compiled with the check only in this translation unit, but
//    their out-of-line copies are weak symbols shared with every other object of the test
//    binary and the linker keeps one of them, usually an unchecked one. The guarded calls are
//    therefore made through wrappers marked __attribute__((flatten)) (GCC, Clang), which inline
//    the whole call tree, Eigen's allocation path included, with this file's definitions. The
//    sanity test SensorRealTime.GuardDetectsAnEigenAllocation shows the guard is live.
#include <cstdio>
namespace sensor_test {
inline int eigen_assert_failures = 0;
}
#define eigen_assert(x)                                            \
  do {                                                             \
    if (!static_cast<bool>(x)) ++::sensor_test::eigen_assert_failures; \
  } while (false)

// Sensor model and off-grid evaluation against independent truth: exact polynomial calculus,
// the static cantilever, the clamped tip-mass mode shape, and noise statistics.
#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <limits>
#include <string>
#include <vector>

#include "analytic.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"
#include "flexarm/plant/plant.hpp"
#include "flexarm/loop/plant_sensing.hpp"
#include "flexarm/sensors/measurement.hpp"
#include "flexarm/sensors/sensor_model.hpp"

using namespace flexarm;

#if defined(__GNUC__) || defined(__clang__)
#define SENSOR_TEST_FLATTEN __attribute__((flatten, noinline))
#define SENSOR_TEST_GUARD_RELIABLE 1
#else
#define SENSOR_TEST_FLATTEN
#define SENSOR_TEST_GUARD_RELIABLE 0
#endif

namespace {
// Guarded call sites (see the top of the file).
SENSOR_TEST_FLATTEN double heap_allocating_sum(int n) {
  Eigen::VectorXd heap = Eigen::VectorXd::Constant(n, 1.0);
  return heap.sum();
}
SENSOR_TEST_FLATTEN Measurement guarded_measure(SensorModel& sm, double th, double thd, const Eigen::VectorXd& w,
                                                const Eigen::VectorXd& v) {
  return sm.measure(th, thd, w, v);
}
SENSOR_TEST_FLATTEN Measurement guarded_measure_refs(SensorModel& sm, const Plant& p) {
  return sm.measure(0.0, 0.0, p.w(), p.w_t());
}
SENSOR_TEST_FLATTEN Measurement guarded_measure_plant(SensorModel& sm, const Plant& p) { return measure(sm, p); }

const double kRhoA = 2.34, kEI = 4.5e3, kM = 2.0;

// w = xi^4 - 4 l xi^3 + 6 l^2 xi^2 (uniform-load shape): w(0) = w'(0) = 0, w''(l) = 0.
double quartic(double x, double l, int k) {
  switch (k) {
    case 0: return x * x * x * x - 4 * l * x * x * x + 6 * l * l * x * x;
    case 1: return 4 * x * x * x - 12 * l * x * x + 12 * l * l * x;
    case 2: return 12 * x * x - 24 * l * x + 12 * l * l;
    case 3: return 24 * x - 24 * l;
    default: return 24;
  }
}
// max |w^(k)| over [0, l], the scale of the relative errors
double quartic_scale(double l, int k) {
  const double s[5] = {3 * l * l * l * l, 4 * l * l * l, 12 * l * l, 24 * l, 24};
  return s[k];
}

// Static cantilever under a tip force F: w = F/(6 EI) (3 l xi^2 - xi^3), w'''(l) = -F/EI.
double cantilever(double x, double l, double F) { return F / (6 * kEI) * (3 * l * x * x - x * x * x); }

// Clamped beam mode shape phi = cosh bx - cos bx - sig (sinh bx - sin bx), sig chosen so that
// phi''(l) = 0; phi(0) = phi'(0) = 0. With b = L/l from the tip-mass characteristic equation it is
// the k-th clamped mode of the arm with payload (EI phi'''(l) = -M omega^2 phi(l)).
struct ModeShape {
  double b, sig;
  ModeShape(double L, double l) : b(L / l) {
    sig = (std::cosh(L) + std::cos(L)) / (std::sinh(L) + std::sin(L));
  }
  double operator()(double x, int k) const {
    const double y = b * x, ch = std::cosh(y), c = std::cos(y), sh = std::sinh(y), s = std::sin(y);
    switch (k) {
      case 0: return ch - c - sig * (sh - s);
      case 1: return b * (sh + s - sig * (ch - c));
      case 2: return b * b * (ch + c - sig * (sh + s));
      case 3: return b * b * b * (sh - s - sig * (ch + c));
      default: return b * b * b * b * (ch - c - sig * (sh - s));
    }
  }
};

template <typename F>
Eigen::VectorXd nodal(const SpatialOperator<double>& op, F f) {
  Eigen::VectorXd w(op.dofs());
  for (int j = 0; j < op.dofs(); ++j) w(j) = f(op.xi(j));
  return w;
}

// the enums of sensors.w3 and sensors.type from their words, through the loader (as a file would)
W3Source w3_source(const std::string& word) {
  SimulationConfig c;
  set_config_value(c, "sensors.w3", word);
  return c.sensors.w3;
}
SensorType sensor_type(const std::string& word) {
  SimulationConfig c;
  set_config_value(c, "sensors.type", word);
  return c.sensors.type;
}

double w3_estimate(const SpatialOperator<double>& op, const Eigen::VectorXd& w, const std::string& mode, double spacing) {
  SensorSettings s;
  s.w3 = w3_source(mode);
  s.gauge_spacing = s.difference_spacing = spacing;
  SensorModel sm;
  sm.configure(op, s);
  return sm.measure(0.0, 0.0, w, Eigen::VectorXd::Zero(op.dofs())).w3_tip;
}

std::string what_of(const SpatialOperator<double>& op, const SensorSettings& s) {
  try {
    SensorModel sm;
    sm.configure(op, s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// Evaluation anywhere on the beam
// ---------------------------------------------------------------------------------------------

// The reconstruction reproduces the admissible quartic exactly; what is left is round-off in
// the row entries (they grow like N^(2k)), the same as in the operator's own D[k] (docs/sensors.md).
template <typename S>
void check_quartic(const std::vector<int>& sizes, int kmax, double tol, double tol4) {
  for (double l : {1.0, 0.7}) {
    for (int n : sizes) {
      const ChebyshevOperator<S> op(l, n);
      Eigen::Matrix<S, Eigen::Dynamic, 1> w(n);
      const S L = static_cast<S>(l);
      for (int j = 0; j < n; ++j) {  // nodal values in S
        const S x = op.xi(j);
        w(j) = x * x * x * x - 4 * L * x * x * x + 6 * L * L * x * x;
      }
      for (double f : {0.0, 0.0137, 0.2, 0.333, 0.5, 0.71, 0.9, 0.95, 0.999, 1.0}) {
        const double x = f * l;
        for (int k = 0; k <= kmax; ++k) {
          const double got = static_cast<double>(op.evaluation_row(x, k).dot(w));
          EXPECT_NEAR(got, quartic(x, l, k), (k == 4 ? tol4 : tol) * quartic_scale(l, k))
              << "l=" << l << " N=" << n << " xi=" << x << " k=" << k;
        }
      }
    }
  }
}

TEST(EvaluationRow, ChebyshevReproducesAdmissibleQuarticOffGrid) {
  // long double: exact to 1e-9 for every derivative
  check_quartic<long double>({4, 8, 12, 16, 20, 24}, 4, 1e-9, 1e-9);
  // double, up to the default N = 20: w..w''' to 1e-9, w'''' to 1e-6 (measured 8e-8 at N = 20)
  check_quartic<double>({4, 8, 12, 16, 20}, 4, 1e-9, 1e-6);
  // double, N = 40: w, w', w'' to 1e-9
  check_quartic<double>({40}, 2, 1e-9, 0.0);
}

TEST(EvaluationRow, ChebyshevOffGridAsAccurateAsOnTheNodes) {
  const double l = 1.0;
  for (int n : {8, 20, 32}) {
    const ChebyshevOperator<double> op(l, n);
    const Eigen::VectorXd w = nodal(op, [&](double x) { return quartic(x, l, 0); });
    for (int k = 0; k <= 4; ++k) {
      double e_nodes = 0, e_off = 0;
      const Eigen::VectorXd dk = op.D[k] * w;
      for (int j = 0; j <= n; ++j) e_nodes = std::max(e_nodes, std::abs(dk(j) - quartic(op.xi_all(j), l, k)));
      for (int i = 0; i <= 200; ++i) {
        const double x = l * i / 200.0;
        e_off = std::max(e_off, std::abs(op.evaluation_row(x, k).dot(w) - quartic(x, l, k)));
      }
      EXPECT_LE(e_off, 10 * e_nodes + 1e-13 * quartic_scale(l, k)) << "N=" << n << " k=" << k;
    }
  }
}

TEST(EvaluationRow, ChebyshevExactToDegreeNPlus2) {
  // p = xi^2 (xi^N - c), c chosen so that p''(l) = 0: degree N + 2, p(0) = p'(0) = 0.
  const double l = 1.0;
  const int n = 12;
  const ChebyshevOperator<double> op(l, n);
  const double c = (n + 2) * (n + 1) * std::pow(l, n) / 2.0;
  auto p = [&](double x, int k) {
    // derivatives of x^(n+2) - c x^2
    auto mono = [](double xx, int m, int kk) {  // d^kk/dx^kk x^m
      double f = 1;
      for (int i = 0; i < kk; ++i) f *= (m - i);
      return m - kk < 0 ? 0.0 : f * std::pow(xx, m - kk);
    };
    return mono(x, n + 2, k) - c * mono(x, 2, k);
  };
  const Eigen::VectorXd w = nodal(op, [&](double x) { return p(x, 0); });
  for (double x : {0.05, 0.31, 0.62, 0.97, 1.0})
    for (int k = 0; k <= 4; ++k) {
      const double scale = std::abs(p(l, k)) + std::abs(c * (k <= 2 ? 2.0 : 0.0));
      EXPECT_NEAR(op.evaluation_row(x, k).dot(w), p(x, k), 1e-9 * scale) << "xi=" << x << " k=" << k;
    }
}

TEST(EvaluationRow, MatchesDerivativeMatricesOnTheNodes) {
  const ChebyshevOperator<double> cheb(1.0, 20);
  const FiniteDifferenceOperator<double> fd(1.0, 32);
  for (int k = 0; k <= 4; ++k) {
    for (int j = 0; j <= 20; ++j)
      EXPECT_LE((cheb.evaluation_row(cheb.xi_all(j), k) - cheb.D[k].row(j)).cwiseAbs().maxCoeff(),
                1e-9 * std::max(1.0, cheb.D[k].row(j).cwiseAbs().maxCoeff()))
          << "chebyshev k=" << k << " node " << j;
    for (int j = 0; j <= 32; ++j)
      EXPECT_LE((fd.evaluation_row(fd.xi_all(j), k) - fd.D[k].row(j)).cwiseAbs().maxCoeff(),
                1e-12 * std::max(1.0, fd.D[k].row(j).cwiseAbs().maxCoeff()))
          << "fd k=" << k << " node " << j;
  }
}

TEST(EvaluationRow, FiniteDifferenceErrorDecreasesWithRefinement) {
  const double l = 1.0;
  const std::vector<double> pts = {0.0137, 0.2, 0.333, 0.5, 0.71, 0.9, 0.95, 0.999};
  for (int k = 0; k <= 3; ++k) {
    double prev = 1e300, first = 0;
    std::printf("[ fd eval ] k=%d max rel error:", k);
    for (int n : {16, 32, 64, 128, 256}) {
      const FiniteDifferenceOperator<double> op(l, n);
      const Eigen::VectorXd w = nodal(op, [&](double x) { return quartic(x, l, 0); });
      double err = 0;
      for (double x : pts) err = std::max(err, std::abs(op.evaluation_row(x, k).dot(w) - quartic(x, l, k)));
      err /= quartic_scale(l, k);
      std::printf(" N=%d %.2e", n, err);
      EXPECT_LT(err, prev) << "k=" << k << " N=" << n;
      if (n == 16) first = err;
      prev = err;
    }
    std::printf("\n");
    EXPECT_LT(prev, first / 20) << "k=" << k;  // N = 16 -> 256
    EXPECT_LT(prev, 0.002) << "k=" << k;
  }
}

TEST(EvaluationRow, RejectsBadArguments) {
  const ChebyshevOperator<double> cheb(1.0, 8);
  const FiniteDifferenceOperator<double> fd(1.0, 8);
  for (double x : {-1e-9, 1.0 + 1e-9, std::nan("")}) {
    EXPECT_THROW(cheb.evaluation_row(x, 0), std::invalid_argument);
    EXPECT_THROW(fd.evaluation_row(x, 0), std::invalid_argument);
  }
  for (int k : {-1, 5}) {
    EXPECT_THROW(cheb.evaluation_row(0.5, k), std::invalid_argument);
    EXPECT_THROW(fd.evaluation_row(0.5, k), std::invalid_argument);
  }
  EXPECT_NO_THROW(cheb.evaluation_row(0.0, 4));
  EXPECT_NO_THROW(fd.evaluation_row(1.0, 4));
}

// ---------------------------------------------------------------------------------------------
// w'''(l): exact, strain gauges, backward difference
// ---------------------------------------------------------------------------------------------

TEST(SensorW3, EstimatorsExactOnStaticCantilever) {
  // w'' is linear and w cubic: both difference quotients are exact for any spacing.
  const double l = 1.0, F = 100.0, exact = -F / kEI;
  const ChebyshevOperator<double> op(l, 20);
  const Eigen::VectorXd w = nodal(op, [&](double x) { return cantilever(x, l, F); });
  EXPECT_NEAR(op.tip_third_derivative(w), exact, 1e-8 * std::abs(exact));
  EXPECT_NEAR(w3_estimate(op, w, "exact", 0.05), exact, 1e-8 * std::abs(exact));
  for (double dl : {0.02, 0.05, 0.1, 0.25, 0.5, 0.9})
    EXPECT_NEAR(w3_estimate(op, w, "strain_gauge", dl), exact, 1e-8 * std::abs(exact)) << "dl=" << dl;
  for (double d : {0.02, 0.05, 0.1, 0.2, 0.3})
    EXPECT_NEAR(w3_estimate(op, w, "backward_difference", d), exact, 1e-8 * std::abs(exact)) << "d=" << d;
}

TEST(SensorW3, EstimatorsConvergeLinearlyOnTipMassModeShapes) {
  // Clamped tip-mass modes of the paper's arm (mu = M / (rho A l)). Leading errors:
  // strain gauge -dl/2 w''''(l), backward difference -3d/2 w''''(l); for a tip-mass mode
  // w''''(l) / w'''(l) = -rho A / M, i.e. relative errors ~ +dl rho A/(2M) and +3 d rho A/(2M).
  const double l = 1.0;
  const auto roots = truth::clamped_tip_mass_roots(kM / (kRhoA * l), 2);
  const ChebyshevOperator<double> op(l, 20);
  const double c1 = kRhoA / (2 * kM);
  for (int mode = 0; mode < 2; ++mode) {
    const ModeShape phi(roots[mode], l);
    const Eigen::VectorXd w = nodal(op, [&](double x) { return phi(x, 0); });
    const double exact = phi(l, 3);
    ASSERT_NEAR(-phi(l, 4) / exact, kRhoA / kM, 1e-6);  // it is the tip-mass mode
    EXPECT_NEAR(op.tip_third_derivative(w), exact, 1e-9 * std::abs(exact));
    EXPECT_NEAR(w3_estimate(op, w, "exact", 0.05), exact, 1e-9 * std::abs(exact));
    for (const char* est : {"strain_gauge", "backward_difference"}) {
      const bool gauge = std::string(est) == "strain_gauge";
      std::printf("[ w3 ] mode %d %-19s rel. error:", mode + 1, est);
      double prev = 0;
      for (double h : {0.1, 0.05, 0.025, 0.0125, 0.00625}) {
        const double err = (w3_estimate(op, w, est, h) - exact) / exact;
        std::printf("  h=%.5g %+.3e", h, err);
        const double asym = gauge ? c1 : 3 * c1;
        if (mode == 0) {
          // mode 1 is in the asymptotic range from h = 0.1 on: O(h), halving h halves the error
          EXPECT_NEAR(err / h, asym, 0.15 * asym) << est << " h=" << h;
          if (prev != 0) {
            EXPECT_NEAR(prev / err, 2.0, 0.15) << est << " h=" << h;
          }
        } else if (h < 0.01) {
          // mode 2 (b l ~ 4) only from h ~ 0.01 on
          EXPECT_NEAR(err / h, asym, 0.2 * asym) << est << " h=" << h;
          EXPECT_NEAR(prev / err, 2.0, 0.3) << est << " h=" << h;
        }
        prev = err;
      }
      std::printf("\n");
    }
  }
}

TEST(SensorW3, FiniteDifferenceOperatorEstimatorsOnCantilever) {
  // FD: the curvature of a cubic is exact on the nodes (kappa_N = 0 too) and linear, so the
  // strain gauges are exact up to round-off; the positions between nodes are interpolated
  // linearly (O(h^2) / d^3), so the backward difference converges with refinement.
  const double l = 1.0, F = 100.0, exact = -F / kEI;
  double prev_b = 1e300;
  for (int n : {32, 64, 128, 256}) {
    const FiniteDifferenceOperator<double> op(l, n);
    const Eigen::VectorXd w = nodal(op, [&](double x) { return cantilever(x, l, F); });
    const double eg = std::abs(w3_estimate(op, w, "strain_gauge", 0.05) / exact - 1);
    const double eb = std::abs(w3_estimate(op, w, "backward_difference", 0.05) / exact - 1);
    std::printf("[ w3 fd cantilever ] N=%d strain_gauge %.2e backward_difference %.2e\n", n, eg, eb);
    EXPECT_LT(eg, 1e-8) << "N=" << n;
    EXPECT_LT(eb, prev_b) << "N=" << n;
    prev_b = eb;
  }
  EXPECT_LT(prev_b, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Noise
// ---------------------------------------------------------------------------------------------

TEST(SensorNoise, SameSeedSameSequenceDifferentSeedsDiffer) {
  const ChebyshevOperator<double> op(1.0, 20);
  SensorSettings s;
  s.type = SensorType::Noisy;
  s.seed = 42;
  s.w3 = W3Source::StrainGauge;
  SensorModel a, b, c;
  a.configure(op, s);
  b.configure(op, s);
  s.seed = 43;
  c.configure(op, s);
  const Eigen::VectorXd w = nodal(op, [](double x) { return 1e-3 * x * x * (3 - x); });
  const Eigen::VectorXd v = nodal(op, [](double x) { return 2e-3 * x * x; });
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const double th = 0.01 * i, thd = 1.0 + 0.001 * i;
    const Measurement ma = a.measure(th + 1, thd, w, v), mb = b.measure(th + 1, thd, w, v), mc = c.measure(th + 1, thd, w, v);
    EXPECT_EQ(ma.theta, mb.theta);
    EXPECT_EQ(ma.theta_d, mb.theta_d);
    EXPECT_EQ(ma.w_tip, mb.w_tip);
    EXPECT_EQ(ma.w_tip_d, mb.w_tip_d);
    EXPECT_EQ(ma.w3_tip, mb.w3_tip);
    differ += (ma.theta != mc.theta) + (ma.theta_d != mc.theta_d) + (ma.w_tip != mc.w_tip) +
              (ma.w_tip_d != mc.w_tip_d) + (ma.w3_tip != mc.w3_tip);
  }
  EXPECT_EQ(differ, 5000);
  // reseed / reconfigure restart the sequence
  a.reseed(42);
  SensorModel d;
  s.seed = 42;
  d.configure(op, s);
  const Measurement ma = a.measure(1.0, 1.0, w, v), md = d.measure(1.0, 1.0, w, v);
  EXPECT_EQ(ma.theta, md.theta);
  EXPECT_EQ(ma.w3_tip, md.w3_tip);
}

// draw_noise() (the continuous loop's sample-and-hold noise) draws the factors measure() applies,
// in the same order: measure(q) == apply_noise(exact q, draw_noise()) bit for bit, sample by sample,
// against an independent std::mt19937_64 + normal_distribution with the documented order.
TEST(SensorNoise, DrawNoiseIsTheFactorsOfMeasure) {
  const ChebyshevOperator<double> op(1.0, 12);
  SensorSettings s;
  s.type = SensorType::Noisy;
  s.seed = 9;
  SensorModel a, b, exact;
  a.configure(op, s);
  b.configure(op, s);
  exact.configure(op, SensorSettings{});
  std::mt19937_64 rng(9);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::VectorXd w = nodal(op, [](double x) { return 1e-3 * x * x * (3 - x); });
  const Eigen::VectorXd v = nodal(op, [](double x) { return 2e-3 * x * x; });
  for (int i = 0; i < 200; ++i) {
    const Measurement q = exact.measure(0.3 + 0.01 * i, -1.2, w, v);
    Measurement held = q;
    const NoiseFactors f = b.draw_noise();
    apply_noise(held, f);
    const Measurement m = a.measure(0.3 + 0.01 * i, -1.2, w, v);
    EXPECT_EQ(m.theta, held.theta);
    EXPECT_EQ(m.theta_d, held.theta_d);
    EXPECT_EQ(m.w_tip, held.w_tip);
    EXPECT_EQ(m.w_tip_d, held.w_tip_d);
    EXPECT_EQ(m.w3_tip, held.w3_tip);
    const double expect[5] = {0.95 + 0.1 * normal(rng), 0.95 + 0.1 * normal(rng), 0.95 + 0.1 * normal(rng),
                              0.95 + 0.1 * normal(rng), 0.95 + 0.1 * normal(rng)};
    EXPECT_EQ(f.theta, expect[0]);
    EXPECT_EQ(f.theta_d, expect[1]);
    EXPECT_EQ(f.w_tip, expect[2]);
    EXPECT_EQ(f.w_tip_d, expect[3]);
    EXPECT_EQ(f.w3_tip, expect[4]);
  }
  const NoiseFactors one = exact.draw_noise();  // exact sensor: no noise, all ones
  EXPECT_EQ(one.theta, 1.0);
  EXPECT_EQ(one.w3_tip, 1.0);
}

TEST(SensorNoise, BiasAndStandardDeviationOfEachChannel) {
  const ChebyshevOperator<double> op(1.0, 20);
  SensorSettings s;
  s.type = SensorType::Noisy;
  s.seed = 7;
  SensorModel sm;
  sm.configure(op, s);
  const Eigen::VectorXd w = nodal(op, [](double x) { return x * x; });  // w(l) = 1
  const Eigen::VectorXd v = Eigen::VectorXd::Ones(op.dofs());
  const double w3 = op.tip_third_derivative(w);
  ASSERT_NE(w3, 0.0);
  const int K = 200000;
  double sum[5] = {0}, sum2[5] = {0}, cross01 = 0;
  for (int i = 0; i < K; ++i) {
    const Measurement m = sm.measure(1.0, 1.0, w, v);
    const double q[5] = {m.theta, m.theta_d, m.w_tip, m.w_tip_d, m.w3_tip / w3};
    for (int c = 0; c < 5; ++c) {
      sum[c] += q[c];
      sum2[c] += q[c] * q[c];
    }
    cross01 += (q[0] - 0.95) * (q[1] - 0.95);
  }
  const char* names[5] = {"theta", "theta_d", "w_tip", "w_tip_d", "w3"};
  for (int c = 0; c < 5; ++c) {
    const double mean = sum[c] / K, sd = std::sqrt((sum2[c] - K * mean * mean) / (K - 1));
    std::printf("[ noise ] %-8s mean %.5f std %.5f\n", names[c], mean, sd);
    EXPECT_NEAR(mean, 0.95, 0.002) << names[c];
    EXPECT_NEAR(sd, 0.1, 0.002) << names[c];
  }
  EXPECT_NEAR(cross01 / K / (0.1 * 0.1), 0.0, 0.015);  // channels independent
  // sigma = 0: pure bias
  s.sigma = 0;
  sm.configure(op, s);
  const Measurement m = sm.measure(2.0, -3.0, w, v);
  EXPECT_DOUBLE_EQ(m.theta, 0.95 * 2.0);
  EXPECT_DOUBLE_EQ(m.theta_d, 0.95 * -3.0);
  EXPECT_DOUBLE_EQ(m.w_tip, 0.95 * w(op.dofs() - 1));
  EXPECT_DOUBLE_EQ(m.w_tip_d, 0.95);
  EXPECT_EQ(m.w3_tip, 0.95 * w3);
}

// sensors.noise.*: the additive noise has mean 0 and the configured sigma in each channel's own
// unit, whatever the signal; it is added after the multiplicative model, whose sequence it does
// not change; the same noise seed reproduces it, another seed differs.
TEST(SensorAdditiveNoise, MeanSigmaPerChannelAndIndependentOfTheMultiplicativeModel) {
  const ChebyshevOperator<double> op(1.0, 20);
  const Eigen::VectorXd w = nodal(op, [](double x) { return 1e-3 * x * x; });
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(op.dofs(), 0.01);
  SensorSettings s;
  s.additive = true;
  s.noise_seed = 11;
  const double sig[5] = {2e-5, 4e-3, 1e-5, 2e-3, 2e-3};
  ASSERT_EQ(s.sigma_theta, sig[0]);  // the documented defaults (docs/sensors.md)
  ASSERT_EQ(s.sigma_theta_d, sig[1]);
  ASSERT_EQ(s.sigma_w_tip, sig[2]);
  ASSERT_EQ(s.sigma_w_tip_d, sig[3]);
  ASSERT_EQ(s.sigma_w3, sig[4]);
  SensorModel exact_sm(op, SensorSettings{}), sm(op, s);
  const Measurement q0 = exact_sm.measure(0.3, -0.2, w, v);
  const double truth[5] = {q0.theta, q0.theta_d, q0.w_tip, q0.w_tip_d, q0.w3_tip};
  const int K = 100000;
  double sum[5] = {0}, sum2[5] = {0};
  for (int i = 0; i < K; ++i) {
    const Measurement m = sm.measure(0.3, -0.2, w, v);
    const double q[5] = {m.theta, m.theta_d, m.w_tip, m.w_tip_d, m.w3_tip};
    for (int c = 0; c < 5; ++c) {
      const double d = q[c] - truth[c];
      sum[c] += d;
      sum2[c] += d * d;
    }
  }
  const char* names[5] = {"theta", "theta_d", "w_tip", "w_tip_d", "w3"};
  for (int c = 0; c < 5; ++c) {
    const double mean = sum[c] / K, sd = std::sqrt((sum2[c] - K * mean * mean) / (K - 1));
    EXPECT_NEAR(mean / sig[c], 0.0, 0.02) << names[c];  // 6 standard errors of the mean
    EXPECT_NEAR(sd / sig[c], 1.0, 0.015) << names[c];
  }
  // multiplicative + additive: the multiplicative factors are those of the run without it
  SensorSettings mul;
  mul.type = SensorType::Noisy;
  mul.seed = 5;
  SensorSettings both = mul;
  both.additive = true;
  both.sigma_theta = both.sigma_theta_d = both.sigma_w_tip = both.sigma_w_tip_d = both.sigma_w3 = 0;
  SensorModel a(op, mul), b(op, both);
  for (int i = 0; i < 100; ++i) {
    const Measurement ma = a.measure(0.3, -0.2, w, v), mb = b.measure(0.3, -0.2, w, v);
    ASSERT_EQ(ma.theta, mb.theta);
    ASSERT_EQ(ma.w3_tip, mb.w3_tip);
  }
  // same noise seed, same sequence; another seed, another
  SensorModel c1(op, s), c2(op, s);
  s.noise_seed = 12;
  SensorModel c3(op, s);
  int differ = 0;
  for (int i = 0; i < 50; ++i) {
    const Measurement m1 = c1.measure(0.3, -0.2, w, v), m2 = c2.measure(0.3, -0.2, w, v), m3 = c3.measure(0.3, -0.2, w, v);
    ASSERT_EQ(m1.theta, m2.theta);
    ASSERT_EQ(m1.w3_tip, m2.w3_tip);
    differ += m1.theta != m3.theta;
  }
  EXPECT_GT(differ, 45);
  // a negative sigma names its key
  s.sigma_w_tip = -1;
  SensorModel bad;
  try {
    bad.configure(op, s);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.noise.w_tip"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Plant, defaults, configuration errors, real-time
// ---------------------------------------------------------------------------------------------

TEST(SensorModelPlant, ExactDefaultEqualsExactSensor) {
  for (const char* method : {"chebyshev", "fd"}) {
    const bool cheb = std::string(method) == "chebyshev";
    const SpatialOperator<double> op = cheb ? SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20))
                                            : SpatialOperator<double>(FiniteDifferenceOperator<double>(1.0, 32));
    const Model model;
    Plant plant(model, op);
    plant.set_state(0.0, 0.1, 0.0);
    ArmInputs<double> u;
    u.tau = 20.0;
    u.F_b = 5.0;
    plant.set_inputs(u);
    plant.advance(0.02);
    SensorModel sm;
    sm.configure(op, SensorSettings{});
    const Measurement a = measure(sm, plant), b = ExactSensor::measure(plant);
    EXPECT_EQ(a.theta, b.theta);
    EXPECT_EQ(a.theta_d, b.theta_d);
    EXPECT_EQ(a.w_tip, b.w_tip);
    EXPECT_EQ(a.w_tip_d, b.w_tip_d);
    EXPECT_EQ(a.w3_tip, b.w3_tip) << method;  // bit for bit (same expression as the plant)
    EXPECT_EQ(a.theta_dd, b.theta_dd) << method;  // passed through like ExactSensor
    EXPECT_TRUE(std::isnan(sm.measure(plant.theta(), plant.theta_d(), plant.w(), plant.w_t()).theta_dd));
    ASSERT_NE(b.w3_tip, 0.0);
    // the estimators see the same beam: a few per cent off on the moving arm (Chebyshev)
    SensorSettings s;
    s.w3 = W3Source::StrainGauge;
    sm.configure(op, s);
    const double g = measure(sm, plant).w3_tip;
    s.w3 = W3Source::BackwardDifference;
    sm.configure(op, s);
    const double bd = measure(sm, plant).w3_tip;
    std::printf("[ plant %s ] w3 exact %.6e strain_gauge %.6e backward_difference %.6e\n", method, b.w3_tip, g, bd);
    EXPECT_NEAR(g / b.w3_tip, 1.0, 0.2) << method;
    EXPECT_NEAR(bd / b.w3_tip, 1.0, 0.3) << method;
    // wrong plant size
    SensorModel other;
    other.configure(ChebyshevOperator<double>(1.0, 12), SensorSettings{});
    EXPECT_THROW(measure(other, plant), std::invalid_argument);
  }
}

TEST(SensorModelConfig, RejectsBadSettingsNamingTheKey) {
  const ChebyshevOperator<double> op(1.0, 20);
  auto expect_key = [&](SensorSettings s, const char* key) {
    const std::string msg = what_of(op, s);
    EXPECT_NE(msg.find(key), std::string::npos) << "expected '" << key << "' in '" << msg << "'";
  };
  // sensors.type and sensors.w3 are enums: an unknown word is the loader's error (test_config)
  SensorSettings s;
  s.sigma = -0.1;
  expect_key(s, "sensors.sigma");
  s.sigma = std::nan("");
  expect_key(s, "sensors.sigma");
  s = {};
  s.bias = std::numeric_limits<double>::infinity();
  expect_key(s, "sensors.bias");
  for (double dl : {0.0, -0.01, 1.0, 2.0, std::nan("")}) {
    s = {};
    s.w3 = W3Source::StrainGauge;
    s.gauge_spacing = dl;
    expect_key(s, "sensors.gauge_spacing");
  }
  for (double d : {0.0, -0.01, 1.0 / 3.0, 0.5, std::nan("")}) {
    s = {};
    s.w3 = W3Source::BackwardDifference;
    s.difference_spacing = d;
    expect_key(s, "sensors.difference_spacing");
  }
  // the message gives the admissible range
  s = {};
  s.w3 = W3Source::StrainGauge;
  s.gauge_spacing = 2.0;
  EXPECT_NE(what_of(op, s).find("sensors.gauge_spacing must be in (0, l)"), std::string::npos) << what_of(op, s);
  // an unused spacing beyond its bound is accepted, a non-positive one is not
  s = {};
  s.difference_spacing = 0.5;
  s.gauge_spacing = 1.5;
  EXPECT_EQ(what_of(op, s), "");
  s.gauge_spacing = 0.0;
  expect_key(s, "sensors.gauge_spacing");
  // valid edge cases
  s = {};
  s.type = SensorType::Noisy;
  s.sigma = 0.0;
  s.w3 = W3Source::BackwardDifference;
  s.difference_spacing = 0.33;
  EXPECT_EQ(what_of(op, s), "");
  // a failed configure keeps the previous configuration
  SensorModel sm;
  sm.configure(op, SensorSettings{});
  SensorSettings bad;
  bad.w3 = W3Source::StrainGauge;
  bad.gauge_spacing = -1;
  EXPECT_THROW(sm.configure(op, bad), std::invalid_argument);
  EXPECT_EQ(sm.settings().w3, W3Source::Exact);
  EXPECT_TRUE(sm.configured());
}

TEST(SensorModelConfig, UnconfiguredOrMismatchedInputGivesNaN) {
  SensorModel sm;
  const Eigen::VectorXd w = Eigen::VectorXd::Zero(20);
  EXPECT_TRUE(std::isnan(sm.measure(0.0, 0.0, w, w).w3_tip));
  sm.configure(ChebyshevOperator<double>(1.0, 20), SensorSettings{});
  const Eigen::VectorXd w8 = Eigen::VectorXd::Zero(8);
  EXPECT_TRUE(std::isnan(sm.measure(0.0, 0.0, w8, w8).theta));
  EXPECT_FALSE(std::isnan(sm.measure(0.0, 0.0, w, w).theta));
}

TEST(SensorRealTime, GuardDetectsAnEigenAllocation) {
  sensor_test::eigen_assert_failures = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  const double sum = heap_allocating_sum(64);  // must trip the guard
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(sum, 64.0);
  const int seen = sensor_test::eigen_assert_failures;
  sensor_test::eigen_assert_failures = 0;
  if (!SENSOR_TEST_GUARD_RELIABLE && seen == 0) GTEST_SKIP() << "no flatten attribute: the Eigen guard is not reliable here";
  EXPECT_GE(seen, 1);
}

TEST(SensorRealTime, MeasureAllocatesNothingAfterConfigure) {
  for (const char* method : {"chebyshev", "fd"}) {
    const bool cheb = std::string(method) == "chebyshev";
    const SpatialOperator<double> op = cheb ? SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20))
                                            : SpatialOperator<double>(FiniteDifferenceOperator<double>(1.0, 32));
    const Model model;
    Plant plant(model, op);
    plant.set_state(0.0, 0.0, 0.0);
    const Eigen::VectorXd w = nodal(op, [](double x) { return 1e-3 * x * x; });
    const Eigen::VectorXd v = nodal(op, [](double x) { return 1e-2 * x; });
    for (const char* type : {"exact", "noisy"})
      for (const char* w3 : {"exact", "strain_gauge", "backward_difference"}) {
        SensorSettings s;
        s.type = sensor_type(type);
        s.w3 = w3_source(w3);
        SensorModel sm;
        sm.configure(op, s);
        sensor_test::eigen_assert_failures = 0;
        double acc = 0;
        Eigen::internal::set_is_malloc_allowed(false);
        for (int i = 0; i < 100; ++i) {
          const Measurement a = guarded_measure(sm, 0.1 * i, 1.0, w, v);
          const Measurement b = guarded_measure_plant(sm, plant);
          const Measurement c = guarded_measure_refs(sm, plant);
          acc += a.w3_tip + b.theta + c.w_tip;
        }
        Eigen::internal::set_is_malloc_allowed(true);
        EXPECT_EQ(sensor_test::eigen_assert_failures, 0) << method << " " << type << " " << w3;
        EXPECT_TRUE(std::isfinite(acc));
      }
  }
}
