#include "flexarm/loop/closed_loop.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/excitation.hpp"
#include "flexarm/control/lqg.hpp"
#include "flexarm/control/pds.hpp"
#include "flexarm/loop/continuous_mpoc.hpp"
#include "flexarm/observer/modal_observer.hpp"
#include "flexarm/io/input_table.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"
#include "flexarm/sensors/measurement.hpp"
#include "flexarm/sensors/sensor_model.hpp"

namespace flexarm {

SpatialOperator<double> make_operator(const SimulationConfig& cfg, bool /*allow_zero_tip_mass*/) {
  const auto& d = cfg.discretization;
  if (d.method == "chebyshev") return ChebyshevOperator<double>(cfg.plant.length, d.nodes);
  if (d.method == "fd") return FiniteDifferenceOperator<double>(cfg.plant.length, d.nodes);
  throw std::invalid_argument("discretization.method must be 'chebyshev' or 'fd' (got '" + d.method + "')");
}

Reference make_reference(const ReferenceConfig& r) {
  if (r.type == "cosine") return Reference::cosine(r.amplitude, r.omega, r.offset);
  if (r.type == "constant") return Reference::constant(r.value);
  if (r.type == "quintic") return Reference::quintic(r.start, r.target, r.t0, r.duration);
  if (r.type == "spin_up") return Reference::spin_up(r.spin_rate, r.spin_time);
  throw std::invalid_argument("reference.type must be 'cosine', 'constant', 'quintic' or 'spin_up' (got '" + r.type + "')");
}

namespace {
std::optional<Excitation> make_loop_excitation(const InputsConfig& in, bool has_controller) {
  const std::string& ty = in.type;
  if (ty != "auto" && ty != "constant" && ty != "file" && ty != "chirp" && ty != "multisine")
    throw std::invalid_argument("inputs.type must be 'auto', 'constant', 'file', 'chirp' or 'multisine' (got '" + ty + "')");
  if (has_controller) return std::nullopt;
  if (ty == "chirp") return Excitation::chirp(in.chirp, in.tau, in.F_b);
  if (ty == "multisine") return Excitation::multisine(in.multisine, in.tau, in.F_b);
  return std::nullopt;
}

// actuators.tau_rate_max / F_rate_max: per-sample slew limit on the (saturated) command,
// |u_k - u_{k-1}| <= rate T, the actuators starting from u = 0. Returns bits 4 (tau), 8 (F_b).
struct RateLimiter {
  double tau_rate = 0, F_rate = 0, T = 0, last_tau = 0, last_F = 0;
  bool active() const noexcept { return tau_rate > 0 || F_rate > 0; }
  static int limit(double& u, double& last, double rate, double T, int bit) noexcept {
    int b = 0;
    if (rate > 0) {
      const double d = rate * T;
      if (u > last + d) {
        u = last + d;
        b = bit;
      } else if (u < last - d) {
        u = last - d;
        b = bit;
      }
    }
    last = u;
    return b;
  }
  int apply(double& tau, double& F) noexcept { return limit(tau, last_tau, tau_rate, T, 4) | limit(F, last_F, F_rate, T, 8); }
};

SampleRecord record(const Plant& p, const Reference& ref) {
  SampleRecord s;
  const ArmInputs<double> u = p.current_inputs();
  s.t = p.time();
  s.theta = p.theta();
  s.theta_d = p.theta_d();
  s.theta_r = ref.evaluate(p.time()).r;
  s.w_tip = p.w_tip();
  s.w_tip_d = p.w_tip_d();
  s.tau = u.tau;
  s.F_b = u.F_b;
  s.energy = p.energy();
  s.w3_tip = p.w3_tip();
  s.w2_root = p.w2_root();
  s.input_power = p.input_power();
  return s;
}
}  // namespace

void run_closed_loop(const SimulationConfig& cfg, const std::function<void(const SampleRecord&, const Plant&)>& on_sample) {
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const LoopView&)>(
                           [&](const SampleRecord& r, const LoopView& v) { on_sample(r, v.plant); }));
}

Parameters nominal_parameters(const SimulationConfig& cfg) {
  Parameters p = cfg.plant;
  const double f = 1.0 + cfg.uncertainty.percent / 100.0;
  p.rho_A *= f;
  p.EI *= f;
  p.tip_mass *= f;
  p.hub_inertia *= f;
  return p;
}

