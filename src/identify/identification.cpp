#include "flexarm/identify/identification.hpp"

// the Ceres headers this file uses, not <ceres/ceres.h> (which pulls in every cost-function kind)
#include <ceres/cost_function.h>
#include <ceres/covariance.h>
#include <ceres/crs_matrix.h>
#include <ceres/iteration_callback.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <ceres/types.h>

#include <Eigen/SVD>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <sstream>
#include <random>
#include <stdexcept>
#include <thread>

#include "flexarm/identify/frequency_start.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/plant/plant.hpp"

namespace flexarm {

namespace {

constexpr double kOffset = 10.0;            // x = kOffset + ln(p / p0): |x| ~ 10, see the header
constexpr double kRankThreshold = 1e-7;     // sigma_min / sigma_max of J below this: rank-deficient
constexpr double kNullVectorWeight = 0.3;   // |v_i| above this in a null-space vector: parameter i involved
constexpr double kAtBound = 1e-6;           // |ln(p / bound)| below this: the estimate is at the bound
constexpr double kSameMinimum = 1e-3;       // starts ending within this in ln p (every parameter) reached the same minimum
constexpr double kSimilarCost = 1.5;        // another minimum with cost below this times the best is "similar"

std::string g(double v, int digits = 6) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

double rms(const std::vector<double>& v, std::size_t from = 0) {
  double s = 0;
  for (std::size_t i = from; i < v.size(); ++i) s += v[i] * v[i];
  return v.size() > from ? std::sqrt(s / static_cast<double>(v.size() - from)) : 0.0;
}

const std::vector<double>& bounds_of(const IdentifyBounds& b, const std::string& name) {
  return b.*identifiable_parameter(name).bounds;
}

struct Channel {
  std::string name;
  double scale;
};

const std::vector<double>& column(const RunData& d, const std::string& name) {
  return name == "theta" ? d.theta : name == "w_tip" ? d.w_tip : d.w3_tip;
}

/// Cost functor: one full replay per evaluation.
class ReplayCost {
 public:
  ReplayCost(const SimulationConfig& cfg, RunData data, std::vector<std::string> names, std::vector<double> p0,
             std::vector<Channel> channels, std::atomic<long>* sims)
      : cfg_(cfg), data_(std::move(data)), names_(std::move(names)), p0_(std::move(p0)), channels_(std::move(channels)), sims_(sims) {}

  std::size_t num_residuals() const { return channels_.size() * (data_.t.size() - 1); }

  SimulationConfig config_at(const double* x) const {
    SimulationConfig c = cfg_;
    for (std::size_t i = 0; i < names_.size(); ++i) plant_parameter(c.plant, names_[i]) = p0_[i] * std::exp(x[i] - kOffset);
    return c;
  }

  /// residuals at x, and with J (row-major m x P) their derivatives by forward sensitivities;
  /// false if the simulation failed
  bool evaluate(const double* x, double* r, double* J = nullptr) const {
    ++*sims_;
    ReplayOutputs y;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      y = replay_inputs(config_at(x), data_.t, data_.tau, data_.F_b, use_w3(), J ? names_ : std::vector<std::string>{});
    } catch (const std::exception& e) {
      if (trace_) std::fprintf(stderr, "identify: simulation %ld failed: %s\n", sims_->load(), e.what());
      return false;  // integration failure or an invalid parameter: Ceres rejects the step
    }
    if (trace_) {
      std::fprintf(stderr, "identify: simulation %ld%s (%.3f s):", sims_->load(), J ? " with sensitivities" : "",
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      for (std::size_t i = 0; i < names_.size(); ++i) std::fprintf(stderr, " %s=%.17g", names_[i].c_str(), p0_[i] * std::exp(x[i] - kOffset));
      std::fprintf(stderr, "\n");
    }
    const std::size_t n = data_.t.size();
    std::size_t k = 0;
    for (const Channel& ch : channels_) {
      const std::vector<double>& model = ch.name == "theta" ? y.theta : ch.name == "w_tip" ? y.w_tip : y.w3_tip;
      const std::vector<double>& measured = column(data_, ch.name);
      const auto& dmodel = ch.name == "theta" ? y.d_theta : ch.name == "w_tip" ? y.d_w_tip : y.d_w3_tip;
      const std::size_t P = names_.size();
      for (std::size_t i = 1; i < n; ++i, ++k) {
        r[k] = (model[i] - measured[i]) / ch.scale;
        for (std::size_t j = 0; J && j < P; ++j) J[k * P + j] = dmodel[j][i] / ch.scale;
      }
    }
    for (std::size_t i = 0; i < k; ++i)
      if (!std::isfinite(r[i])) return false;
    for (std::size_t i = 0; J && i < k * names_.size(); ++i)
      if (!std::isfinite(J[i])) return false;
    return true;
  }

