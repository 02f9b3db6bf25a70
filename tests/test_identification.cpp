// Parameter identification (flexarm_identify): replay, noise-free and noisy fits, the
// identifiability report, the run-data reader; excitation signals (inputs.type chirp |
// multisine) against independent truth.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "flexarm/control/excitation.hpp"
#include "flexarm/identify/frequency_start.hpp"
#include "flexarm/identify/identification.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/input_table.hpp"
#include "flexarm/loop/closed_loop.hpp"

namespace fs = std::filesystem;
using namespace flexarm;
using flexarm::test_support::make_temp_dir;
using flexarm::test_support::write_file;

namespace {

using test_support::kPi;

// A short identification experiment: 0.2 s, N = 6, T = 2 ms, multisine on both inputs
// (independent phases), no gravity. One simulation takes ~0.1 s.
const char* kExperiment =
    "plant: {gravity: 0}\n"
    "discretization: {method: chebyshev, nodes: 6}\n"
    "integrator: {type: ida, rtol: 1.0e-9, atol: 1.0e-10}\n"
    "sampling: {period: 2.0e-3}\n"
    "simulation: {t_end: 0.2}\n"
    "controller: {type: none}\n"
    "observer: {type: none}\n"
    "inputs:\n"
    "  type: multisine\n"
    "  multisine: {amplitude_tau: 1.0, amplitude_F_b: 0.5, f_min: 2, f_max: 30, count: 6, seed: 3}\n";

SimulationConfig experiment(const std::vector<std::string>& overrides = {}) {
  return load_config_string(kExperiment, overrides, "experiment");
}

/// Simulates the experiment with `flexarm-sim run`'s loop and returns the recorded run.
RunData record(const SimulationConfig& cfg) {
  RunData d;
  d.path = "<simulated>";
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& s, const Plant&) {
                    d.t.push_back(s.t);
                    d.tau.push_back(s.tau);
                    d.F_b.push_back(s.F_b);
                    d.theta.push_back(s.theta);
                    d.w_tip.push_back(s.w_tip);
                    d.w3_tip.push_back(s.w3_tip);
                  }));
  return d;
}

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

/// adds sigma = level * RMS(channel) Gaussian noise (own Box-Muller: same numbers everywhere);
/// a one-element vector {1} gets sigma = level
void add_noise(std::vector<double>& v, double level, std::mt19937_64& gen) {
  const double sigma = level * rms(v);
  if (v.size() == 1) {
    auto u = [&gen]() { return (static_cast<double>(gen() >> 11) + 0.5) * 0x1.0p-53; };
    const double a = u(), b = u();
    v[0] += sigma * std::sqrt(-2.0 * std::log(a)) * std::cos(2 * kPi * b);
    return;
  }
  auto u = [&gen]() { return (static_cast<double>(gen() >> 11) + 0.5) * 0x1.0p-53; };
  for (std::size_t i = 1; i < v.size(); ++i) {  // row 0 is the known initial state
    const double a = u(), b = u();
    v[i] += sigma * std::sqrt(-2.0 * std::log(a)) * std::cos(2 * kPi * b);
  }
}

const ParameterEstimate& estimate(const FitResult& r, const std::string& name) {
  for (const auto& e : r.parameters)
    if (e.name == name) return e;
  throw std::runtime_error("no estimate for " + name);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Replay

TEST(IdentifyReplay, ReproducesTheRecordedRunExactly) {
  // the replay (zero-order hold per CSV row) is the loop of `flexarm-sim run` with
  // controller.type none: at the true parameters it gives the recorded outputs bit for bit
  const SimulationConfig cfg = experiment();
  const RunData d = record(cfg);
  ASSERT_EQ(d.t.size(), 101u);
  const ReplayOutputs y = replay_inputs(cfg, d.t, d.tau, d.F_b, true);
  ASSERT_EQ(y.theta.size(), d.t.size());
  for (std::size_t i = 0; i < d.t.size(); ++i) {
    ASSERT_EQ(y.theta[i], d.theta[i]) << i;
    ASSERT_EQ(y.w_tip[i], d.w_tip[i]) << i;
    ASSERT_EQ(y.w3_tip[i], d.w3_tip[i]) << i;
  }
  // and it is not trivially so: another EI gives other outputs
  SimulationConfig other = cfg;
  other.plant.EI *= 1.01;
  const ReplayOutputs z = replay_inputs(other, d.t, d.tau, d.F_b, false);
  EXPECT_GT(std::abs(z.w_tip[80] - d.w_tip[80]), 1e-3 * rms(d.w_tip));
}

/// RMS over the samples of (sensitivity - reference), relative to the RMS of the reference, for each
/// parameter and channel (theta, w_tip, w3_tip): IDAS forward sensitivities of one replay against
/// central differences of full replays at ln p +- h and +- h / 2, Richardson-extrapolated
/// ((4 D(h / 2) - D(h)) / 3: the h^2 term, ~15 h^2 relative here, cancels)
std::vector<std::vector<double>> sensitivity_errors(const SimulationConfig& cfg, const std::vector<std::string>& names, double h) {
  const RunData d = record(cfg);
  const ReplayOutputs y = replay_inputs(cfg, d.t, d.tau, d.F_b, true, names);
  EXPECT_EQ(y.d_theta.size(), names.size());
  auto at = [&](const std::string& name, double f) {
    SimulationConfig c = cfg;
    plant_parameter(c.plant, name) *= f;
    return replay_inputs(c, d.t, d.tau, d.F_b, true);
  };
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const ReplayOutputs p1 = at(names[i], std::exp(h)), m1 = at(names[i], std::exp(-h));
    const ReplayOutputs p2 = at(names[i], std::exp(h / 2)), m2 = at(names[i], std::exp(-h / 2));
    const std::vector<double> ReplayOutputs::*ch[] = {&ReplayOutputs::theta, &ReplayOutputs::w_tip, &ReplayOutputs::w3_tip};
    const std::vector<const std::vector<double>*> s = {&y.d_theta[i], &y.d_w_tip[i], &y.d_w3_tip[i]};
    out.emplace_back();
    for (std::size_t c = 0; c < s.size(); ++c) {
      std::vector<double> ref(d.t.size()), err(d.t.size());
      for (std::size_t k = 0; k < d.t.size(); ++k) {
        const double d1 = ((p1.*ch[c])[k] - (m1.*ch[c])[k]) / (2 * h), d2 = ((p2.*ch[c])[k] - (m2.*ch[c])[k]) / h;
        ref[k] = (4 * d2 - d1) / 3;
        err[k] = (*s[c])[k] - ref[k];
      }
      out.back().push_back(rms(ref) > 0 ? rms(err) / rms(ref) : 1.0);
    }
  }
  return out;
}

