// Anti-alias filters (sensors.filter.*, docs/sensors.md "Anti-alias filters"): the filter alone
// against closed forms and scipy (an independent oracle, /usr/bin/python3), the exact
// first-order-hold sub-step against the analytic step and ramp responses from the poles, the
// sinusoid steady state after sub-stepping; in the loop: the sampled w_tip against scipy's lsim of
// the plant's w_tip at every sub-step, the noise entering before the filter, the keys' errors.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/plant_sensing.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/sensors/analog_filter.hpp"
#include "flexarm/sensors/sensor_model.hpp"

using namespace flexarm;
using flexarm::test_support::analog_filter;
namespace fs = std::filesystem;

namespace {

using test_support::kPi;
using cd = std::complex<double>;

const char* name(AnalogFilterType t) { return t == AnalogFilterType::Butterworth ? "butterworth" : "bessel"; }

// the eight filters: both families, orders 1-4
std::vector<AnalogFilterSettings> all_filters(double fc) {
  std::vector<AnalogFilterSettings> out;
  for (AnalogFilterType t : {AnalogFilterType::Butterworth, AnalogFilterType::Bessel})
    for (int n = 1; n <= 4; ++n) out.push_back(analog_filter(t, n, fc));
  return out;
}

// C (j w I - A)^-1 B of the state-space model
cd model_response(const AnalogFilterModel& m, double f) {
  const int n = m.n;
  const Eigen::MatrixXcd M = cd(0, 2 * kPi * f) * Eigen::MatrixXcd::Identity(n, n) - m.A.topLeftCorner(n, n).cast<cd>();
  const Eigen::VectorXcd x = M.partialPivLu().solve(m.B.head(n).cast<cd>());
  return (m.C.head(n).cast<cd>() * x)(0);
}

// scipy as the oracle: runs `script` with /usr/bin/python3 and returns its stdout ("" if the
// interpreter or scipy is missing: the caller skips)
bool have_scipy() {
  static const int ok = std::system("/usr/bin/python3 -c 'import scipy.signal' > /dev/null 2>&1");
  return ok == 0;
}
std::string python(const std::string& script, const fs::path& dir) {
  const fs::path file = dir / "oracle.py";
  std::ofstream(file) << script;
  std::string out;
  FILE* p = popen(("/usr/bin/python3 " + file.string()).c_str(), "r");
  if (!p) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  EXPECT_EQ(pclose(p), 0) << "the python oracle failed:\n" << out;
  return out;
}
const char* kScipyFilter =
    "import numpy as np\n"
    "from scipy import signal\n"
    "def design(kind, n, fc):\n"
    "    w = 2 * np.pi * fc\n"
    "    if kind == 'butterworth':\n"
    "        return signal.butter(n, w, analog=True)\n"
    "    return signal.bessel(n, w, norm='mag', analog=True)\n";

// The gain at f of the filter driven by a sinusoid interpolated linearly between sub-steps of h
// and read at the sub-steps: the interpolation (a triangular kernel, transform sinc^2 without a
// phase) puts images at f + m / h with weights sinc^2(f h + m), the filter weights them by
// H(f + m / h), and reading at the sub-steps folds them back onto f:
//   G(f) = sum_m sinc^2(f h + m) H(j 2 pi (f + m / h)).
cd foh_gain(const AnalogFilterSettings& s, double f, double h) {
  cd g = 0;
  for (int m = -4000; m <= 4000; ++m) {
    const double x = kPi * (f * h + m);
    const double si = std::sin(x) / x;
    g += si * si * analog_filter_response(s, f + m / h);
  }
  return g;
}

}  // namespace