  bool operator()(double const* const* parameters, double* residuals) const { return evaluate(parameters[0], residuals); }

 private:
  bool use_w3() const {
    for (const Channel& c : channels_)
      if (c.name == "w3_tip") return true;
    return false;
  }
  const SimulationConfig& cfg_;
  RunData data_;
  std::vector<std::string> names_;
  std::vector<double> p0_;
  std::vector<Channel> channels_;
  std::atomic<long>* sims_;
  bool trace_ = std::getenv("FLEXARM_IDENTIFY_TRACE") != nullptr;  // one stderr line per simulation
};

/// Central differences of a ReplayCost, the 2P perturbed simulations of one Jacobian on
/// `threads` threads (step h = identify.diff_step in x = ln p).
class ParallelDiffCost : public ceres::CostFunction {
 public:
  ParallelDiffCost(std::unique_ptr<ReplayCost> f, int P, double h, int threads) : f_(std::move(f)), P_(P), h_(h), threads_(threads) {
    mutable_parameter_block_sizes()->push_back(P);
    set_num_residuals(static_cast<int>(f_->num_residuals()));
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* x = parameters[0];
    if (!f_->evaluate(x, residuals)) return false;
    if (jacobians == nullptr || jacobians[0] == nullptr) return true;
    const std::size_t m = static_cast<std::size_t>(num_residuals());
    std::vector<std::vector<double>> plus(P_, std::vector<double>(m)), minus(P_, std::vector<double>(m));
    std::atomic<int> next{0};
    std::atomic<bool> ok{true};
    auto worker = [&]() {
      for (int j = next++; j < 2 * P_; j = next++) {
        std::vector<double> xp(x, x + P_);
        const int i = j / 2;
        xp[i] += j % 2 == 0 ? h_ : -h_;
        if (!f_->evaluate(xp.data(), (j % 2 == 0 ? plus : minus)[i].data())) ok = false;
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < std::min(threads_, 2 * P_); ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    if (!ok) return false;
    for (std::size_t r = 0; r < m; ++r)  // row-major m x P
      for (int i = 0; i < P_; ++i) jacobians[0][r * P_ + i] = (plus[i][r] - minus[i][r]) / (2 * h_);
    return true;
  }

 private:
  std::unique_ptr<ReplayCost> f_;
  int P_;
  double h_;
  int threads_;
};

/// Exact Jacobian of a ReplayCost: one simulation with P forward sensitivities (identify.gradient
/// sensitivities). The residuals always come from the plain replay (the one that reproduces a
/// recorded run bit for bit; the sensitivity corrector can change IDAS's steps, i.e. the outputs
/// at the integrator's error level): the last one is kept, so the Jacobian at an accepted trial
/// point costs the sensitivity simulation only. One start's Ceres problem calls it from one thread.
class SensitivityCost : public ceres::CostFunction {
 public:
  SensitivityCost(std::unique_ptr<ReplayCost> f, int P) : f_(std::move(f)), P_(P) {
    mutable_parameter_block_sizes()->push_back(P);
    set_num_residuals(static_cast<int>(f_->num_residuals()));
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* x = parameters[0];
    const std::size_t m = f_->num_residuals();
    if (jacobians && jacobians[0]) {
      std::vector<double> r(m);
      if (!f_->evaluate(x, r.data(), jacobians[0])) return false;
    }
    if (last_x_.empty() || !std::equal(x, x + P_, last_x_.begin())) {
      last_x_.clear();
      last_r_.resize(m);
      if (!f_->evaluate(x, last_r_.data())) return false;
      last_x_.assign(x, x + P_);
    }
    std::copy(last_r_.begin(), last_r_.end(), residuals);
    return true;
  }

 private:
  std::unique_ptr<ReplayCost> f_;
  int P_;
  mutable std::vector<double> last_x_, last_r_;
};

Eigen::MatrixXd dense(const ceres::CRSMatrix& m) {
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(m.num_rows, m.num_cols);
  for (int r = 0; r < m.num_rows; ++r)
    for (int k = m.rows[r]; k < m.rows[r + 1]; ++k) d(r, m.cols[k]) = m.values[k];
  return d;
}

}  // namespace

RunData read_run_data(const std::string& path, bool with_w3) {
  std::vector<std::string> req = {"t", "tau", "F_b", "theta", "w_tip"};
  if (with_w3) req.push_back("w3_tip");
  const CsvColumns c = read_csv_columns(path, req);
  if (c.rows() < 2) throw DataError(path + ": at least 2 data rows are needed (got " + std::to_string(c.rows()) + ")", path);
  RunData d;
  d.path = path;
  d.t = c["t"];
  d.tau = c["tau"];
  d.F_b = c["F_b"];
  d.theta = c["theta"];
  d.w_tip = c["w_tip"];
  if (with_w3) d.w3_tip = c["w3_tip"];
  return d;
}

double& plant_parameter(Parameters& p, const std::string& name) { return p.*identifiable_parameter(name).value; }

namespace {

constexpr double kSensitivityStep = 1e-4;  // dF/d ln p = (F(p (1 + h)) - F(p (1 - h))) / 2h: exact where F is linear in p

/// Plant::enable_sensitivities with the models at p_i (1 +- kSensitivityStep)
void require_sensitivity_support(const SimulationConfig& cfg) {
  if ((cfg.integrator.type != IntegratorType::Ida && cfg.integrator.type != IntegratorType::Auto) ||
      cfg.integrator.model != PlantModel::Full)
    throw std::invalid_argument("identify.gradient: sensitivities needs integrator.type ida (or auto) and plant.model full (use central)");
}

void enable_sensitivities(Plant& plant, const SimulationConfig& cfg, const std::vector<std::string>& names) {
  require_sensitivity_support(cfg);
  std::vector<Model> plus, minus;
  for (const auto& n : names) {
    Parameters pp = cfg.plant, pm = cfg.plant;
    plant_parameter(pp, n) *= 1 + kSensitivityStep;
    plant_parameter(pm, n) *= 1 - kSensitivityStep;
    plus.emplace_back(pp);
    minus.emplace_back(pm);
  }
  plant.enable_sensitivities(plus, minus, kSensitivityStep);
}

}  // namespace

ReplayOutputs replay_inputs(const SimulationConfig& cfg, const std::vector<double>& t, const std::vector<double>& tau,
                            const std::vector<double>& F_b, bool with_w3, const std::vector<std::string>& sensitivity_names) {
  if (t.empty() || tau.size() != t.size() || F_b.size() != t.size())
    throw std::invalid_argument("replay_inputs: t, tau and F_b must have the same, non-zero length");
  const Model model(cfg.plant);
  const SpatialOperator<double> op = make_operator(cfg);
  Plant plant(model, op, cfg.integrator);
  const std::size_t ns = sensitivity_names.size();
  if (ns > 0) enable_sensitivities(plant, cfg, sensitivity_names);
  ArmInputs<double> u;
  u.d1 = cfg.disturbance.d1;
  u.d2 = cfg.disturbance.d2;
  u.tau = tau[0];
  u.F_b = F_b[0];
  // as run_closed_loop: the first command, then the initial state with consistent accelerations
  plant.set_inputs(u);
  plant.set_state(t[0], cfg.theta0, cfg.theta_d0);
  ReplayOutputs y;
  const std::size_t n = t.size();
  y.theta.reserve(n);
  y.w_tip.reserve(n);
  y.d_theta.assign(ns, {});
  y.d_w_tip.assign(ns, {});
  y.d_w3_tip.assign(with_w3 ? ns : 0, {});
  const int N = plant.dofs();
  auto record = [&]() {
    y.theta.push_back(plant.theta());
    y.w_tip.push_back(plant.w_tip());
    if (with_w3) y.w3_tip.push_back(plant.w3_tip());
    for (std::size_t i = 0; i < ns; ++i) {
      const auto s = plant.sensitivities().col(static_cast<Eigen::Index>(i));
      y.d_theta[i].push_back(s(0));
      y.d_w_tip[i].push_back(s(N));
      if (with_w3) y.d_w3_tip[i].push_back(plant.beam().op().tip_third_derivative(s.segment(1, N)));  // linear in w
    }
  };
  record();
  for (std::size_t k = 1; k < n; ++k) {
    plant.advance(t[k] - plant.time());  // tout = t_k exactly (Sterbenz), as in the run
    record();
    u.tau = tau[k];
    u.F_b = F_b[k];
    plant.set_inputs(u);
  }
  return y;
}

namespace {

/// One local time-domain fit (Levenberg-Marquardt) from p0; x lives here (the problem points at it).
struct LocalFit {
  std::vector<double> p0, x;
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Summary summary;
  FrequencyStart freq;
  std::string error;
  double cost = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> values() const {
    std::vector<double> v(p0.size());
    for (std::size_t i = 0; i < p0.size(); ++i) v[i] = p0[i] * std::exp(x[i] - kOffset);
    return v;
  }
};

struct FitSetup {
  const SimulationConfig& cfg;
  const RunData& data;
  std::vector<std::string> names;
  std::vector<Channel> channels;
  std::atomic<long>* sims;
  double cost_floor;  // cost the integrator's error alone gives (noise_floor_cost)
};

/// The cost that the integrator's own error gives: every residual of channel c off by
/// eps_c = identify.floor_factor (atol g_c + rtol scale_c) / scale_c (g_c = 1 for theta and
/// w_tip, the norm of the w''' weights for w3_tip), cost = 1/2 sum of eps^2. 0 with floor_factor 0.
double noise_floor_cost(const SimulationConfig& cfg, const std::vector<Channel>& channels, std::size_t samples) {
  const SpatialOperator<double> op = make_operator(cfg);
  const double g3 = op.stiffness.row(op.dofs() - 1).cwiseAbs().sum();
  double c = 0;
  for (const Channel& ch : channels) {
    const double g = ch.name == "w3_tip" ? g3 : 1.0;
    const double eps = cfg.identify.floor_factor * (cfg.integrator.atol * g + cfg.integrator.rtol * ch.scale) / ch.scale;
    c += 0.5 * static_cast<double>(samples) * eps * eps;
  }
  return c;
}

/// Stops a fit that reached the integrator's noise floor (docs/identification.md, "Stopping at
/// the noise floor"): a cost below the floor, or a successful step whose decrease is below the
/// change the floor can resolve, 2 sqrt(cost floor) (the cross term of the residuals with their
/// integration error).
class NoiseFloorStop : public ceres::IterationCallback {
 public:
  explicit NoiseFloorStop(double floor) : floor_(floor) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (floor_ > 0 && s.iteration > 0 && s.step_is_successful &&
        (s.cost <= floor_ || s.cost_change < 2 * std::sqrt(s.cost * floor_)))
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    return ceres::SOLVER_CONTINUE;
  }

