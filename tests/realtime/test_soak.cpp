// Soak (label `long`, `make test-long`; docs/hardening.md): 10^7 samples of the real-time path
// (RealTimePath<20>: noisy sensor with the strain-gauge w''' -> MPOC -> PDE observer) on a
// synthetic periodic arm motion, T = 1 ms (2.8 hours of arm time). Checked:
//  - no heap event at all inside the loop (malloc family, free, operator new/delete; Eigen's
//    guard), the counters of malloc_counter.cpp;
//  - no non-finite command, estimate or measurement, no fault (the measurements are in range);
//  - no drift: the tip estimation error e = w_hat(l) - w(l) and the estimate's L2 error have the
//    same mean and RMS over the first and the last 10^6 samples, within 10 % of the sensor's
//    own noise level (RMS of the measured minus the true w(l)).
// Plant-free by design: the truth is the analytic motion of test_realtime_path.cpp (hub on the
// paper's cosine, beam in its tip-load shape with an oscillating amplitude), so 10^7 samples take
// seconds instead of the days an IDA plant would need. As in FixedAndDynamicSizesAgree*, the
// observer is advanced with a prescribed smooth command (the truth does not respond to the
// controller's, and feeding it back would close an artificial high-gain loop); the controller
// runs every sample on the estimate and its command is checked. FLEXARM_SOAK_STEPS overrides the
// sample count (e.g. for a quick look).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "eigen_guard.hpp"
#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/loop/realtime_path_impl.hpp"  // the blocks compiled here, under the malloc guard
#include "flexarm/operators/chebyshev_operator.hpp"
#include "malloc_counter.hpp"

using namespace flexarm;

namespace {

struct Window {
  double sum_e = 0, sum_e2 = 0, sum_l2 = 0, sum_l22 = 0, sum_n2 = 0;
  long n = 0;
  void add(double e, double l2, double noise) noexcept {
    sum_e += e;
    sum_e2 += e * e;
    sum_l2 += l2;
    sum_l22 += l2 * l2;
    sum_n2 += noise * noise;
    ++n;
  }
  double mean_e() const { return sum_e / n; }
  double rms_e() const { return std::sqrt(sum_e2 / n); }
  double mean_l2() const { return sum_l2 / n; }
  double rms_l2() const { return std::sqrt(sum_l22 / n); }
  double noise_rms() const { return std::sqrt(sum_n2 / n); }
};

}  // namespace