MpocSettings mpoc_settings(const SimulationConfig& cfg) {
  MpocSettings s = cfg.mpoc.settings;
  const std::string& r = cfg.mpoc.regularization;
  if (r == "saturation") s.regularization = Regularization::Saturation;
  else if (r == "tanh") s.regularization = Regularization::Tanh;
  else if (r == "none") s.regularization = Regularization::None;
  else throw std::invalid_argument("controller.mpoc.regularization must be 'saturation', 'tanh' or 'none' (got '" + r + "')");
  if (cfg.mpoc.fault_action != "hold" && cfg.mpoc.fault_action != "zero")
    throw std::invalid_argument("controller.mpoc.fault_action must be 'hold' or 'zero' (got '" + cfg.mpoc.fault_action + "')");
  s.fault_hold = cfg.mpoc.fault_action == "hold";
  s.limits = cfg.faults;
  return s;
}

namespace {
void set_mpoc_record(SampleRecord& r, const MpocOutput& o) {
  r.e1 = o.e1;
  r.e2 = o.e2;
  r.V = o.V;
  r.V_t = o.V_t;
  r.V_f = o.V_f;
  r.delta1 = o.delta1;
  r.delta2 = o.delta2;
  r.xi0 = o.xi0;
  r.s_hat_M = o.s_hat[0];
  r.s_hat_s1 = o.s_hat[1];
  r.s_hat_s2 = o.s_hat[2];
  r.s_hat_m = o.s_hat[3];
  r.controller_fault = o.fault;
}
void clear_mpoc_record(SampleRecord& r) {
  MpocOutput o;
  const double nan = std::nan("");
  o.e1 = o.e2 = o.V = o.V_t = o.V_f = o.delta1 = o.delta2 = o.xi0 = nan;
  o.s_hat = {{nan, nan, nan, nan}};
  set_mpoc_record(r, o);
}
}  // namespace