 private:
  double floor_;
};

bool converged(const ceres::Solver::Summary& s) {
  return s.termination_type == ceres::CONVERGENCE || s.termination_type == ceres::USER_SUCCESS;
}

ceres::Solver::Options solver_options(const IdentifyConfig& id) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = id.max_iterations;
  so.function_tolerance = id.function_tolerance;
  so.parameter_tolerance = id.parameter_tolerance;
  so.gradient_tolerance = id.gradient_tolerance;
  so.initial_trust_region_radius = id.initial_trust_region;
  // With bounds, Ceres 2.1's trust-region minimizer runs a projected Armijo line search on every
  // step (cubic interpolation: each trial evaluates the gradient, i.e. a Jacobian, 2P + 1
  // simulations with central differences). 0 disables it; the bounds stay enforced by the
  // projection of every step onto the box (docs/identification.md, "Where the time goes").
  so.max_num_line_search_step_size_iterations = 0;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  return so;
}

/// the Ceres problem on the whole record, unknowns x relative to f.p0 (the functor is owned by the problem)
void make_problem(const FitSetup& s, LocalFit& f) {
  const IdentifyConfig& id = s.cfg.identify;
  const std::size_t P = s.names.size();
  // the starts' threads first; a single start's Jacobian uses the jobs itself
  const int threads = id.starts >= id.jobs ? 1 : id.jobs / id.starts;
  auto replay = std::make_unique<ReplayCost>(s.cfg, s.data, s.names, f.p0, s.channels, s.sims);
  ceres::CostFunction* cost = nullptr;
  if (id.gradient == IdentifyGradient::Sensitivities)
    cost = new SensitivityCost(std::move(replay), static_cast<int>(P));
  else
    cost = new ParallelDiffCost(std::move(replay), static_cast<int>(P), id.diff_step, threads);
  ceres::LossFunction* loss = nullptr;
  if (id.loss == IdentifyLoss::Huber) loss = new ceres::HuberLoss(id.loss_scale);
  else if (id.loss == IdentifyLoss::Cauchy) loss = new ceres::CauchyLoss(id.loss_scale);
  f.x.assign(P, kOffset);
  f.problem = std::make_unique<ceres::Problem>();
  f.problem->AddResidualBlock(cost, loss, f.x.data());
  for (std::size_t i = 0; i < P; ++i) {
    const auto& b = bounds_of(id.bounds, s.names[i]);
    if (b.empty()) continue;
    f.problem->SetParameterLowerBound(f.x.data(), static_cast<int>(i), kOffset + std::log(b[0] / f.p0[i]));
    f.problem->SetParameterUpperBound(f.x.data(), static_cast<int>(i), kOffset + std::log(b[1] / f.p0[i]));
  }
}

/// start k: the config's values (k = 0) or each fitted one times U(1 - spread, 1 + spread), in the bounds
Parameters start_values(const SimulationConfig& cfg, const std::vector<std::string>& names, int k) {
  Parameters p = cfg.plant;
  if (k == 0) return p;
  const IdentifyConfig& id = cfg.identify;
  std::mt19937_64 gen(static_cast<std::uint64_t>(id.seed) * 1000003u + static_cast<std::uint64_t>(k));
  for (const auto& n : names) {
    const double u = (static_cast<double>(gen() >> 11) + 0.5) * 0x1.0p-53;
    double& v = plant_parameter(p, n);
    v *= 1.0 - id.start_spread + 2.0 * id.start_spread * u;
    const auto& b = bounds_of(id.bounds, n);
    if (!b.empty()) v = std::min(std::max(v, b[0]), b[1]);
  }
  return p;
}

/// frequency stage (identify.init frequency) and the local fit of start k; errors are kept in f.error
void run_start(const FitSetup& s, int k, LocalFit& f) {
  try {
    SimulationConfig c = s.cfg;
    c.plant = start_values(s.cfg, s.names, k);
    if (s.cfg.identify.init == IdentifyInit::Frequency) {
      f.freq = frequency_start(c, s.data, s.names);
      c.plant = f.freq.start;
    }
    for (const auto& n : s.names) {
      f.p0.push_back(plant_parameter(c.plant, n));
      if (!(f.p0.back() > 0))
        throw std::invalid_argument("plant." + n + ": the start value must be > 0" +
                                    (s.cfg.identify.init == IdentifyInit::Config ? "" : " (the frequency stage found no value)"));
    }
    make_problem(s, f);
    ceres::Solver::Options so = solver_options(s.cfg.identify);
    NoiseFloorStop stop(s.cost_floor);
    so.callbacks.push_back(&stop);
    ceres::Solve(so, f.problem.get(), &f.summary);
    if (!f.summary.IsSolutionUsable()) throw std::runtime_error("Ceres failed: " + f.summary.message);
    f.cost = f.summary.final_cost;
  } catch (const std::exception& e) {
    f.error = e.what();
  }
}

/// runs every start on `jobs` threads
std::vector<std::unique_ptr<LocalFit>> run_starts(const FitSetup& s) {
  const int K = s.cfg.identify.starts;
  std::vector<std::unique_ptr<LocalFit>> fits;
  for (int k = 0; k < K; ++k) fits.push_back(std::make_unique<LocalFit>());
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (int k = next++; k < K; k = next++) run_start(s, k, *fits[static_cast<std::size_t>(k)]);
  };
  std::vector<std::thread> pool;
  for (int j = 1; j < std::min(s.cfg.identify.jobs, K); ++j) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return fits;
}

FrequencyStartReport frequency_report(const SimulationConfig& cfg, const FrequencyStart& fs, const Parameters& fitted) {
  FrequencyStartReport r;
  r.used = fs.used;
  r.note = fs.note;
  r.mode = fs.mode_index;
  r.given_hz = fs.model_hz_given;
  r.start_hz = fs.model_hz_start;
  r.scale = fs.scale;
  for (const auto& m : fs.measured) {
    r.measured_hz.push_back(m.freq_hz);
    r.measured_damping.push_back(m.damping);
  }
  if (fs.mode_index.empty()) return r;
  const std::vector<double> f = free_hub_frequencies_hz(cfg, fitted, fs.mode_index.back());
  const double g = 1.0 / (fitted.rho_A * (1.0 + fitted.tip_mass / (fitted.rho_A * fitted.length)));
  for (int k : fs.mode_index) {
    const double w = 6.283185307179586 * f[static_cast<std::size_t>(k - 1)];
    r.fitted_hz.push_back(f[static_cast<std::size_t>(k - 1)]);
    r.fitted_damping.push_back(fitted.kelvin_voigt * w / 2 + fitted.air_damping * g / (2 * w));
  }
  return r;
}

/// res.starts, reached_best and the warnings (another minimum of similar cost, a bound)
void summarise_starts(const std::vector<std::unique_ptr<LocalFit>>& fits, FitResult& res) {
  const LocalFit& best = *fits[static_cast<std::size_t>(res.best_start)];
  const std::vector<double> pb = best.values();
  for (std::size_t k = 0; k < fits.size(); ++k) {
    const LocalFit& f = *fits[k];
    StartSummary s;
    s.error = f.error;
    if (f.error.empty()) {
      s.start = f.p0;
      s.estimate = f.values();
      s.cost = f.cost;
      s.iterations = static_cast<int>(f.summary.iterations.size()) - 1;
      s.converged = converged(f.summary);
      double dmax = 0, dsig = 0;  // largest distance in ln p, and in units of the std
      for (std::size_t i = 0; i < pb.size(); ++i) {
        const double d = std::abs(std::log(s.estimate[i] / pb[i]));
        dmax = std::max(dmax, d);
        const double rs = res.parameters[i].relative_std;
        dsig = std::max(dsig, std::isfinite(rs) && rs > 0 ? d / rs : std::numeric_limits<double>::infinity());
      }
      s.reached_best = dmax < kSameMinimum;
      res.reached_best += s.reached_best;
      if (!s.reached_best && dsig > 3 && f.cost <= kSimilarCost * best.cost + 1e-12 * res.residuals)
        res.warnings.push_back("start " + std::to_string(k + 1) + " ends in another minimum of similar cost (" + g(f.cost, 4) +
                               " vs " + g(best.cost, 4) + ", parameters up to " + g(dsig, 3) +
                               " std apart): the estimate is not unique in this data");
    }
    res.starts.push_back(s);
  }
  for (const auto& e : res.parameters)
    if (e.at_bound)
      res.warnings.push_back("plant." + e.name + " = " + g(e.value, 9) + " ends at a bound of identify.bounds." + e.name +
                             " [" + g(e.lower, 9) + ", " + g(e.upper, 9) + "]: the minimum may lie outside");
}

}  // namespace