// Butterworth: |H|^2 = 1 / (1 + (f / fc)^(2n)) for the product of sections and for the model.
TEST(AnalogFilter, ButterworthMagnitudeIsTheClosedForm) {
  const double fc = 200;
  double worst = 0;
  for (int n = 1; n <= 4; ++n) {
    const AnalogFilterSettings s = analog_filter(AnalogFilterType::Butterworth, n, fc);
    const AnalogFilterModel m = analog_filter_model(s);
    ASSERT_EQ(m.n, n);
    for (double f : {0.0, 1.0, 50.0, 100.0, 199.0, 200.0, 232.0, 500.0, 771.0, 3000.0, 1e5}) {
      const double truth = 1 / (1 + std::pow(f / fc, 2 * n));
      const double a = std::norm(analog_filter_response(s, f)), b = std::norm(model_response(m, f));
      worst = std::max({worst, std::abs(a - truth) / truth, std::abs(b - truth) / truth});
    }
    // and the poles are the closed form's: wc exp(j pi (2k + n - 1) / (2n))
    const Eigen::VectorXcd p = analog_filter_poles(s);
    for (int k = 1; k <= n; ++k) {
      const cd truth = 2 * kPi * fc * std::polar(1.0, kPi * (2 * k + n - 1) / (2.0 * n));
      double best = 1e300;
      for (int i = 0; i < p.size(); ++i) best = std::min(best, std::abs(p(i) - truth));
      EXPECT_LT(best, 1e-12 * std::abs(truth)) << "order " << n << " pole " << k;
    }
  }
  std::printf("Butterworth |H|^2: max relative error %.2e\n", worst);
  EXPECT_LT(worst, 1e-12);
}

// All eight filters against scipy.signal.butter / bessel(norm='mag', analog=True): the complex
// response of the sections and of the state-space model, and the poles.
TEST(AnalogFilter, ResponseAndPolesMatchScipy) {
  if (!have_scipy()) GTEST_SKIP() << "/usr/bin/python3 with scipy not available";
  const fs::path dir = test_support::make_temp_dir("anti_alias_scipy");
  const double fc = 200;
  const std::vector<double> freqs = {1.0, 50.0, 150.0, 200.0, 232.0, 400.0, 771.0, 2000.0, 1e4};
  std::ostringstream py;
  py.precision(17);
  py << kScipyFilter << "freqs = np.array([";
  for (double f : freqs) py << f << ",";
  py << "])\n"
        "for kind in ('butterworth', 'bessel'):\n"
        "    for n in range(1, 5):\n"
        "        b, a = design(kind, n, " << fc << ")\n"
        "        _, h = signal.freqs(b, a, worN=2 * np.pi * freqs)\n"
        "        print(' '.join('%.17g %.17g' % (z.real, z.imag) for z in h))\n"
        "        p = sorted(np.roots(a), key=lambda z: (round(z.real, 6), z.imag))\n"
        "        print(' '.join('%.17g %.17g' % (z.real, z.imag) for z in p))\n";
  std::istringstream in(python(py.str(), dir));
  double worst_h = 0, worst_p = 0;
  for (const AnalogFilterSettings& s : all_filters(fc)) {
    const AnalogFilterModel m = analog_filter_model(s);
    for (double f : freqs) {
      double re = 0, im = 0;
      ASSERT_TRUE(in >> re >> im);
      const cd truth(re, im);
      const double e = std::max(std::abs(analog_filter_response(s, f) - truth), std::abs(model_response(m, f) - truth)) / std::abs(truth);
      worst_h = std::max(worst_h, e);
      EXPECT_LT(e, 1e-11) << name(s.type) << " " << s.order << " at " << f << " Hz";
    }
    const Eigen::VectorXcd p = analog_filter_poles(s);
    for (int k = 0; k < s.order; ++k) {
      double re = 0, im = 0;
      ASSERT_TRUE(in >> re >> im);
      const cd truth(re, im);
      double best = 1e300;
      for (int i = 0; i < p.size(); ++i) best = std::min(best, std::abs(p(i) - truth) / std::abs(truth));
      worst_p = std::max(worst_p, best);
      EXPECT_LT(best, 1e-11) << name(s.type) << " " << s.order << " pole " << truth;
    }
  }
  std::printf("against scipy: response max relative error %.2e, poles %.2e\n", worst_h, worst_p);
}