/// the accurate comparison: every fitted parameter, damping on so that kv and air matter; every
/// state in the local error test (all modes resolved, so the central differences are accurate
/// too); the test experiment's first t_end seconds (one IDAS re-initialisation with s, s' carried
/// across per 2-ms sample); extrapolated central differences with h = 1e-3, 5e-4 in ln p.
/// Returns the largest relative error over the parameters and channels (all printed).
double accurate_sensitivity_error(int nodes, double t_end) {
  SimulationConfig cfg = experiment({"plant.kelvin_voigt=5e-5", "plant.air_damping=5", "simulation.t_end=" + std::to_string(t_end),
                                     "discretization.nodes=" + std::to_string(nodes), "integrator.error_test_positions_only=false",
                                     "integrator.rtol=1e-11", "integrator.atol=1e-13"});
  const std::vector<std::string> names = {"EI", "rho_A", "tip_mass", "hub_inertia", "kelvin_voigt", "air_damping"};
  const auto e = sensitivity_errors(cfg, names, 1e-3);
  double worst = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::cout << names[i] << ": relative RMS error theta " << e[i][0] << ", w_tip " << e[i][1] << ", w3_tip " << e[i][2] << "\n";
    for (double v : e[i]) worst = std::max(worst, v);
  }
  return worst;
}

TEST(IdentifyReplay, ForwardSensitivitiesMatchCentralDifferences) {
  // N = 4, 10 ms (5 re-initialisations; 30 ms: worst 1.7e-6, hub_inertia w3_tip)
  EXPECT_LT(accurate_sensitivity_error(4, 0.01), 1e-5);
}

TEST(LongIdentifyReplay, ForwardSensitivitiesMatchCentralDifferencesOnTheTestExperimentsGrid) {
  // N = 6 as the test experiment, 30 ms: measured worst 3.5e-5 (hub_inertia, w3_tip), below 1e-5
  // for the other parameters' theta and w_tip (docs/identification.md)
  EXPECT_LT(accurate_sensitivity_error(6, 0.03), 1e-4);
}

// ---------------------------------------------------------------------------------------------
// Fits

TEST(Identify, NoiseFreeDataRecoversTheParametersFrom30PercentOff) {
  const SimulationConfig truth = experiment();
  const RunData d = record(truth);
  SimulationConfig start = truth;
  start.plant.EI *= 1.3;
  start.plant.rho_A *= 1.3;
  start.plant.tip_mass *= 1.3;
  start.plant.hub_inertia *= 1.3;
  start.identify.init = IdentifyInit::Config;  // the time-domain fit alone (the frequency start: tests below)
  start.identify.function_tolerance = 1e-14;
  start.identify.parameter_tolerance = 1e-12;
  start.identify.gradient_tolerance = 1e-16;
  start.identify.floor_factor = 0;  // past the integrator's noise floor: at the truth the replay is the recording bit for bit
  // central differences: the sensitivities of the positions-only integration agree with the
  // differences to ~1e-3 only (docs/identification.md); with them this fit ends at a residual
  // RMS of 1.2e-6 (5e-6 of the initial), below the floor but not at the bit-exact truth
  start.identify.gradient = IdentifyGradient::Central;
  const FitResult r = fit_parameters(start, d);
  ASSERT_EQ(r.parameters.size(), 4u);
  for (const auto& e : r.parameters) {
    const double t = plant_parameter(const_cast<Parameters&>(truth.plant), e.name);
    EXPECT_NEAR(e.value / t - 1.0, 0.0, 1e-6) << e.name << " = " << e.value << " (truth " << t << ")";
    EXPECT_TRUE(e.identifiable) << e.name << ": " << e.note;
    EXPECT_NEAR(e.initial / t, 1.3, 1e-12);
  }
  EXPECT_TRUE(r.all_identifiable);
  EXPECT_TRUE(r.covariance_ok);
  EXPECT_LT(r.rms_final, 1e-6 * r.rms_initial);
  EXPECT_EQ(r.fitted.EI, estimate(r, "EI").value);
  EXPECT_EQ(r.fitted.length, truth.plant.length);  // not fitted: unchanged
}