TEST(LongSoak, TenMillionNoisyStepsNoAllocationNoNonFiniteNoDrift) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc (and no sanitizer)";
#endif
  long steps = 10'000'000;
  if (const char* s = std::getenv("FLEXARM_SOAK_STEPS")) steps = std::atol(s);
  ASSERT_GE(steps, 20) << "FLEXARM_SOAK_STEPS too small";
  const long window = std::min(1'000'000L, steps / 10);
  constexpr double T = 1e-3;

  Parameters p;
  p.hub_inertia = 1.0;  // flexarm-rt's heavy hub (the sampled law at T = 1 ms, docs/mpoc.md)
  const Model model(p);
  const ChebyshevOperator<double, 20> op(1.0);
  RealTimePath<20> path(model, op);
  SensorSettings ss;
  ss.type = SensorType::Noisy;  // the paper's model: (bias + sigma n) q, bias 0.95, sigma 0.1
  ss.w3 = W3Source::StrainGauge;
  ss.seed = 2024;
  MpocSettings ms;  // adaptation off: the truth ignores the command, the s_hat would drift to the bounds
  path.configure(ObserverSettings{}, ms, ss, T);

  using Vec = RealTimePath<20>::DofVector;
  const Vec shape = tip_load_shape(op, 1.0);
  Vec w, v, diff;
  w.setZero();
  v.setZero();
  diff.setZero();
  const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
  path.reset(tip_load_shape(op, 0.02), Vec::Zero());

  Window first, last;
  long nonfinite = 0, faults = 0, rejected = 0, heap = 0, eigen_asserts = 0;
  double max_abs_tau = 0, max_abs_F = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  flexarm_test::reset_eigen_assert_failures();
  {
    flexarm_test::MallocArmed armed;
    Eigen::internal::set_is_malloc_allowed(false);
    for (long k = 0; k < steps; ++k) {
      // the analytic truth at t = kT (reduced modulo the common period would change nothing: sin/cos are exact enough)
      const double t = double(k) * T;
      const double a = 0.01 * std::sin(12.0 * t), ad = 0.12 * std::cos(12.0 * t);
      const double theta = 0.62 * std::cos(2.827 * t) - 0.62, theta_d = -0.62 * 2.827 * std::sin(2.827 * t);
      w.noalias() = a * shape;
      v.noalias() = ad * shape;
      const Measurement m = path.measure(theta, theta_d, w, v);
      const auto u = path.command(m, ref.evaluate(t));
      MpocOutput applied;
      applied.tau = 2.0 * std::sin(3.0 * t);
      applied.F_b = std::sin(5.0 * t);
      const ObserverStatus st = path.advance_observer(m, applied);
      const auto& w_hat = path.w_hat();
      if (!std::isfinite(u.tau) || !std::isfinite(u.F_b) || !w_hat.allFinite() || !std::isfinite(m.w_tip)) ++nonfinite;
      if (u.fault != ControllerFault::Ok) ++faults;
      if (st != ObserverStatus::Ok) ++rejected;
      max_abs_tau = std::max(max_abs_tau, std::abs(u.tau));
      max_abs_F = std::max(max_abs_F, std::abs(u.F_b));
      Window* win = k < window ? &first : (k >= steps - window ? &last : nullptr);
      if (win) {
        diff.noalias() = w_hat - w;
        const double l2 = std::sqrt(op.mass_weights.dot(diff.cwiseAbs2()));
        const Eigen::Index tip = w.size() - 1;
        win->add(w_hat(tip) - w(tip), l2, m.w_tip - w(tip));
      }
    }
    Eigen::internal::set_is_malloc_allowed(true);
    heap = armed.total();
  }
  eigen_asserts = flexarm_test::eigen_assert_failures();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const double noise = 0.5 * (first.noise_rms() + last.noise_rms());
  std::printf("soak: %ld samples (%.0f s of arm time) in %.1f s wall, %.3f us per sample\n", steps, steps * T, wall,
              1e6 * wall / double(steps));
  std::printf("soak: heap events %ld, Eigen guard hits %ld, non-finite %ld, faults %ld, observer not Ok %ld\n", heap,
              eigen_asserts, nonfinite, faults, rejected);
  std::printf("soak: max |tau| %.4g N m, max |F_b| %.4g N\n", max_abs_tau, max_abs_F);
  std::printf("soak: sensor noise RMS on w(l) %.4g m (first window %.4g, last %.4g)\n", noise, first.noise_rms(), last.noise_rms());
  std::printf("soak: tip error e = w_hat(l) - w(l): mean %.4g -> %.4g m, RMS %.4g -> %.4g m (first -> last %ld samples)\n",
              first.mean_e(), last.mean_e(), first.rms_e(), last.rms_e(), window);
  std::printf("soak: L2 estimate error: mean %.4g -> %.4g, RMS %.4g -> %.4g\n", first.mean_l2(), last.mean_l2(), first.rms_l2(),
              last.rms_l2());

  EXPECT_EQ(heap, 0);
  EXPECT_EQ(eigen_asserts, 0);
  EXPECT_EQ(nonfinite, 0);
  EXPECT_EQ(faults, 0);
  EXPECT_EQ(rejected, 0);
  ASSERT_GT(noise, 0);
  EXPECT_LE(std::abs(last.mean_e() - first.mean_e()), 0.1 * noise);
  EXPECT_LE(std::abs(last.rms_e() - first.rms_e()), 0.1 * noise);
  EXPECT_LE(std::abs(last.mean_l2() - first.mean_l2()), 0.1 * noise);
  EXPECT_LE(std::abs(last.rms_l2() - first.rms_l2()), 0.1 * noise);
}