// The exact sub-step against the analytic responses from the poles (partial fractions of
// H(s) = prod(-p_j) / prod(s - p_j)): s(t) = 1 + sum_k R_k / p_k e^{p_k t} for a true step,
// R_k = prod_j(-p_j) / prod_{j != k}(p_k - p_j). A true step is the held input of step(u, n):
// reset(0), then step(0, 1) every sub-step (n = 1 held over each). The first-order hold's own
// input, step(1) after reset(0), is the ramp from 0 to 1 over the first sub-step and then 1:
// (r(t) - r(t - h)) / h with the ramp response r(t) = t + sum_k R_k / p_k^2 (e^{p_k t} - 1).
TEST(AnalogFilter, SubStepIsExactForTheStepAndTheRamp) {
  const double fc = 200, h = 1e-3 / 8;
  double worst_step = 0, worst_ramp = 0;
  for (const AnalogFilterSettings& s : all_filters(fc)) {
    const Eigen::VectorXcd p = analog_filter_poles(s);
    const int n = static_cast<int>(p.size());
    std::vector<cd> R(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      cd num = 1, den = 1;
      for (int j = 0; j < n; ++j) {
        num *= -p(j);
        if (j != k) den *= p(k) - p(j);
      }
      R[static_cast<std::size_t>(k)] = num / den;
    }
    auto step_response = [&](double t) {
      cd y = 1;
      for (int k = 0; k < n; ++k) y += R[static_cast<std::size_t>(k)] / p(k) * std::exp(p(k) * t);
      return y.real();
    };
    auto ramp_response = [&](double t) {
      if (t <= 0) return 0.0;
      cd y = t;
      for (int k = 0; k < n; ++k) y += R[static_cast<std::size_t>(k)] / (p(k) * p(k)) * (std::exp(p(k) * t) - 1.0);
      return y.real();
    };
    AnalogFilter a, b;
    a.configure(s, h);
    b.configure(s, h);
    a.reset(0);
    b.reset(0);
    for (int i = 1; i <= 200; ++i) {  // 25 ms: the whole transient of every filter at 200 Hz
      const double t = i * h;
      const double ya = a.step(0.0, 1.0), yb = b.step(1.0);
      const double ea = std::abs(ya - step_response(t)), eb = std::abs(yb - (ramp_response(t) - ramp_response(t - h)) / h);
      worst_step = std::max(worst_step, ea);
      worst_ramp = std::max(worst_ramp, eb);
      ASSERT_LT(ea, 1e-12) << name(s.type) << " " << s.order << " t = " << t;
      ASSERT_LT(eb, 1e-11) << name(s.type) << " " << s.order << " t = " << t;
    }
  }
  std::printf("step response: max error %.2e (held step), %.2e (first-order-hold ramp)\n", worst_step, worst_ramp);
}