TEST(Identify, StopsAtTheIntegratorsNoiseFloorWithFewerSimulations) {
  // the same fit with the default identify.floor_factor: it stops once the cost reaches the cost
  // of the integrator's own error (atol 1e-10 against a w_tip RMS of 1.5e-4), i.e. with the
  // parameters at that error's level, in fewer simulations than the fit past it
  const SimulationConfig truth = experiment();
  const RunData d = record(truth);
  SimulationConfig start = truth;
  for (const char* n : {"EI", "rho_A", "tip_mass", "hub_inertia"}) plant_parameter(start.plant, n) *= 1.3;
  start.identify.init = IdentifyInit::Config;
  start.identify.function_tolerance = 1e-14;
  start.identify.parameter_tolerance = 1e-12;
  start.identify.gradient_tolerance = 1e-16;
  const FitResult floor = fit_parameters(start, d);
  start.identify.floor_factor = 0;
  const FitResult past = fit_parameters(start, d);
  EXPECT_TRUE(floor.converged);
  EXPECT_GT(floor.cost_floor, 0);
  EXPECT_EQ(past.cost_floor, 0);
  const double cost = 0.5 * floor.rms_final * floor.rms_final * static_cast<double>(floor.residuals);
  EXPECT_LT(cost, 10 * floor.cost_floor);  // stopped near the floor (the last step may overshoot it)
  EXPECT_LT(floor.simulations, past.simulations);
  for (const auto& e : floor.parameters) {
    const double t = plant_parameter(const_cast<Parameters&>(truth.plant), e.name);
    EXPECT_NEAR(e.value / t - 1.0, 0.0, 1e-4) << e.name;
  }
  std::cout << "floor " << floor.cost_floor << ", cost " << cost << ", simulations " << floor.simulations << " vs " << past.simulations
            << "\n";
}

TEST(Identify, OnePercentNoiseEstimatesWithinThreeSigmaAndTwoPercent) {
  const SimulationConfig truth = experiment();
  RunData d = record(truth);
  std::mt19937_64 gen(20261212);
  add_noise(d.theta, 0.01, gen);
  add_noise(d.w_tip, 0.01, gen);
  SimulationConfig start = truth;
  start.plant.EI *= 1.3;
  start.plant.rho_A *= 1.3;
  start.plant.tip_mass *= 1.3;
  start.plant.hub_inertia *= 1.3;
  const FitResult r = fit_parameters(start, d);
  std::cout << format_fit_report(r);  // the measured numbers, for the log
  // residual variance: the residuals are normalised by the channel RMS, the noise is 1 % of it
  EXPECT_NEAR(std::sqrt(r.residual_variance), 0.01, 0.002);
  for (const auto& e : r.parameters) {
    const double t = plant_parameter(const_cast<Parameters&>(truth.plant), e.name);
    EXPECT_GT(e.std_dev, 0) << e.name;
    EXPECT_LT(std::abs(e.value - t), 3 * e.std_dev) << e.name << " = " << e.value << " +- " << e.std_dev << " (truth " << t << ")";
    EXPECT_LT(std::abs(e.value / t - 1), 0.02) << e.name << " = " << e.value << " (truth " << t << ")";
    EXPECT_TRUE(e.identifiable) << e.name << ": " << e.note;
  }
}

// ---------------------------------------------------------------------------------------------
// Frequency-domain start (issue 17)

TEST(FrequencyStart, SpectralPeaksOfKnownDampedTonesWithinTheResolution) {
  // independent truth: a sum of two damped tones (each re-excited every 0.1 s) plus a slow
  // forced component, sampled as the recorded runs (T = 2 ms, 0.5 s)
  const double dt = 2e-3;
  const std::size_t n = 250;
  const double f1 = 71.3, z1 = 0.01, f2 = 187.9, z2 = 0.005;
  std::vector<double> y(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = k * dt, tr = std::fmod(t, 0.1);
    y[k] = 0.3 * std::sin(2 * kPi * 6 * t) + std::exp(-z1 * 2 * kPi * f1 * tr) * std::sin(2 * kPi * f1 * t) +
           0.3 * std::exp(-z2 * 2 * kPi * f2 * tr) * std::sin(2 * kPi * f2 * t + 0.4);
  }
  const std::vector<MeasuredMode> p = spectral_peaks(y, dt, 30.0, 2);
  ASSERT_EQ(p.size(), 2u);
  const double resolution = 1.0 / (n * dt);  // 2 Hz
  EXPECT_LT(std::abs(p[0].freq_hz - f1), 0.25 * resolution) << p[0].freq_hz;
  EXPECT_LT(std::abs(p[1].freq_hz - f2), 0.25 * resolution) << p[1].freq_hz;
  std::cout << "peaks: " << p[0].freq_hz << " Hz zeta " << p[0].damping << ", " << p[1].freq_hz << " Hz zeta " << p[1].damping << "\n";
}