FitResult fit_parameters(const SimulationConfig& config, const RunData& data) {
  const auto wall0 = std::chrono::steady_clock::now();
  // integrator.type auto: the fit's replays and their sensitivities both on IDA (the noise floor of
  // identify.floor_factor is IDA's tolerance; docs/identification.md)
  SimulationConfig resolved = config;
  if (resolved.integrator.type == IntegratorType::Auto) resolved.integrator.type = IntegratorType::Ida;
  const SimulationConfig& cfg = resolved;
  const IdentifyConfig& id = cfg.identify;
  const std::vector<std::string> names = parse_parameter_list(id.fit, "identify.fit");
  const std::size_t P = names.size();
  const std::size_t n = data.t.size();
  if (n < 2) throw std::invalid_argument(data.path + ": at least 2 data rows are needed");
  if (id.use_w3 && data.w3_tip.size() != n) throw std::invalid_argument(data.path + ": identify.use_w3 needs the w3_tip column");
  if (id.gradient == IdentifyGradient::Sensitivities) require_sensitivity_support(cfg);

  // channels, normalised by the RMS of the measured signal (row 0 is the initial state)
  std::vector<Channel> channels = {{"theta", rms(data.theta, 1)}, {"w_tip", rms(data.w_tip, 1)}};
  if (id.use_w3) channels.push_back({"w3_tip", rms(data.w3_tip, 1)});
  for (const Channel& c : channels)
    if (!(c.scale > 0))
      throw std::invalid_argument(data.path + ": column " + c.name + " is zero in every row (no excitation?): cannot fit to it");
  const std::size_t m = channels.size() * (n - 1);
  if (m <= P) throw std::invalid_argument(data.path + ": too few samples for " + std::to_string(P) + " parameters");

  std::vector<double> pc(P);  // the config's values
  FitResult res;
  for (std::size_t i = 0; i < P; ++i) {
    pc[i] = plant_parameter(const_cast<Parameters&>(cfg.plant), names[i]);
    const bool from_frequency = id.init == IdentifyInit::Frequency && (names[i] == "kelvin_voigt" || names[i] == "air_damping");
    if (!(pc[i] > 0) && !from_frequency) throw std::invalid_argument("plant." + names[i] + ": the start value must be > 0");
    const auto& b = bounds_of(id.bounds, names[i]);
    if (!b.empty() && (pc[i] < b[0] || pc[i] > b[1]) && !(from_frequency && pc[i] == 0))
      throw std::invalid_argument("plant." + names[i] + " = " + g(pc[i], 17) + " (the start value) is outside identify.bounds." +
                                  names[i] + " [" + g(b[0], 17) + ", " + g(b[1], 17) + "]");
  }

  std::atomic<long> sims{0};
  // initial residuals on the whole record at the config's values (plain, without the loss)
  std::vector<double> r0(m);
  {
    std::vector<double> p0 = pc;
    for (double& v : p0) v = v > 0 ? v : 1.0;  // a damping coefficient 0: evaluated at 0 below
    const ReplayCost whole(cfg, data, names, p0, channels, &sims);
    std::vector<double> x0(P, kOffset);
    for (std::size_t i = 0; i < P; ++i)
      if (!(pc[i] > 0)) x0[i] = -std::numeric_limits<double>::infinity();
    if (!whole.evaluate(x0.data(), r0.data()))
      throw std::runtime_error("identify: the simulation with the start parameters failed (check the config against " + data.path + ")");
  }

  const FitSetup setup{cfg, data, names, channels, &sims, noise_floor_cost(cfg, channels, n - 1)};
  res.cost_floor = setup.cost_floor;
  std::vector<std::unique_ptr<LocalFit>> fits = run_starts(setup);
  int best = -1;
  for (int k = 0; k < static_cast<int>(fits.size()); ++k)
    if (fits[k]->error.empty() && (best < 0 || fits[k]->cost < fits[best]->cost)) best = k;
  if (best < 0) throw std::runtime_error("identify: every start failed; start 1: " + fits[0]->error);
  LocalFit& bf = *fits[static_cast<std::size_t>(best)];
  res.best_start = best;
  const ceres::Solver::Summary& summary = bf.summary;
  std::vector<double>& x = bf.x;
  res.iterations = static_cast<int>(summary.iterations.size()) - 1;  // iteration 0 is the start
  ceres::Problem& problem = *bf.problem;
  res.brief_report = summary.BriefReport();
  res.full_report = summary.FullReport();
  res.converged = converged(summary);
  const std::vector<double>& p0 = bf.p0;

  // plain residuals and Jacobian (in x) at the estimate
  ceres::Problem::EvaluateOptions eo;
  eo.apply_loss_function = false;
  double c_final = 0;
  std::vector<double> r;
  ceres::CRSMatrix jcrs;
  if (!problem.Evaluate(eo, &c_final, &r, nullptr, &jcrs))
    throw std::runtime_error("identify: the simulation at the estimate failed");
  const Eigen::MatrixXd J = dense(jcrs);

  res.residuals = m;
  res.rms_initial = rms(r0);
  res.rms_final = rms(r);
  double ss = 0;
  for (double v : r) ss += v * v;
  res.residual_variance = ss / static_cast<double>(m - P);
  for (std::size_t c = 0; c < channels.size(); ++c) {
    ChannelFit cf;
    cf.name = channels[c].name;
    cf.scale = channels[c].scale;
    double s0 = 0, s1 = 0;
    for (std::size_t i = 0; i < n - 1; ++i) {
      s0 += r0[c * (n - 1) + i] * r0[c * (n - 1) + i];
      s1 += r[c * (n - 1) + i] * r[c * (n - 1) + i];
    }
    cf.rms_initial = cf.scale * std::sqrt(s0 / static_cast<double>(n - 1));
    cf.rms_final = cf.scale * std::sqrt(s1 / static_cast<double>(n - 1));
    res.channels.push_back(cf);
  }

  // identifiability: rank of J (SVD), sensitivities, and the scaled covariance
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  res.condition = sv(0) > 0 ? sv(sv.size() - 1) / sv(0) : 0.0;
  std::vector<bool> in_null(P, false);
  for (Eigen::Index k = 0; k < sv.size(); ++k)
    if (!(sv(k) > kRankThreshold * sv(0)))
      for (std::size_t i = 0; i < P; ++i)
        if (std::abs(svd.matrixV()(static_cast<Eigen::Index>(i), k)) > kNullVectorWeight) in_null[i] = true;

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;  // null_space_rank 0: Compute fails if J'J is rank-deficient
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
  Eigen::MatrixXd Cx = Eigen::MatrixXd::Constant(P, P, std::numeric_limits<double>::quiet_NaN());
  res.covariance_ok = covariance.Compute(blocks, &problem);
  if (res.covariance_ok) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(P, P);
    covariance.GetCovarianceBlock(x.data(), x.data(), c.data());
    Cx = c * res.residual_variance;
  }

  res.fitted = cfg.plant;
  for (std::size_t i = 0; i < P; ++i) {
    ParameterEstimate e;
    e.name = names[i];
    e.initial = pc[i];
    e.start = p0[i];
    e.value = p0[i] * std::exp(x[i] - kOffset);
    plant_parameter(res.fitted, names[i]) = e.value;
    const auto& b = bounds_of(id.bounds, names[i]);
    if (!b.empty()) {
      e.lower = b[0];
      e.upper = b[1];
      e.at_bound = std::abs(std::log(e.value / b[0])) < kAtBound || std::abs(std::log(e.value / b[1])) < kAtBound;
    }
    e.relative_std = std::sqrt(Cx(i, i));
    e.std_dev = e.value * e.relative_std;
    e.sensitivity = J.col(static_cast<Eigen::Index>(i)).norm() / std::sqrt(static_cast<double>(m));
    std::string why;
    if (!res.covariance_ok) why = "covariance rank-deficient (ceres::Covariance failed)";
    if (in_null[i]) why += std::string(why.empty() ? "" : "; ") + "in the null space of the Jacobian (condition " + g(res.condition, 3) + ")";
    if (e.sensitivity < id.min_sensitivity)
      why += std::string(why.empty() ? "" : "; ") + "sensitivity " + g(e.sensitivity, 3) + " < identify.min_sensitivity " +
             g(id.min_sensitivity, 3) + " (the outputs hardly depend on it)";
    if (res.covariance_ok && e.relative_std > id.max_relative_std)
      why += std::string(why.empty() ? "" : "; ") + "relative std " + g(e.relative_std, 3) + " > identify.max_relative_std " +
             g(id.max_relative_std, 3);
    e.identifiable = why.empty();
    e.note = why;
    if (!e.identifiable) res.all_identifiable = false;
    res.parameters.push_back(e);
  }
  res.frequency = frequency_report(cfg, bf.freq, res.fitted);
  summarise_starts(fits, res);
  res.simulations = sims.load();
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