// A sinusoid fed at the sub-steps (8 of a 1 ms sample): the steady state of the outputs at the
// sub-steps against the analytic gain of the first-order hold G(f) above (to 1e-9), and how far
// that is from |H(j w)|, arg H(j w): the error of simulating the filter between samples.
TEST(AnalogFilter, SinusoidSteadyStateAfterSubSteppingIsTheResponse) {
  const double T = 1e-3, h = T / 8, fc = 200;
  double worst_amp[3] = {}, worst_phase[3] = {};
  const double freqs[3] = {50.0, 232.0, 771.0};
  for (const AnalogFilterSettings& s : all_filters(fc)) {
    AnalogFilter flt;
    flt.configure(s, h);
    for (int q = 0; q < 3; ++q) {
      const double f = freqs[q], w = 2 * kPi * f;
      flt.reset(0);
      // settle 0.2 s, then a least-squares fit y = a sin(w t) + b cos(w t) over 0.2 s
      double ss = 0, sc = 0, cc = 0, ys = 0, yc = 0;
      for (int i = 1; i <= 3200; ++i) {
        const double t = i * h;
        const double y = flt.step(std::sin(w * t));
        if (i <= 1600) continue;
        const double si = std::sin(w * t), ci = std::cos(w * t);
        ss += si * si;
        sc += si * ci;
        cc += ci * ci;
        ys += y * si;
        yc += y * ci;
      }
      const double det = ss * cc - sc * sc;
      const double a = (ys * cc - yc * sc) / det, b = (yc * ss - ys * sc) / det;
      const cd measured(a, b), G = foh_gain(s, f, h), H = analog_filter_response(s, f);
      EXPECT_LT(std::abs(measured - G), 1e-9 * std::abs(G)) << name(s.type) << " " << s.order << " at " << f << " Hz";
      const double amp = std::abs(measured) / std::abs(H) - 1, phase = std::remainder(std::arg(measured) - std::arg(H), 2 * kPi);
      worst_amp[q] = std::max(worst_amp[q], std::abs(amp));
      worst_phase[q] = std::max(worst_phase[q], std::abs(phase));
      if (s.type == AnalogFilterType::Butterworth && s.order == 2)
        std::printf("butterworth 2 at %g Hz: |H| %.4f dB, arg H %.2f deg; sub-stepped: amplitude error %+.2e, phase error %+.1e rad "
                    "(|measured - G| / |G| = %.1e)\n",
                    f, 20 * std::log10(std::abs(H)), std::arg(H) * 180 / kPi, amp, phase, std::abs(measured - G) / std::abs(G));
    }
  }
  for (int q = 0; q < 3; ++q) {
    std::printf("all eight at %g Hz: amplitude error up to %.2e, phase error up to %.1e rad\n", freqs[q], worst_amp[q], worst_phase[q]);
    // the main term: 1 - sinc^2(f h) = (pi f h)^2 / 3, 1.3e-4 at 50 Hz, 2.8e-3 at 232 Hz, 3.0e-2 at 771 Hz
    const double x = kPi * freqs[q] * h;
    EXPECT_LT(worst_amp[q], 1.1 * x * x / 3);
    EXPECT_LT(worst_phase[q], 3e-4);
  }
  // the 2nd-order Butterworth at 200 Hz of docs/sensors.md
  const AnalogFilterSettings b2 = analog_filter(AnalogFilterType::Butterworth, 2, 200);
  EXPECT_NEAR(20 * std::log10(std::abs(analog_filter_response(b2, 771))), -10 * std::log10(1 + std::pow(771.0 / 200, 4)), 1e-12);
  EXPECT_NEAR(20 * std::log10(std::abs(analog_filter_response(b2, 771))), -23.5, 0.05);
  EXPECT_NEAR(std::arg(analog_filter_response(b2, 50)) * 180 / kPi, -20.7, 0.05);
}

// The additive noise of a filtered channel enters before the filter: per sub-step with std
// sigma sqrt(substeps), held over the sub-step, i.e. the noise density sigma^2 T of the
// unfiltered sampler. The filter then leaves sigma sqrt(ENBW / (fs / 2)) at the sample, with the
// Butterworth noise bandwidth ENBW = fc (pi / 2n) / sin(pi / 2n). The unfiltered channels keep
// their per-sample draw of std sigma.
TEST(AntiAliasNoise, FilteredNoiseStdIsSigmaTimesRootOfTheNoiseBandwidthRatio) {
  const double T = 1e-3, fc = 200;
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 20);
  const Eigen::VectorXd w = op.xi.cwiseAbs2() * 1e-3, v = Eigen::VectorXd::Zero(20);
  for (int order : {2, 4}) {
    SensorSettings s;
    s.additive = true;
    s.filter[ChannelWTip] = analog_filter(AnalogFilterType::Butterworth, order, fc);
    s.filter[ChannelW3] = analog_filter(AnalogFilterType::Butterworth, order, fc);
    SensorModel sensor(op, s, T);
    const int K = 100000, k = sensor.filter_substeps();
    ASSERT_EQ(k, 8);
    double m1[5] = {}, m2[5] = {};
    const Measurement clean = SensorModel(op, SensorSettings{}).measure(0.1, 0.2, w, v);
    const double ref[5] = {clean.theta, clean.theta_d, clean.w_tip, clean.w_tip_d, clean.w3_tip};
    for (int i = 0; i < K; ++i) {
      for (int j = 0; j < k; ++j) sensor.feed_filters(0.1, 0.2, w, v);
      const Measurement m = sensor.measure(0.1, 0.2, w, v);
      const double q[5] = {m.theta, m.theta_d, m.w_tip, m.w_tip_d, m.w3_tip};
      for (int c = 0; c < 5; ++c) {
        m1[c] += q[c] - ref[c];
        m2[c] += (q[c] - ref[c]) * (q[c] - ref[c]);
      }
    }
    const double sig[5] = {s.sigma_theta, s.sigma_theta_d, s.sigma_w_tip, s.sigma_w_tip_d, s.sigma_w3};
    const double x = kPi / (2 * order), enbw = fc * x / std::sin(x), ratio = std::sqrt(enbw / (0.5 / T));
    for (int c = 0; c < 5; ++c) {
      const double mean = m1[c] / K, sd = std::sqrt(m2[c] / K - mean * mean);
      const bool filtered = c == ChannelWTip || c == ChannelW3;
      const double expect = sig[c] * (filtered ? ratio : 1.0);
      std::printf("order %d, %s: std %.4e, expected %.4e (ratio to sigma %.4f, sqrt(ENBW / (fs/2)) = %.4f)\n", order,
                  sensor_channel_name(c), sd, expect, sd / sig[c], filtered ? ratio : 1.0);
      EXPECT_NEAR(sd / expect, 1.0, 0.02) << sensor_channel_name(c);
      EXPECT_LT(std::abs(mean), 0.02 * sig[c]) << sensor_channel_name(c);
    }
  }
}