TEST(FrequencyStart, SyntheticRunGivesTheModelFrequenciesAndMapsBackToEI) {
  // the run of the test experiment: its w_tip spectrum peaks at the model's own free-hub
  // frequencies (flexarm-sim modes); matching them from EI -20 % returns the generating EI
  const SimulationConfig truth = experiment({"simulation.t_end=0.5"});
  const RunData d = record(truth);
  const std::vector<double> f_true = free_hub_frequencies_hz(truth, truth.plant, 2);
  SimulationConfig start = truth;
  start.plant.EI *= 0.8;
  const FrequencyStart fs = frequency_start(start, d, {"EI"});
  std::cout << "frequency start: " << fs.note << "\n";
  ASSERT_TRUE(fs.used) << fs.note;
  const double resolution = 1.0 / (d.t.back() - d.t.front());
  ASSERT_GE(fs.measured.size(), 1u);
  for (std::size_t k = 0; k < fs.measured.size(); ++k) {
    const double f = f_true[static_cast<std::size_t>(fs.mode_index[k] - 1)];
    std::cout << "mode " << fs.mode_index[k] << ": measured " << fs.measured[k].freq_hz << " Hz, model " << f << " Hz\n";
    EXPECT_LT(std::abs(fs.measured[k].freq_hz - f), resolution) << "mode " << fs.mode_index[k];
  }
  // f ~ sqrt(EI): the EI error (a least-squares match of ln f) is at most about twice the
  // largest relative error of the matched frequencies
  double rel_f = 0;
  for (std::size_t k = 0; k < fs.measured.size(); ++k)
    rel_f = std::max(rel_f, std::abs(fs.measured[k].freq_hz / f_true[static_cast<std::size_t>(fs.mode_index[k] - 1)] - 1));
  std::cout << "EI from the frequencies: " << fs.start.EI << " (truth " << truth.plant.EI << ")\n";
  EXPECT_LT(std::abs(fs.start.EI / truth.plant.EI - 1), 2.5 * rel_f + 1e-9);
  EXPECT_LT(std::abs(fs.start.EI / truth.plant.EI - 1), 2 * resolution / f_true[0]);
}

TEST(Identify, MixedDirectionStartsThatFailedWithoutTheFrequencyStartConverge) {
  // docs/identification.md (before issue 17): EI alone from 4000 stopped at 3855; four
  // parameters from (+11 %, +7 %, +10 %, +50 %) ended at a wrong hub inertia
  const SimulationConfig truth = experiment();
  const RunData d = record(truth);
  SimulationConfig one = truth;
  one.identify.fit = "EI";
  one.plant.EI = 4000;
  const FitResult r1 = fit_parameters(one, d);
  EXPECT_NEAR(estimate(r1, "EI").value / truth.plant.EI, 1.0, 1e-6) << format_fit_report(r1);
  SimulationConfig four = truth;
  four.plant.EI *= 1.11;
  four.plant.rho_A *= 1.07;
  four.plant.tip_mass *= 1.10;
  four.plant.hub_inertia *= 1.5;
  const FitResult r4 = fit_parameters(four, d);
  std::cout << format_fit_report(r4);
  for (const auto& e : r4.parameters) {
    const double t = plant_parameter(const_cast<Parameters&>(truth.plant), e.name);
    EXPECT_NEAR(e.value / t, 1.0, 1e-4) << e.name;
  }
  // and the same start with identify.init config is the old behaviour: a wrong minimum
  four.identify.init = IdentifyInit::Config;
  four.identify.max_iterations = 15;
  const FitResult rc = fit_parameters(four, d);
  EXPECT_GT(rc.rms_final, 1e3 * r4.rms_final) << format_fit_report(rc);
}

TEST(Identify, DampedArmFittedWithDampingFromAMixedStart) {
  // Kelvin-Voigt damping in the data (zeta_1 ~ 1 %), 1 % noise; kv fitted with the rest
  const SimulationConfig truth = experiment({"plant.kelvin_voigt=5e-5"});
  RunData d = record(truth);
  std::mt19937_64 gen(17);
  add_noise(d.theta, 0.01, gen);
  add_noise(d.w_tip, 0.01, gen);
  SimulationConfig start = truth;
  start.identify.fit = "EI,rho_A,tip_mass,hub_inertia,kv";
  start.plant.EI *= 1.2;
  start.plant.rho_A *= 0.8;
  start.plant.tip_mass *= 1.15;
  start.plant.hub_inertia *= 0.75;
  start.plant.kelvin_voigt = 0;  // the frequency stage supplies the start
  const FitResult r = fit_parameters(start, d);
  std::cout << format_fit_report(r);
  EXPECT_GT(estimate(r, "kelvin_voigt").start, 0.0);
  for (const auto& e : r.parameters) {
    const double t = plant_parameter(const_cast<Parameters&>(truth.plant), e.name);
    EXPECT_LT(std::abs(e.value - t), 2 * e.std_dev) << e.name << " = " << e.value << " +- " << e.std_dev << " (truth " << t << ")";
  }
}