std::string format_fit_report(const FitResult& r) {
  std::ostringstream o;
  char line[256];
  std::snprintf(line, sizeof line, "%-18s %15s %15s %12s %9s %11s %5s\n", "parameter", "initial", "estimate", "std dev",
                "rel std", "sensitivity", "flag");
  o << line;
  for (const auto& e : r.parameters) {
    std::snprintf(line, sizeof line, "%-18s %15.9g %15.9g %12.4g %9.3g %11.3g %5d\n", ("plant." + e.name).c_str(), e.initial,
                  e.value, e.std_dev, e.relative_std, e.sensitivity, e.identifiable ? 0 : 1);
    o << line;
  }
  o << "flag 1 = not identifiable from this data (see the warnings)\n";
  o << "residual RMS (normalised): initial " << g(r.rms_initial) << ", final " << g(r.rms_final) << " (m = " << r.residuals
    << " residuals, s^2 = " << g(r.residual_variance) << ")\n";
  for (const auto& c : r.channels)
    o << "  " << c.name << ": RMS of model - data: initial " << g(c.rms_initial) << ", final " << g(c.rms_final)
      << " (scale = RMS of the data " << g(c.scale) << ")\n";
  o << "Jacobian condition (sigma_min / sigma_max, in ln p): " << g(r.condition, 3) << "\n";
  o << "integrator noise floor of the cost (identify.floor_factor): " << g(r.cost_floor, 3) << "\n";
  o << "iterations: " << r.iterations << ", simulations: " << r.simulations << ", converged: " << (r.converged ? "yes" : "no")
    << ", wall time: " << g(r.wall_seconds, 3) << " s\n";
  o << format_frequency_report(r.frequency) << format_starts_report(r);
  for (const auto& e : r.parameters)
    if (!e.identifiable) o << "WARNING: plant." << e.name << " is not identifiable from this data: " << e.note << "\n";
  for (const auto& w : r.warnings) o << "WARNING: " << w << "\n";
  return o.str();
}