// The filters start at rest on the first measurement's values; with all filters off the sensor
// draws exactly as before (feed_filters does nothing).
TEST(AntiAliasNoise, FiltersStartAtRestAndOffMeansUnchanged) {
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 20);
  const Eigen::VectorXd w = op.xi.cwiseAbs2() * 1e-3, v = op.xi * 1e-2;
  SensorSettings s;
  s.filter[ChannelWTip] = analog_filter(AnalogFilterType::Bessel, 3, 150);
  SensorModel f(op, s, 1e-3), plain(op, SensorSettings{});
  const Measurement a = f.measure(0.1, 0.2, w, v), b = plain.measure(0.1, 0.2, w, v);
  EXPECT_EQ(a.w_tip, b.w_tip);  // at rest: C steady = 1 (to round-off: here exactly)
  for (int j = 0; j < 80; ++j) f.feed_filters(0.1, 0.2, w, v);
  EXPECT_NEAR(f.measure(0.1, 0.2, w, v).w_tip, b.w_tip, 1e-13 * std::abs(b.w_tip));
  SensorSettings n;
  n.additive = true;
  n.type = SensorType::Noisy;
  SensorModel x(op, n, 1e-3), y(op, n);
  for (int i = 0; i < 50; ++i) {
    for (int j = 0; j < 8; ++j) x.feed_filters(0.1, 0.2, w, v);
    const Measurement mx = x.measure(0.1, 0.2, w, v), my = y.measure(0.1, 0.2, w, v);
    ASSERT_EQ(mx.theta, my.theta);
    ASSERT_EQ(mx.w_tip, my.w_tip);
    ASSERT_EQ(mx.w3_tip, my.w3_tip);
  }
}