TEST(Identify, MultiStartKeepsTheBestAndCountsTheStartsThatReachedIt) {
  const SimulationConfig truth = experiment();
  const RunData d = record(truth);
  SimulationConfig start = truth;
  start.plant.EI *= 1.2;
  start.plant.rho_A *= 0.9;
  start.identify.starts = 3;
  start.identify.jobs = 2;
  start.identify.seed = 5;
  start.identify.max_iterations = 20;
  const FitResult r = fit_parameters(start, d);
  std::cout << format_fit_report(r);
  ASSERT_EQ(r.starts.size(), 3u);
  // the kept start has the lowest cost, and reached_best counts the starts that end at it
  int reached = 0;
  for (const auto& s : r.starts) {
    ASSERT_TRUE(s.error.empty()) << s.error;
    EXPECT_GE(s.cost, r.starts[static_cast<std::size_t>(r.best_start)].cost);
    bool same = true;
    for (std::size_t i = 0; i < s.estimate.size(); ++i) same = same && std::abs(std::log(s.estimate[i] / r.parameters[i].value)) < 1e-3;
    EXPECT_EQ(s.reached_best, same);
    reached += same;
  }
  EXPECT_EQ(r.reached_best, reached);
  EXPECT_GE(r.reached_best, 1);
  for (const auto& e : r.parameters) {
    const double t = plant_parameter(const_cast<Parameters&>(truth.plant), e.name);
    EXPECT_NEAR(e.value / t, 1.0, 1e-5) << e.name;
  }
  // the extra starts differ from the config's and from each other (seeded factors)
  EXPECT_NE(r.starts[1].start[0], r.starts[2].start[0]);
  // no warning when the other minima (if any) cost much more than the kept one
  for (const auto& s : r.starts)
    if (!s.reached_best && s.cost > 2 * r.starts[static_cast<std::size_t>(r.best_start)].cost) {
      EXPECT_TRUE(r.warnings.empty());
    }
}

// The target study of issue 17 on the test experiment (label long: 21 fits): 20 random starts,
// every parameter independently x U(0.7, 1.3), noise-free data; >= 19 within 0.1 %.
TEST(LongIdentify, TwentyRandomStartsNoiseFree) {
  const SimulationConfig truth = experiment();
  const RunData d = record(truth);
  SimulationConfig start = truth;
  start.identify.starts = 21;  // start 1 is the truth itself
  start.identify.start_spread = 0.3;
  start.identify.jobs = 2;
  const FitResult r = fit_parameters(start, d);
  std::cout << format_fit_report(r);
  int good = 0;
  for (std::size_t k = 1; k < r.starts.size(); ++k) {
    bool ok = r.starts[k].error.empty();
    for (std::size_t i = 0; ok && i < r.parameters.size(); ++i)
      ok = std::abs(r.starts[k].estimate[i] / plant_parameter(const_cast<Parameters&>(truth.plant), r.parameters[i].name) - 1) < 1e-3;
    good += ok;
  }
  std::cout << good << " of 20 random starts within 0.1 % of the truth\n";
  EXPECT_GE(good, 19);
}

TEST(Identify, HubInertiaOfAnEffectivelyLockedHubIsReportedNotIdentifiable) {
  // I_h = 1000 kg m^2: the hub barely turns (theta ~ 1e-5 rad, below the 1e-3 rad encoder
  // noise), the beam responds to F_b as if clamped; I_h cannot be told from the data, EI can
  const SimulationConfig truth = experiment({"plant.hub_inertia=1000"});
  RunData d = record(truth);
  EXPECT_LT(rms(d.theta), 1e-4);
  std::mt19937_64 gen(7);
  for (std::size_t i = 1; i < d.theta.size(); ++i) {  // absolute encoder noise, sigma = 1e-3 rad
    std::vector<double> one = {1.0};
    add_noise(one, 1e-3, gen);
    d.theta[i] += one[0] - 1.0;
  }
  add_noise(d.w_tip, 0.01, gen);
  SimulationConfig start = truth;
  start.identify.fit = "EI,hub_inertia";
  start.plant.hub_inertia = 1500;  // EI starts at the truth: the output error is far from convex in EI
  start.identify.bounds.hub_inertia = {100, 1e4};
  start.identify.max_iterations = 5;
  const FitResult r = fit_parameters(start, d);
  std::cout << format_fit_report(r);
  EXPECT_FALSE(r.all_identifiable);
  EXPECT_FALSE(estimate(r, "hub_inertia").identifiable);
  EXPECT_FALSE(estimate(r, "hub_inertia").note.empty());
  EXPECT_TRUE(estimate(r, "EI").identifiable) << estimate(r, "EI").note;
  EXPECT_NEAR(estimate(r, "EI").value / truth.plant.EI, 1.0, 0.02);
  const std::string report = format_fit_report(r);
  EXPECT_NE(report.find("WARNING: plant.hub_inertia is not identifiable"), std::string::npos) << report;
  EXPECT_EQ(report.find("WARNING: plant.EI"), std::string::npos) << report;
  const std::string yaml = fitted_config_yaml(start, r, "run.csv");
  EXPECT_NE(yaml.find("plant.hub_inertia = "), std::string::npos);
  EXPECT_NE(yaml.find("NOT IDENTIFIABLE"), std::string::npos);
}

