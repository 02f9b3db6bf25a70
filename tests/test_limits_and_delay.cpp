// Actuator saturation and rate limits, sensor delay and quantisation (issue 9, docs/model.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/sensors/sensor_model.hpp"

using namespace flexarm;

namespace {
std::vector<SampleRecord> run(const SimulationConfig& cfg) {
  std::vector<SampleRecord> out;
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>(
                           [&](const SampleRecord& r, const Plant&) { out.push_back(r); }));
  return out;
}

// A sampled PDS loop that is stable at T = 1 ms: a motor-sized hub (I_h = 1 kg m^2) and soft gains
// (the paper's gains need T < 10 us with its 0.01 kg m^2 hub, docs/pds-sampling.md); horizontal
// plane (g = 0), so that the small torque limits below do not let the arm fall.
const char* kSampledPds =
    "plant: {hub_inertia: 1.0, gravity: 0}\n"
    "controller: {type: pds, pds: {kp: 400, kd: 60, kpw: 0, kdw: 20, ksw: 0, continuous: false}}\n"
    "reference: {type: quintic, start: 0, target: 0.5, t0: 0.05, duration: 0.5}\n"
    "observer: {type: pde}\nsimulation: {t_end: 1.0}\nsampling: {period: 1.0e-3}\n";
}  // namespace

// |tau| <= tau_max, |F_b| <= F_max and |u_k - u_{k-1}| <= rate T at every sample, and the
// `saturated` bits say which limit acted.
TEST(ActuatorLimits, SaturationAndRateLimitsRespectedAtEverySample) {
  const SimulationConfig cfg = load_config_string(std::string(kSampledPds) +
                                                  "actuators: {tau_max: 15, F_max: 0.05, tau_rate_max: 200, F_rate_max: 5}\n");
  const std::vector<SampleRecord> rs = run(cfg);
  const double T = cfg.sampling_period;
  int bits = 0;
  double max_dtau = 0, max_dF = 0, max_tau = 0, max_F = 0;
  for (std::size_t k = 0; k < rs.size(); ++k) {
    const SampleRecord& r = rs[k];
    const double prev_tau = k ? rs[k - 1].tau : 0.0, prev_F = k ? rs[k - 1].F_b : 0.0;  // actuators start at 0
    max_tau = std::max(max_tau, std::abs(r.tau));
    max_F = std::max(max_F, std::abs(r.F_b));
    max_dtau = std::max(max_dtau, std::abs(r.tau - prev_tau));
    max_dF = std::max(max_dF, std::abs(r.F_b - prev_F));
    bits |= r.saturated;
  }
  std::printf("max |tau| %.6f (15), max |F_b| %.6f (0.05), max |dtau| %.9f (%.9f), max |dF| %.9f (%.9f), bits %d\n", max_tau,
              max_F, max_dtau, 200 * T, max_dF, 5 * T, bits);
  EXPECT_LE(max_tau, 15.0);
  EXPECT_LE(max_F, 0.05);
  EXPECT_LE(max_dtau, 200 * T * (1 + 1e-12));
  EXPECT_LE(max_dF, 5 * T * (1 + 1e-12));
  EXPECT_EQ(bits & 1, 1) << "tau_max never acted: the test does not test it";
  EXPECT_EQ(bits & 4, 4) << "tau_rate_max never acted";
  EXPECT_EQ(bits & 8, 8) << "F_rate_max never acted";
}

// Without limits the same loop commands more than the limits above (so the test above is not vacuous)
TEST(ActuatorLimits, UnlimitedLoopExceedsTheLimits) {
  const std::vector<SampleRecord> rs = run(load_config_string(kSampledPds));
  double max_tau = 0, max_dtau = 0;
  for (std::size_t k = 1; k < rs.size(); ++k) {
    max_tau = std::max(max_tau, std::abs(rs[k].tau));
    max_dtau = std::max(max_dtau, std::abs(rs[k].tau - rs[k - 1].tau));
    EXPECT_EQ(rs[k].saturated, 0);
  }
  EXPECT_GT(max_tau, 15.0);
  EXPECT_GT(max_dtau, 0.2);
}

TEST(ActuatorLimits, RateLimitsRejectedForLawsInsideTheResidual) {
  try {
    (void)load_config_string("actuators: {tau_rate_max: 10}\n");  // default: continuous PDS
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("actuators.tau_rate_max"), std::string::npos) << e.what();
  }
}