// In the loop (exponential plant, the damped smooth 1 kHz MPOC config, noise off): the sampled
// measured w_tip with a 2nd-order Butterworth at 200 Hz equals scipy's lsim (first-order hold,
// the filter from scipy.signal.butter) of the plant's w_tip at every sub-step, from rest on its
// first value. The plant's w_tip at the sub-steps comes from a second plant replaying the
// same held inputs (the same trajectory bit for bit: checked at the samples). A second replay
// with sub-steps 8 times finer shows the first-order hold's error on the arm's own signal.
TEST(AntiAliasLoop, SampledFilteredWTipEqualsScipyLsimOfTheSubStepTrajectory) {
  if (!have_scipy()) GTEST_SKIP() << "/usr/bin/python3 with scipy not available";
  const fs::path dir = test_support::make_temp_dir("anti_alias_loop");
  const SimulationConfig cfg = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/damped/smooth_1khz.yaml",
                                           {"simulation.t_end=0.3", "sensors.noise.enabled=false",
                                            "sensors.filter.w_tip.type=butterworth", "sensors.filter.w_tip.cutoff=200"});
  const double T = cfg.sampling_period;
  const SpatialOperator<double> op = make_operator(cfg);
  RealTimePath<> path = make_realtime_path(cfg, op);
  const Reference ref = make_reference(cfg.reference);
  const InputDisturbance dist = input_disturbance(cfg);
  const long steps = std::lround(cfg.t_end / T);
  std::vector<ArmInputs<double>> held;
  std::vector<double> measured, w_sample;
  {
    Plant plant(Model(arm_parameters(cfg)), op, cfg.integrator);
    plant.set_state(0.0, cfg.theta0, cfg.theta_d0);
    for (long k = 0; k <= steps; ++k) {
      const double t = plant.time();
      const Measurement m = path.measure(plant.theta(), plant.theta_d(), plant.w(), plant.w_t(), plant.theta_dd());
      measured.push_back(m.w_tip);
      w_sample.push_back(plant.w_tip());
      const auto c = path.command(t, m, ref.evaluate(t));
      path.advance_observer(m, c);
      ArmInputs<double> u;
      u.d1 = cfg.disturbance.d1;
      u.d2 = cfg.disturbance.d2;
      dist.apply(c.tau, c.F_b, u.tau, u.F_b);
      plant.set_inputs(u);
      held.push_back(u);
      if (k == 0) plant.set_state(0.0, cfg.theta0, cfg.theta_d0);
      if (k < steps) advance_sample(plant, path.sensor(), T);
    }
  }
  const int K = path.sensor().filter_substeps();
  ASSERT_EQ(K, 8);
  // the replays: the plant's w_tip at the sub-steps (fine = 1: the loop's own; 8: finer)
  auto replay = [&](int fine, bool check) {
    std::vector<double> u;
    Plant plant(Model(arm_parameters(cfg)), op, cfg.integrator);
    plant.set_state(0.0, cfg.theta0, cfg.theta_d0);
    const double h = path.sensor().filter_substep() / fine;
    for (long k = 0; k <= steps; ++k) {
      if (check) {
        EXPECT_EQ(plant.w_tip(), w_sample[static_cast<std::size_t>(k)]) << "sample " << k;
      }
      plant.set_inputs(held[static_cast<std::size_t>(k)]);
      if (k == 0) plant.set_state(0.0, cfg.theta0, cfg.theta_d0);
      u.push_back(plant.w_tip());
      if (k < steps)
        for (int i = 0; i < K * fine; ++i) {
          plant.advance(h);
          if (i < K * fine - 1) u.push_back(plant.w_tip());
        }
    }
    return u;
  };
  auto lsim = [&](const std::vector<double>& u, int per_sample) {
    {
      std::ofstream f(dir / "u.txt");
      f.precision(17);
      for (double x : u) f << x << "\n";
    }
    std::ostringstream py;
    py.precision(17);
    py << kScipyFilter << "u = np.loadtxt('" << (dir / "u.txt").string() << "')\n"
       << "b, a = design('butterworth', 2, 200.0)\n"
       << "t = np.arange(len(u)) * (" << T << " / " << per_sample << ")\n"
       << "_, y, _ = signal.lsim((b, a), u - u[0], t)\n"  // from rest on u[0] (unit DC gain)
       << "for x in (y + u[0])[::" << per_sample << "]: print('%.17g' % x)\n";
    std::istringstream in(python(py.str(), dir));
    std::vector<double> y;
    for (double x; in >> x;) y.push_back(x);
    return y;
  };
  const std::vector<double> y1 = lsim(replay(1, true), K), y8 = lsim(replay(8, false), 8 * K);
  ASSERT_EQ(y1.size(), measured.size());
  ASSERT_EQ(y8.size(), measured.size());
  double peak = 0, e1 = 0, e8 = 0, lag = 0;
  for (std::size_t k = 0; k < measured.size(); ++k) {
    peak = std::max(peak, std::abs(w_sample[k]));
    e1 = std::max(e1, std::abs(measured[k] - y1[k]));
    e8 = std::max(e8, std::abs(measured[k] - y8[k]));
    lag = std::max(lag, std::abs(measured[k] - w_sample[k]));
  }
  std::printf("sampled filtered w_tip vs lsim: max error %.2e m (sub-step trajectory), %.2e m (8x finer); peak |w_tip| "
              "%.2e m, filter effect max |measured - w_tip| %.2e m\n",
              e1, e8, peak, lag);
  EXPECT_LT(e1, 1e-9 * peak);
  EXPECT_LT(e8, 1e-3 * peak);
  EXPECT_GT(lag, 1e-2 * peak);  // the filter did something
}