TEST(Identify, BoundsAreRespectedAndAStartOutsideThemIsAnError) {
  const SimulationConfig truth = experiment();
  const RunData d = record(truth);
  SimulationConfig start = truth;
  start.identify.fit = "EI";
  start.plant.EI = 4400;
  start.identify.bounds.EI = {3000, 4450};  // the truth 4500 is outside: the estimate ends on the bound
  start.identify.max_iterations = 10;
  const FitResult r = fit_parameters(start, d);
  EXPECT_NEAR(estimate(r, "EI").value, 4450, 1e-9 * 4450);
  EXPECT_TRUE(estimate(r, "EI").at_bound);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("plant.EI"), std::string::npos) << r.warnings[0];
  start.plant.EI = 5000;
  EXPECT_THROW(fit_parameters(start, d), std::invalid_argument);
}

TEST(Identify, SensitivitiesNeedIdaAndTheFullModelTheErrorNamesTheKey) {
  const SimulationConfig truth = experiment();
  const RunData d = record(truth);
  for (const char* o : {"integrator.type=generalized_alpha", "plant.model=modal"}) {
    SimulationConfig c = experiment({o, "plant.modes=3", "integrator.step=1e-4"});
    try {
      fit_parameters(c, d);
      ADD_FAILURE() << o << ": no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("identify.gradient"), std::string::npos) << e.what();
    }
    c.identify.gradient = IdentifyGradient::Central;  // central differences work with any plant
    c.identify.fit = "EI";
    c.identify.max_iterations = 1;
    EXPECT_NO_THROW(fit_parameters(c, d)) << o;
  }
}

TEST(Identify, FittedConfigReadsBackWithTheEstimates) {
  SimulationConfig cfg = experiment();
  FitResult r;
  r.fitted = cfg.plant;
  r.fitted.EI = 4321.125;
  r.fitted.tip_mass = 1.0 / 3.0;
  ParameterEstimate e;
  e.name = "EI";
  e.value = 4321.125;
  r.parameters.push_back(e);
  const SimulationConfig back = load_config_string(fitted_config_yaml(cfg, r, "run.csv"));
  EXPECT_EQ(back.plant.EI, 4321.125);
  EXPECT_EQ(back.plant.tip_mass, 1.0 / 3.0);
  EXPECT_EQ(back.inputs.type, InputsType::Multisine);
  EXPECT_EQ(back.discretization.nodes, 6);
}

// ---------------------------------------------------------------------------------------------
// Run-data reader

class IdentifyData : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("iddata"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& text) {
    const fs::path p = dir_ / "run.csv";
    write_file(p, text);
    return p.string();
  }
  fs::path dir_;
};

TEST_F(IdentifyData, ReadsTheColumnsByName) {
  const std::string p = file("t,theta,theta_d,w_tip,tau,F_b,w3_tip,w_tip_hat\n0,0,0,0,1,2,0,nan\n0.1,0.5,1,0.01,3,4,0.2,nan\n");
  const RunData d = read_run_data(p, true);
  EXPECT_EQ(d.t, (std::vector<double>{0, 0.1}));
  EXPECT_EQ(d.theta, (std::vector<double>{0, 0.5}));
  EXPECT_EQ(d.w_tip, (std::vector<double>{0, 0.01}));
  EXPECT_EQ(d.tau, (std::vector<double>{1, 3}));
  EXPECT_EQ(d.F_b, (std::vector<double>{2, 4}));
  EXPECT_EQ(d.w3_tip, (std::vector<double>{0, 0.2}));
  EXPECT_TRUE(read_run_data(p, false).w3_tip.empty());
}

TEST_F(IdentifyData, MissingColumnNamesFileLineAndColumn) {
  const std::string p = file("t,theta,tau,F_b\n0,0,0,0\n0.1,0,0,0\n");
  try {
    read_run_data(p, false);
    FAIL() << "no error";
  } catch (const DataError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.file(), p);
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.column(), "w_tip");
    EXPECT_NE(m.find(p + ":1:"), std::string::npos) << m;
    EXPECT_NE(m.find("missing column(s): w_tip"), std::string::npos) << m;
  }
  // w3_tip only when asked for
  const std::string q = file("t,theta,w_tip,tau,F_b\n0,0,0,0,0\n0.1,0,0,0,0\n");
  EXPECT_NO_THROW(read_run_data(q, false));
  try {
    read_run_data(q, true);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.column(), "w3_tip");
  }
}