std::string format_frequency_report(const FrequencyStartReport& f) {
  std::ostringstream o;
  if (f.mode.empty()) {
    if (!f.note.empty()) o << "frequency start: " << f.note << "\n";
    return o.str();
  }
  char line[200];
  o << "frequency start: " << f.note << "; common mass/stiffness factor " << g(f.scale, 6) << "\n";
  std::snprintf(line, sizeof line, "%5s %14s %12s %14s %14s %14s %12s\n", "mode", "measured [Hz]", "meas. zeta", "given [Hz]",
                "start [Hz]", "fitted [Hz]", "fitted zeta");
  o << line;
  for (std::size_t k = 0; k < f.mode.size(); ++k) {
    std::snprintf(line, sizeof line, "%5d %14.6f %12.4g %14.6f %14.6f %14.6f %12.4g\n", f.mode[k], f.measured_hz[k],
                  f.measured_damping[k], f.given_hz[k], f.start_hz[k], f.fitted_hz[k], f.fitted_damping[k]);
    o << line;
  }
  return o.str();
}

std::string format_starts_report(const FitResult& r) {
  if (r.starts.size() < 2) return "";
  std::ostringstream o;
  o << "starts: " << r.starts.size() << ", kept start " << r.best_start + 1 << ", " << r.reached_best << " of "
    << r.starts.size() << " reached its minimum (within " << g(kSameMinimum, 2) << " in ln p)\n";
  for (std::size_t k = 0; k < r.starts.size(); ++k) {
    const StartSummary& s = r.starts[k];
    o << "  start " << k + 1 << ": ";
    if (!s.error.empty()) {
      o << "failed: " << s.error << "\n";
      continue;
    }
    o << "cost " << g(s.cost, 4) << ", " << s.iterations << " iterations" << (s.converged ? "" : " (not converged)")
      << (s.reached_best ? ", at the kept minimum" : ", elsewhere") << ":";
    for (std::size_t i = 0; i < s.estimate.size(); ++i) o << " " << r.parameters[i].name << " " << g(s.start[i], 5) << " -> " << g(s.estimate[i], 7);
    o << "\n";
  }
  return o.str();
}

std::string fitted_config_yaml(const SimulationConfig& cfg, const FitResult& r, const std::string& data_path) {
  SimulationConfig out = cfg;
  out.plant = r.fitted;
  std::ostringstream o;
  o << "# flexarm-sim identify: plant parameters fitted to " << data_path << "\n";
  o << "# residual RMS (normalised): initial " << g(r.rms_initial) << ", final " << g(r.rms_final) << "; iterations "
    << r.iterations << (r.converged ? " (converged)" : " (NOT converged)") << "\n";
  for (const auto& e : r.parameters)
    o << "#   plant." << e.name << " = " << g(e.value, 17) << " +- " << g(e.std_dev, 4) << " (start " << g(e.initial, 17) << ")"
      << (e.identifiable ? "" : "  NOT IDENTIFIABLE: " + e.note) << "\n";
  for (const auto& w : r.warnings) o << "# WARNING: " << w << "\n";
  o << dump_config(out);
  return o.str();
}

}  // namespace flexarm