void run_closed_loop(const SimulationConfig& cfg, const std::function<void(const SampleRecord&, const LoopView&)>& on_sample) {
  const Model model(cfg.plant);
  const SpatialOperator<double> op = make_operator(cfg);
  const Reference ref = make_reference(cfg.reference);
  if (!(cfg.sampling_period > 0)) throw std::invalid_argument("sampling.period must be > 0");
  if (!(cfg.t_end > 0)) throw std::invalid_argument("simulation.t_end must be > 0");
  if (cfg.controller != "pds" && cfg.controller != "none" && cfg.controller != "mpoc" && cfg.controller != "lqg")
    throw std::invalid_argument("controller.type must be 'none', 'pds', 'mpoc' or 'lqg' (got '" + cfg.controller + "')");
  const bool use_pds = cfg.controller == "pds", use_mpoc = cfg.controller == "mpoc", use_lqg = cfg.controller == "lqg";
  const bool continuous_mpoc = use_mpoc && cfg.loop_mode == "continuous";
  if (cfg.loop_mode != "sampled" && cfg.loop_mode != "continuous")
    throw std::invalid_argument("loop.mode must be 'sampled' or 'continuous' (got '" + cfg.loop_mode + "')");
  if (cfg.loop_mode == "continuous" && !use_mpoc)
    throw std::invalid_argument("loop.mode: 'continuous' is for controller.type 'mpoc'");
  // The controller's and observer's model: the plant's, or off by uncertainty.percent, with the
  // extension switches of observer.internal_model / controller.internal_model (docs/model.md).
  const Model nominal(apply_internal_model(nominal_parameters(cfg), cfg, cfg.observer.internal_model));
  const Model nominal_ctl(apply_internal_model(nominal_parameters(cfg), cfg, cfg.controller_internal_model));
  Plant plant(model, op, cfg.integrator);
  if (cfg.hub != "free" && cfg.hub != "prescribed")
    throw std::invalid_argument("plant.hub must be 'free' or 'prescribed' (got '" + cfg.hub + "')");
  if (cfg.hub == "prescribed") {
    if (cfg.controller != "none") throw std::invalid_argument("plant.hub: 'prescribed' needs controller.type 'none'");
    plant.set_prescribed_hub([ref](double t, double& th, double& thd, double& thdd) {
      const ReferenceSample r = ref.evaluate(t);
      th = r.r;
      thd = r.rd;
      thdd = r.rdd;
    });
  }
  std::unique_ptr<ContinuousPds> cont;
  PdsController sampled;
  InputTable table;
  if (cfg.controller == "none" && !cfg.inputs.file.empty()) table = InputTable::read(cfg.inputs.file);
  const std::optional<Excitation> excitation = make_loop_excitation(cfg.inputs, cfg.controller != "none");  // inputs.type chirp | multisine
  if (use_pds && cfg.pds.continuous) {
    cont = std::make_unique<ContinuousPds>(cfg.pds, ref, plant);
    plant.set_feedback(cont.get());
  }
  if (use_pds) sampled.configure(cfg.pds, cfg.sampling_period);
  const ActuatorPath actuators{cfg.actuators.tau_max, cfg.actuators.F_max, cfg.disturbance.input_ratio, cfg.disturbance.tau,
                               cfg.disturbance.F_b};
  RateLimiter rate{cfg.actuators.tau_rate_max, cfg.actuators.F_rate_max, cfg.sampling_period};
  if (rate.active() && (continuous_mpoc || (use_pds && cfg.pds.continuous)))
    throw std::invalid_argument("actuators.tau_rate_max / F_rate_max act per sample: not with a law inside the plant residual");
  // What the sampled controller and the observer measure (exact, or the paper's noise model and
  // a w'''(l) estimator). The continuous laws read the plant's exact quantities inside the residual;
  // the continuous MPOC multiplies them by the sensor's noise factors, held per sample.
  SensorModel sensor(op, cfg.sensors);
  plant.set_state(0.0, cfg.theta0, cfg.theta_d0);
  // Observer: the same beam equations, driven by the measurements (faulty initial estimate).
  std::unique_ptr<PdeObserver<double>> pde;
  std::unique_ptr<ModalObserver<double>> modal;
  ObserverSettings os = cfg.observer.settings;
  os.thdd_from_model = cfg.observer.joint_acceleration == "model";
  os.paper_injection = cfg.observer.injection == "paper";
  os.limits = cfg.faults;
  const Eigen::VectorXd w_hat0 = tip_load_shape(op, cfg.w_tip_hat0), v_hat0 = Eigen::VectorXd::Zero(op.dofs());
  if (cfg.observer.type == "pde") {
    pde = std::make_unique<PdeObserver<double>>(nominal, op);
    pde->configure(os, cfg.sampling_period);
    pde->reset(w_hat0, v_hat0);
  } else if (cfg.observer.type == "modal") {
    if (continuous_mpoc) throw std::invalid_argument("loop.mode: 'continuous' supports observer.type 'pde' or 'none'");
    modal = std::make_unique<ModalObserver<double>>(nominal, op);
    modal->configure(os, cfg.observer.modes, cfg.sampling_period);
    modal->reset(w_hat0, v_hat0);
  } else if (cfg.observer.type != "none") {
    throw std::invalid_argument("observer.type must be 'pde', 'modal' or 'none' (got '" + cfg.observer.type + "')");
  }
  if (continuous_mpoc && os.paper_injection)
    throw std::invalid_argument("loop.mode: 'continuous' supports only observer.injection 'pd'");
  std::unique_ptr<MpocController<double>> mpoc;
  if (use_mpoc) {
    mpoc = std::make_unique<MpocController<double>>(nominal_ctl, op);
    mpoc->configure(mpoc_settings(cfg), cfg.sampling_period);
  }
  // LQG (controller.type lqg): designed on the controller's nominal model; its own Kalman
  // filter starts from the scenario's initial estimate (docs/lqg.md)
  std::unique_ptr<LqgController<double>> lqg;
  ControllerFault lqg_fault = ControllerFault::Ok;
  if (use_lqg) {
    lqg = std::make_unique<LqgController<double>>(nominal_ctl, op);
    lqg->configure(lqg_settings(cfg), cfg.sampling_period);
    lqg->set_initial_estimate(cfg.theta0, cfg.theta_d0, w_hat0, v_hat0);
  }
  std::unique_ptr<ContinuousMpoc> cmpoc;
  if (continuous_mpoc) {
    cmpoc = std::make_unique<ContinuousMpoc>(*mpoc, pde.get(), ref, plant, actuators);
    plant.set_feedback(cmpoc.get());
    Eigen::VectorXd y0 = Eigen::VectorXd::Zero(2 * op.dofs() + 2 + cmpoc->aux_size());
    y0(0) = cfg.theta0;
    y0(op.dofs() + 1) = cfg.theta_d0;
    y0.tail(cmpoc->aux_size()) = cmpoc->initial_aux(w_hat0, v_hat0);
    plant.set_full_state(0.0, y0);
  }
  const bool has_observer = pde || modal;
  // continuous mode: the estimate lives in the plant's auxiliary states; copied out per sample
  Eigen::VectorXd w_cont = w_hat0, v_cont = v_hat0;
  auto w_hat = [&]() -> const Eigen::VectorXd& { return cmpoc ? w_cont : (pde ? pde->w_hat() : modal->w_hat()); };
  auto v_hat = [&]() -> const Eigen::VectorXd& { return cmpoc ? v_cont : (pde ? pde->v_hat() : modal->v_hat()); };
  int obs_status = 0, saturated = 0;
  double u_ob_now = 0, cmd_tau = 0, cmd_F = 0;
  MpocOutput mout;
  auto rec = [&]() {
    SampleRecord r = record(plant, ref);
    if (cmpoc) {
      mout = cmpoc->evaluate(plant.time(), plant.state(), &w_cont, &v_cont, &u_ob_now, &saturated);
      double tp = 0, fp = 0;
      cmd_tau = mout.tau;
      cmd_F = mout.F_b;
      actuators.apply(cmd_tau, cmd_F, tp, fp);
    }
    if (use_mpoc) {
      set_mpoc_record(r, mout);
      r.tau = cmd_tau;  // the controller's (saturated) command; the plant receives it with the disturbance
      r.F_b = cmd_F;
      r.saturated = saturated;
    } else {
      clear_mpoc_record(r);
      r.saturated = saturated;
      if (use_lqg) r.controller_fault = static_cast<int>(lqg_fault);
    }
    if (has_observer) {
      const int n = op.dofs();
      r.w_tip_hat = w_hat()(n - 1);
      r.w_tip_hat_d = v_hat()(n - 1);
      r.u_ob = cmpoc ? u_ob_now : (pde ? pde->u_ob() : modal->u_ob());
      r.V_ob = observer_error_energy(plant.beam(), cfg.observer.settings.kp, plant.w(), plant.w_t(), w_hat(), v_hat());
      r.z_l2 = l2_norm(op, (plant.w() - w_hat()).eval());
      r.observer_status = obs_status;
    } else {
      r.w_tip_hat = r.w_tip_hat_d = r.u_ob = r.V_ob = r.z_l2 = std::nan("");
    }
    return r;
  };
  const LoopView view{plant, has_observer ? &w_hat() : nullptr};
  const long steps = std::max(1L, std::lround(cfg.t_end / cfg.sampling_period));
  const double T = cfg.sampling_period;
  ArmInputs<double> u;
  u.d1 = cfg.disturbance.d1;
  u.d2 = cfg.disturbance.d2;
  // Table 2 at t = nT: one measurement, the command, the observer step over [nT, (n+1)T],
  // then the plant advances.
  Measurement meas;
  const bool held_noise = cfg.sensors.type == "noisy" && (continuous_mpoc || (use_pds && cfg.pds.continuous));
  auto command = [&](double t) {
    if (held_noise) {
      // a continuous law: this sample's noise factors, held over [t, t + T] on its exact inputs
      // (and the same factors in the sampled observer's measurement)
      const NoiseFactors f = sensor.draw_noise();
      if (cmpoc) cmpoc->hold_noise(f);
      else cont->hold_noise(f);
      plant.restart_history();
      if (!cmpoc) meas = sensor.measure(plant, f);
    } else if (!continuous_mpoc) {
      meas = sensor.measure(plant);
    }
    if (continuous_mpoc) {
      plant.set_inputs(u);  // only d1, d2: tau and F_b come from the law inside the residual
      return;
    }
    if (use_mpoc) {
      // without an observer: exact-state feedback from the plant's own beam state
      if (pde) mout = mpoc->step(meas, ref.evaluate(t), pde->w_hat(), pde->v_hat(), pde->injection(meas));
      else if (modal) mout = mpoc->step(meas, ref.evaluate(t), modal->w_hat(), modal->v_hat(), modal->u_ob());
      else mout = mpoc->step(meas, ref.evaluate(t), plant.w(), plant.w_t(), 0.0);
      cmd_tau = mout.tau;
      cmd_F = mout.F_b;
    } else if (use_lqg) {
      const ReferenceSample rs = ref.evaluate(t);
      const ControllerInput<double> in{t, meas, rs, plant.w(), plant.w_t(), 0.0};  // the estimate is not read
      const LqgCommand c = lqg->step(in);
      cmd_tau = c.tau;
      cmd_F = c.F_b;
      lqg_fault = c.fault;
    } else if (use_pds && !cfg.pds.continuous) {
      const PdsCommand c = sampled.step(meas, ref.evaluate(t));
      cmd_tau = c.tau;
      cmd_F = c.F_b;
    } else if (!use_pds && !use_lqg) {
      if (excitation) {
        excitation->at(t, cmd_tau, cmd_F);
      } else if (!table.empty()) {
        table.at(t, cmd_tau, cmd_F);
      } else {
        cmd_tau = cfg.inputs.tau;
        cmd_F = cfg.inputs.F_b;
      }
    }
    if (!(use_pds && cfg.pds.continuous)) {
      saturated = actuators.apply(cmd_tau, cmd_F, u.tau, u.F_b);
      if (rate.active()) {  // slew limit on the saturated command, then the disturbance again
        saturated |= rate.apply(cmd_tau, cmd_F);
        actuators.apply(cmd_tau, cmd_F, u.tau, u.F_b);
      }
    }
    plant.set_inputs(u);
  };
  auto estimate = [&]() {
    if (!has_observer || cmpoc) return;
    // the observer knows the command, not the actuators' disturbance
    double tau = cmd_tau, F = cmd_F;
    if ((use_pds && cfg.pds.continuous) || plant.hub_prescribed()) {  // the torque the hub actually applies
      const ArmInputs<double> a = plant.current_inputs();
      tau = a.tau;
      F = a.F_b;
    }
    obs_status = static_cast<int>(pde ? pde->step(meas, tau, F) : modal->step(meas, tau, F));
  };
  command(0.0);
  if (!cmpoc) plant.set_state(0.0, cfg.theta0, cfg.theta_d0);  // consistent accelerations with the first command
  on_sample(rec(), view);
  for (long k = 1; k <= steps; ++k) {
    estimate();
    plant.advance(T);
    command(plant.time());
    if (k % std::max(1, cfg.output_every) == 0 || k == steps) on_sample(rec(), view);
  }
}