TEST_F(IdentifyData, NonMonotonicTimeNamesTheLine) {
  const std::string p = file("t,theta,w_tip,tau,F_b\n0,0,0,0,0\n0.1,0,0,0,0\n\n0.1,0,0,0,0\n");
  try {
    read_run_data(p, false);
    FAIL() << "no error";
  } catch (const DataError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.line(), 5) << m;  // the blank line 4 counts
    EXPECT_EQ(e.column(), "t");
    EXPECT_NE(m.find(p + ":5: column t: time must be strictly increasing"), std::string::npos) << m;
  }
}

TEST_F(IdentifyData, NonNumericCellNamesLineAndColumn) {
  const std::string p = file("t,theta,w_tip,tau,F_b\n0,0,0,0,0\n0.1,0,abc,0,0\n");
  try {
    read_run_data(p, false);
    FAIL() << "no error";
  } catch (const DataError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.column(), "w_tip");
    EXPECT_NE(m.find(p + ":3: column w_tip: not a finite number: 'abc'"), std::string::npos) << m;
  }
  // a non-finite value in a used column as well; a NaN in an unused one is fine
  EXPECT_THROW(read_run_data(file("t,theta,w_tip,tau,F_b\n0,0,0,0,0\n0.1,nan,0,0,0\n"), false), DataError);
  EXPECT_NO_THROW(read_run_data(file("t,theta,w_tip,tau,F_b,u_ob\n0,0,0,0,0,nan\n0.1,0,0,0,0,nan\n"), false));
  // the input table shares the reader
  EXPECT_THROW(InputTable::read(file("t,tau,F_b\n0,1,x\n")), DataError);
}

// ---------------------------------------------------------------------------------------------
// Excitation

TEST(Excitation, ChirpValuesAtHandComputedPhases) {
  // f0 = 0, f1 = 4 Hz over 1 s: phi(t) = 2 pi * 2 t^2
  ChirpConfig c;
  c.amplitude_tau = 3.0;
  c.amplitude_F_b = -0.5;
  c.f0 = 0.0;
  c.f1 = 4.0;
  c.duration = 1.0;
  const Excitation e = Excitation::chirp(c, 0.25, 0.125);
  double tau = 0, F = 0;
  e.at(0.0, tau, F);
  EXPECT_DOUBLE_EQ(tau, 0.25);
  EXPECT_DOUBLE_EQ(F, 0.125);
  e.at(std::sqrt(1.0 / 8.0), tau, F);  // phi = pi / 2
  EXPECT_NEAR(tau, 0.25 + 3.0, 1e-12);
  EXPECT_NEAR(F, 0.125 - 0.5, 1e-12);
  e.at(0.25, tau, F);  // phi = pi / 4
  EXPECT_NEAR(tau, 0.25 + 3.0 * std::sqrt(0.5), 1e-12);
  e.at(0.5, tau, F);  // phi = pi
  EXPECT_NEAR(tau, 0.25, 1e-12);
  e.at(1.5, tau, F);  // after the sweep: the offsets only
  EXPECT_EQ(tau, 0.25);
  EXPECT_EQ(F, 0.125);
  EXPECT_DOUBLE_EQ(e.instantaneous_frequency(0.5), 2.0);
  EXPECT_EQ(e.max_frequency(), 4.0);
}

TEST(Excitation, ChirpZeroCrossingsFollowTheLinearSweep) {
  // frequency measured from the zero crossings of the sampled signal (independent of the
  // formula): between crossings k and k+1 half a period passes
  ChirpConfig c;
  c.f0 = 5.0;
  c.f1 = 45.0;
  c.duration = 2.0;
  const Excitation e = Excitation::chirp(c);
  const double dt = 1e-6;
  std::vector<double> crossings;
  double prev = 0, F = 0;
  e.at(dt, prev, F);
  for (double t = 2 * dt; t < c.duration; t += dt) {
    double v = 0;
    e.at(t, v, F);
    if ((prev < 0) != (v < 0)) crossings.push_back(t - dt * v / (v - prev));
    prev = v;
  }
  ASSERT_EQ(crossings.size(), 99u);  // 50 cycles: 100 half periods, the start t = 0 not counted
  for (std::size_t k = 10; k + 1 < crossings.size(); k += 10) {
    const double tm = 0.5 * (crossings[k] + crossings[k + 1]);
    const double f = 0.5 / (crossings[k + 1] - crossings[k]);
    EXPECT_NEAR(f, 5.0 + 40.0 * tm / 2.0, 1e-3 * f) << "t = " << tm;
  }
}