// Bad keys name themselves; a cut-off above Nyquist is a warning; the block's own checks.
TEST(AntiAliasConfig, BadKeysAreNamedAndAboveNyquistIsAWarning) {
  struct Case {
    std::vector<std::string> set;
    std::string key, words;
  };
  const Case cases[] = {
      {{"sensors.filter.w_tip.type=butterworth", "sensors.filter.w_tip.order=5"}, "sensors.filter.w_tip.order", "1, 2, 3 or 4"},
      {{"sensors.filter.theta_d.order=0"}, "sensors.filter.theta_d.order", "1, 2, 3 or 4"},
      {{"sensors.filter.w3.cutoff=0"}, "sensors.filter.w3.cutoff", "finite and > 0"},
      {{"sensors.filter.w_tip_d.cutoff=-5"}, "sensors.filter.w_tip_d.cutoff", "finite and > 0"},
      {{"sensors.filter.substeps=0"}, "sensors.filter.substeps", "[1, 1024]"},
      {{"sensors.filter.substeps=1025"}, "sensors.filter.substeps", "[1, 1024]"},
      {{"sensors.filter.w_tip.type=bessel"}, "sensors.filter.w_tip.type", "sampled loop"},  // default: continuous PDS
      {{"controller.type=mpoc", "loop.mode=continuous", "observer.type=pde", "sensors.filter.theta.type=bessel"},
       "sensors.filter.theta.type", "sampled loop"},
  };
  for (const Case& c : cases) {
    try {
      load_config_string("", c.set, "cfg.yaml");
      ADD_FAILURE() << "no error for " << c.key;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), c.key) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.words), std::string::npos) << e.what();
    }
  }
  const std::string sampled = std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/damped/smooth_1khz.yaml";
  EXPECT_TRUE(config_warnings(load_config(sampled)).empty());
  const SimulationConfig hi =
      load_config(sampled, {"sensors.filter.w_tip.type=butterworth", "sensors.filter.w_tip.cutoff=600"});
  const std::vector<std::string> w = config_warnings(hi);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("sensors.filter.w_tip.cutoff"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("Nyquist"), std::string::npos) << w[0];
  EXPECT_TRUE(config_warnings(load_config(sampled, {"sensors.filter.w_tip.type=butterworth", "sensors.filter.w_tip.cutoff=500"})).empty());

  // the block: a filter needs the period; substeps in range; the previous configuration is kept
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 20);
  SensorSettings s;
  s.filter[ChannelWTip] = analog_filter(AnalogFilterType::Butterworth, 2, 200);
  SensorModel m;
  try {
    m.configure(op, s);
    ADD_FAILURE() << "no error without T";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.filter"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(m.configured());
  s.filter_substeps = 2000;
  try {
    m.configure(op, s, 1e-3);
    ADD_FAILURE() << "no error for substeps 2000";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.filter.substeps"), std::string::npos) << e.what();
  }
  s.filter_substeps = 8;
  s.filter[ChannelW3] = analog_filter(AnalogFilterType::Bessel, 7, 200);
  try {
    m.configure(op, s, 1e-3);
    ADD_FAILURE() << "no error for order 7";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.filter.w3.order"), std::string::npos) << e.what();
  }
  s.filter[ChannelW3] = AnalogFilterSettings{};
  m.configure(op, s, 1e-3);
  EXPECT_TRUE(m.filtered());
  EXPECT_EQ(m.filter_substep(), 1e-3 / 8);
  EXPECT_THROW(m.configure(op, s, 0.0), std::invalid_argument);
  EXPECT_TRUE(m.filtered());  // kept
}