// sensors.delay = k: the output at sample n is the undelayed output of sample n - k (bit for bit),
// the first measurement held before; quantisation gives integer multiples of the LSB within LSB/2.
TEST(SensorDelay, ShiftsTheMeasurementByExactlyKSamples) {
  const ChebyshevOperator<double> op(1.0, 12);
  SensorSettings s;
  s.type = SensorType::Noisy;
  SensorModel direct(op, s);
  s.delay = 3;
  SensorModel delayed(op, s);
  std::vector<Measurement> a, b;
  Eigen::VectorXd w(12), v(12);
  for (int n = 0; n < 20; ++n) {
    for (int j = 0; j < 12; ++j) {
      w(j) = 1e-3 * std::sin(0.3 * n + j);
      v(j) = 1e-2 * std::cos(0.2 * n - j);
    }
    a.push_back(direct.measure(0.1 * n, 0.2 * n, w, v));
    b.push_back(delayed.measure(0.1 * n, 0.2 * n, w, v));
  }
  for (int n = 0; n < 20; ++n) {
    const Measurement& ref = a[n >= 3 ? n - 3 : 0];
    EXPECT_EQ(b[n].theta, ref.theta) << n;
    EXPECT_EQ(b[n].theta_d, ref.theta_d) << n;
    EXPECT_EQ(b[n].w_tip, ref.w_tip) << n;
    EXPECT_EQ(b[n].w_tip_d, ref.w_tip_d) << n;
    EXPECT_EQ(b[n].w3_tip, ref.w3_tip) << n;
  }
}

TEST(SensorQuantisation, MultiplesOfTheLsbWithinHalfAnLsb) {
  const ChebyshevOperator<double> op(1.0, 12);
  SensorSettings s;
  SensorModel exact(op, s);
  s.lsb_theta = 1e-3;
  s.lsb_theta_d = 1e-2;
  s.lsb_w_tip = 1e-5;
  s.lsb_w_tip_d = 1e-4;
  s.lsb_w3 = 0.5;
  SensorModel q(op, s);
  Eigen::VectorXd w(12), v(12);
  for (int n = 0; n < 50; ++n) {
    for (int j = 0; j < 12; ++j) {
      w(j) = 1e-3 * std::sin(0.37 * n + j) * op.xi(j) * op.xi(j);
      v(j) = 1e-2 * std::cos(0.21 * n - j) * op.xi(j);
    }
    const Measurement e = exact.measure(0.0137 * n, -0.071 * n, w, v), m = q.measure(0.0137 * n, -0.071 * n, w, v);
    const double vals[5][3] = {{e.theta, m.theta, s.lsb_theta},
                               {e.theta_d, m.theta_d, s.lsb_theta_d},
                               {e.w_tip, m.w_tip, s.lsb_w_tip},
                               {e.w_tip_d, m.w_tip_d, s.lsb_w_tip_d},
                               {e.w3_tip, m.w3_tip, s.lsb_w3}};
    for (const auto& c : vals) {
      const double k = c[1] / c[2];
      EXPECT_NEAR(k, std::round(k), 1e-9) << "not a multiple of the LSB";
      EXPECT_LE(std::abs(c[1] - c[0]), 0.5 * c[2] * (1 + 1e-12));
    }
  }
}

// The sampled PDS loop with its observer under a 2-sample delay and quantisation stays bounded
// and still reaches the target (a slower, lagged loop, not a different one).
TEST(SensorDelay, SampledPdsWithDelayAndQuantisationStaysBounded) {
  const std::string q = "sensors: {delay: 2, quantisation: {theta: 1.0e-4, theta_d: 1.0e-3, w_tip: 1.0e-5, w_tip_d: 1.0e-4, w3: 0.01}}\n";
  const std::vector<SampleRecord> base = run(load_config_string(kSampledPds));
  const std::vector<SampleRecord> rs = run(load_config_string(std::string(kSampledPds) + q));
  double max_w = 0, max_z = 0;
  for (const SampleRecord& r : rs) {
    max_w = std::max(max_w, std::abs(r.w_tip));
    max_z = std::max(max_z, std::abs(r.w_tip - r.w_tip_hat));
  }
  const double e_end = rs.back().theta - 0.5, e_base = base.back().theta - 0.5;
  std::printf("delay 2 + quantisation: theta(1) - target = %.3e rad (undelayed %.3e), max |w(l)| = %.3e m, max |w(l) - w_hat(l)| = %.3e m\n",
              e_end, e_base, max_w, max_z);
  EXPECT_LT(std::abs(e_end), 0.02);
  EXPECT_LT(max_w, 0.05);
  EXPECT_LT(max_z, 0.15);  // the initial estimate error is 0.10 m
}