TEST(Excitation, MultisineSpectrumHasTheChosenLines) {
  MultisineConfig c;
  c.amplitude_tau = 0.7;
  c.amplitude_F_b = 0.2;
  c.frequencies = {2.0, 5.0, 11.0};
  c.seed = 42;
  const Excitation e = Excitation::multisine(c, 0.1, -0.3);
  // one second at 1 kHz: every line falls on a DFT bin
  const int N = 1000;
  std::vector<double> tau(N), F(N);
  for (int i = 0; i < N; ++i) e.at(i * 1e-3, tau[i], F[i]);
  auto dft = [&](const std::vector<double>& x, int k) {
    std::complex<double> s = 0;
    for (int i = 0; i < N; ++i) s += x[i] * std::polar(1.0, -2 * kPi * k * i / N);
    return s / double(N);
  };
  EXPECT_NEAR(dft(tau, 0).real(), 0.1, 1e-12);
  EXPECT_NEAR(dft(F, 0).real(), -0.3, 1e-12);
  for (int k = 1; k < 60; ++k) {
    const bool line = k == 2 || k == 5 || k == 11;
    EXPECT_NEAR(2 * std::abs(dft(tau, k)), line ? 0.7 : 0.0, 1e-9) << "bin " << k;
    EXPECT_NEAR(2 * std::abs(dft(F, k)), line ? 0.2 : 0.0, 1e-9) << "bin " << k;
  }
  // phases: sin(w t + phi) has DFT phase phi - pi/2
  for (std::size_t j = 0; j < 3; ++j) {
    const int k = static_cast<int>(c.frequencies[j]);
    EXPECT_NEAR(std::remainder(std::arg(dft(tau, k)) - (e.phases_tau()[j] - kPi / 2), 2 * kPi), 0.0, 1e-9);
  }
  // same seed, same phases; tau and F_b phases differ
  const Excitation again = Excitation::multisine(c);
  EXPECT_EQ(again.phases_tau(), e.phases_tau());
  EXPECT_NE(e.phases_tau(), e.phases_F_b());
}

TEST(Excitation, MultisineFrequencyGridFromMinMaxCount) {
  MultisineConfig c;
  c.f_min = 2;
  c.f_max = 20;
  c.count = 4;
  EXPECT_EQ(multisine_frequencies(c), (std::vector<double>{2, 8, 14, 20}));
  c.count = 1;
  EXPECT_EQ(multisine_frequencies(c), (std::vector<double>{2}));
  c.frequencies = {3, 7};
  EXPECT_EQ(multisine_frequencies(c), (std::vector<double>{3, 7}));
  c.frequencies = {3, -1};
  EXPECT_THROW(Excitation::multisine(c), std::invalid_argument);
}

TEST(Excitation, ClosedLoopHoldsTheSignalSampledAtEachPeriod) {
  SimulationConfig cfg = experiment({"inputs.type=chirp", "inputs.chirp.f0=1", "inputs.chirp.f1=40",
                                     "inputs.chirp.duration=0.2", "inputs.chirp.amplitude_F_b=0.3", "inputs.tau=0.05"});
  const Excitation e = Excitation::chirp(cfg.inputs.chirp, 0.05, 0.0);
  const RunData d = record(cfg);
  for (std::size_t i = 0; i < d.t.size(); ++i) {
    double tau = 0, F = 0;
    e.at(d.t[i], tau, F);
    ASSERT_EQ(d.tau[i], tau) << d.t[i];
    ASSERT_EQ(d.F_b[i], F) << d.t[i];
  }
  EXPECT_EQ(d.tau.back(), 0.05);  // after the sweep
}

TEST(Excitation, ConfigErrorsNameTheKey) {
  auto key_of = [](const std::vector<std::string>& ov) {
    try {
      experiment(ov);
    } catch (const ConfigError& e) {
      return e.key();
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(key_of({"inputs.type=sweep"}), "inputs.type");
  EXPECT_EQ(key_of({"inputs.type=chirp", "inputs.chirp.f1=300"}), "inputs.chirp.f1");  // Nyquist 250 Hz
  EXPECT_EQ(key_of({"inputs.multisine.f_max=251"}), "inputs.multisine.f_max");
  EXPECT_EQ(key_of({"inputs.multisine.frequencies=[1, 0]"}), "inputs.multisine.frequencies");
  EXPECT_EQ(key_of({"inputs.type=file"}), "inputs.type");  // no inputs.file
  EXPECT_EQ(key_of({"identify.fit=EI,EJ"}), "identify.fit");
  EXPECT_EQ(key_of({"identify.bounds.EI=[2, 1]"}), "identify.bounds.EI");
  EXPECT_EQ(key_of({"identify.loss=l1"}), "identify.loss");
  EXPECT_EQ(key_of({"identify.gradient=forward"}), "identify.gradient");
  EXPECT_EQ(key_of({"identify.floor_factor=-1"}), "identify.floor_factor");
  EXPECT_EQ(key_of({"identify.bounds.EI=[1, 2]"}), "<no error>");
  // the old keys keep working: type auto with a constant
  const SimulationConfig c = load_config_string("controller: {type: none}\ninputs: {tau: 2}\n");
  EXPECT_EQ(c.inputs.type, InputsType::Auto);
}