std::vector<ModeFrequency> compute_modes(const SimulationConfig& cfg, int count) {
  const Model model(cfg.plant, /*allow_zero_tip_mass=*/true);
  const SpatialOperator<double> op = make_operator(cfg);
  const int n = op.dofs();
  if (count < 1 || count > n) throw std::invalid_argument("modes --count must be in [1, " + std::to_string(n) + "]");
  Eigen::VectorXd mu = op.mass_weights * model.rho_A();
  mu(n - 1) += model.tip_mass();
  const Eigen::MatrixXd K = model.EI() * op.stiffness;
  const Eigen::VectorXd muxi = mu.cwiseProduct(op.xi);
  const double Ihub = model.hub_inertia() + muxi.dot(op.xi);
  Eigen::MatrixXd Mclamped = mu.asDiagonal();
  // Hub free: eliminate thdd = -mu xi . vd / (I_h + sum mu xi^2)
  Eigen::MatrixXd Mfree = Mclamped - muxi * muxi.transpose() / Ihub;
  auto freqs = [&](const Eigen::MatrixXd& Mm) {
    // eigenvalues of K^-1 M are 1/omega^2: the small (physical) omegas are computed to full accuracy
    Eigen::MatrixXd A = K.fullPivLu().solve(Mm);
    Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
    std::vector<double> om;
    for (int i = 0; i < n; ++i) {
      const auto ev = es.eigenvalues()(i);
      if (ev.real() > 0) om.push_back(1.0 / std::sqrt(ev.real()));
    }
    std::sort(om.begin(), om.end());
    return om;
  };
  // M = 0 (Chebyshev): the tip node has no mass, its row is the shear condition w'''(l) = 0;
  // K^-1 M then has a zero eigenvalue (an infinite frequency), which is skipped.
  const std::vector<double> c = freqs(Mclamped), f = freqs(Mfree);
  std::vector<ModeFrequency> out;
  for (int i = 0; i < count && i < (int)c.size() && i < (int)f.size(); ++i) out.push_back({c[i], f[i]});
  return out;
}

}  // namespace flexarm
