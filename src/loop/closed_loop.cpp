#include "flexarm/loop/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/excitation.hpp"
#include "flexarm/loop/arm_loop.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/continuous_mpoc.hpp"
#include "flexarm/loop/continuous_pds.hpp"
#include "flexarm/loop/plant_sensing.hpp"
#include "flexarm/numerics/dense_factorizations.hpp"
#include "flexarm/numerics/eigen_decomposition.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

namespace flexarm {

namespace {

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

// max over xi of |w(xi)|: the interpolant on the uniform points and the nodes themselves
// (one matrix-vector product into the preallocated `fine`: a row-by-row dot product of the
// column-major E was an eighth of a sampled run on the exponential plant)
void set_beam_max(SampleRecord& s, const Plant& p, const Eigen::MatrixXd& E, const Eigen::VectorXd& xi_fine,
                  Eigen::VectorXd& fine) {
  const auto w = p.w();
  const Eigen::VectorXd& xn = p.beam().op().xi;
  double best = 0, at = 0;
  for (Eigen::Index j = 0; j < w.size(); ++j)
    if (std::abs(w(j)) > best) {
      best = std::abs(w(j));
      at = xn(j);
    }
  fine.noalias() = E * w;
  for (Eigen::Index i = 0; i < E.rows(); ++i) {
    const double v = std::abs(fine(i));
    if (v > best) {
      best = v;
      at = xi_fine(i);
    }
  }
  s.w_beam_max = best;
  s.xi_beam_max = at;
}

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
  r.controller_fault = static_cast<int>(o.fault);
}
void clear_mpoc_record(SampleRecord& r, ControllerFault fault) {
  MpocOutput o;
  const double nan = std::nan("");
  o.e1 = o.e2 = o.V = o.V_t = o.V_f = o.delta1 = o.delta2 = o.xi0 = nan;
  o.s_hat = {{nan, nan, nan, nan}};
  o.fault = fault;
  set_mpoc_record(r, o);
}

/// One run of the loop of a config: the plant and the real-time path built by the assembly.
/// Table 2 at t = nT: one measurement, the command, the record, the observer step over
/// [nT, (n+1)T], the plant advance. A sampled run with a free hub is the config's simulated arm
/// behind the arm interface (loop/arm_loop.hpp), the loop flexarm-rt and serve-arm run; the
/// others put a law inside the plant residual (loop.mode continuous, controller.pds.continuous)
/// or prescribe the hub's motion, and run their own sample loop (run_with_law).
class ClosedLoopRun {
 public:
  using OnSample = std::function<void(const SampleRecord&, const LoopView&)>;

  explicit ClosedLoopRun(const SimulationConfig& cfg)
      : cfg_(cfg),
        op_(make_operator(cfg)),
        ref_(make_reference(cfg.reference)),
        plant_(Model(arm_parameters(cfg)), op_, cfg.integrator),
        path_(make_realtime_path(cfg, op_)),
        disturbance_(input_disturbance(cfg)),
        actuators_(actuator_path(cfg)),
        w_cont_(initial_estimate(cfg, op_)),
        v_cont_(Eigen::VectorXd::Zero(op_.dofs())),
        beam_rows_(beam_interpolation_rows(op_, xi_fine_)) {
    if (!is_sampled_arm_config(cfg)) start_law();
  }

  void run(const OnSample& on_sample) {
    if (is_sampled_arm_config(cfg_)) run_on_arm(on_sample);
    else run_with_law(on_sample);
  }

 private:
  long sample_count() const { return std::max(1L, std::lround(cfg_.t_end / cfg_.sampling_period)); }
  bool records(long k, long steps) const { return k % std::max(1, cfg_.output_every) == 0 || k == steps; }

  // the sampled loop: SimulatedArm (the plant, the path's sensor stage, the actuators'
  // disturbance) and the two halves of control_sample, the record between them (the estimate
  // and the command of the same sample). The last sample's observer step is not recorded.
  void run_on_arm(const OnSample& on_sample) {
    SimulatedArm<> arm(plant_, path_, cfg_);
    const LoopView view{plant_, has_observer() ? &w_hat() : nullptr};
    const long steps = sample_count();
    for (long k = 0; k <= steps; ++k) {
      ArmSample<Eigen::Dynamic> s = command_sample(arm, path_, ref_);
      cmd_ = s.u;
      if (records(k, steps)) on_sample(make_record(), view);
      observe_sample(path_, s);
      obs_status_ = static_cast<int>(s.observer);
      if (k < steps) arm.advance();
    }
  }

  // a law inside the residual or a prescribed hub: the plant's set-up for it
  void start_law() {
    continuous_pds_ = cfg_.controller == ControllerKind::Pds && cfg_.pds.continuous;
    if (cfg_.hub == HubMode::Prescribed) {
      const Reference ref = ref_;
      plant_.set_prescribed_hub([ref](double t, double& th, double& thd, double& thdd) {
        const ReferenceSample r = ref.evaluate(t);
        th = r.r;
        thd = r.rd;
        thdd = r.rdd;
      });
    }
    if (continuous_pds_) {
      pds_law_ = std::make_unique<ContinuousPds>(cfg_.pds, ref_, plant_);
      plant_.set_feedback(pds_law_.get());
    }
    plant_.set_state(0.0, cfg_.theta0, cfg_.theta_d0);
    if (cfg_.loop_mode == LoopMode::Continuous) start_continuous_mpoc();  // the validator allows it for MPOC only
    inputs_.d1 = cfg_.disturbance.d1;
    inputs_.d2 = cfg_.disturbance.d2;
    // the continuous laws see the sensor's noise factors, held over each sample
    held_noise_ = cfg_.sensors.type == SensorType::Noisy && (mpoc_law_ || continuous_pds_);
  }

  void run_with_law(const OnSample& on_sample) {
    const LoopView view{plant_, has_observer() ? &w_hat() : nullptr};
    const long steps = sample_count();
    command(0.0);
    if (!mpoc_law_) plant_.set_state(0.0, cfg_.theta0, cfg_.theta_d0);  // consistent accelerations with the first command
    on_sample(make_record(), view);
    for (long k = 1; k <= steps; ++k) {
      estimate();
      advance_sample(plant_, path_.sensor(), cfg_.sampling_period);  // with the sensors' analog front end
      command(plant_.time());
      if (records(k, steps)) on_sample(make_record(), view);
    }
  }

  // loop.mode: continuous: the observer's estimate and s_hat become auxiliary states of the plant
  void start_continuous_mpoc() {
    auto* mpoc = path_.controller_if<MpocController<double>>();
    if (!mpoc) throw std::invalid_argument("loop.mode: 'continuous' is for controller.type 'mpoc' (validate_config)");
    mpoc_law_ = std::make_unique<ContinuousMpoc>(*mpoc, path_.observer_if<PdeObserver<double>>(), ref_, plant_, actuators_);
    plant_.set_feedback(mpoc_law_.get());
    Eigen::VectorXd y0 = Eigen::VectorXd::Zero(2 * op_.dofs() + 2 + mpoc_law_->aux_size());
    y0(0) = cfg_.theta0;
    y0(op_.dofs() + 1) = cfg_.theta_d0;
    y0.tail(mpoc_law_->aux_size()) = mpoc_law_->initial_aux(w_cont_, v_cont_);
    plant_.set_full_state(0.0, y0);
  }

  bool has_observer() const { return path_.has_observer(); }
  const Eigen::VectorXd& w_hat() const { return mpoc_law_ ? w_cont_ : path_.w_hat(); }
  const Eigen::VectorXd& v_hat() const { return mpoc_law_ ? v_cont_ : path_.v_hat(); }

  // the measurement of sample t and the command held over [t, t + T] (with a continuous law
  // only its noise factors, d1 and d2; a prescribed hub takes the path's F_b)
  void command(double t) {
    if (held_noise_) {
      // a continuous law: this sample's noise factors, held over [t, t + T] on its exact inputs
      // (and the same factors in the sampled observer's measurement)
      const NoiseFactors f = path_.sensor().draw_noise();
      if (mpoc_law_) mpoc_law_->hold_noise(f);
      else pds_law_->hold_noise(f);
      plant_.restart_history();
      if (!mpoc_law_) meas_ = path_.measure_with_noise(plant_.theta(), plant_.theta_d(), plant_.w(), plant_.w_t(),
                                                      plant_.theta_dd(), f);
    } else if (!mpoc_law_) {
      meas_ = path_.measure(plant_.theta(), plant_.theta_d(), plant_.w(), plant_.w_t(), plant_.theta_dd());
    }
    if (!mpoc_law_ && !continuous_pds_) {
      cmd_ = path_.command(t, meas_, ref_.evaluate(t));
      disturbance_.apply(cmd_.tau, cmd_.F_b, inputs_.tau, inputs_.F_b);
    }
    plant_.set_inputs(inputs_);  // with a law in the residual only d1, d2: tau and F_b come from the law
  }

  // the observer step over [t, t + T]: it knows the command, not the actuators' disturbance
  void estimate() {
    if (!has_observer() || mpoc_law_) return;
    double tau = cmd_.tau, F = cmd_.F_b;
    if (continuous_pds_ || plant_.hub_prescribed()) {  // the torque the hub actually applies
      const ArmInputs<double> a = plant_.current_inputs();
      tau = a.tau;
      F = a.F_b;
    }
    obs_status_ = static_cast<int>(path_.advance_observer(meas_, tau, F));
  }

  SampleRecord make_record() {
    SampleRecord r = record(plant_, ref_);
    set_beam_max(r, plant_, beam_rows_, xi_fine_, beam_fine_);
    if (mpoc_law_) {
      int saturated = 0;
      const MpocOutput o = mpoc_law_->evaluate(plant_.time(), plant_.state(), &w_cont_, &v_cont_, &u_ob_cont_, &saturated);
      double tp = 0, fp = 0;
      cmd_.tau = o.tau;
      cmd_.F_b = o.F_b;
      actuators_.apply(cmd_.tau, cmd_.F_b, tp, fp);
      cmd_.saturated = saturated;
      cmd_.diagnostics = o;
    }
    if (const auto* mpoc = std::get_if<MpocOutput>(&cmd_.diagnostics)) {
      set_mpoc_record(r, *mpoc);
      r.tau = cmd_.tau;  // the controller's (limited) command; the plant receives it with the disturbance
      r.F_b = cmd_.F_b;
    } else {
      clear_mpoc_record(r, cmd_.fault);
    }
    r.saturated = cmd_.saturated;
    if (has_observer()) {
      const int n = op_.dofs();
      r.w_tip_hat = w_hat()(n - 1);
      r.w_tip_hat_d = v_hat()(n - 1);
      r.u_ob = mpoc_law_ ? u_ob_cont_ : path_.u_ob();
      r.V_ob = observer_error_energy(plant_.beam(), cfg_.observer.settings.kp, plant_.w(), plant_.w_t(), w_hat(), v_hat());
      r.z_l2 = l2_norm(op_, (plant_.w() - w_hat()).eval());
      r.observer_status = obs_status_;
    } else {
      r.w_tip_hat = r.w_tip_hat_d = r.u_ob = r.V_ob = r.z_l2 = std::nan("");
    }
    return r;
  }

  const SimulationConfig& cfg_;
  const SpatialOperator<double> op_;
  const Reference ref_;
  Plant plant_;
  RealTimePath<> path_;
  const InputDisturbance disturbance_;  // sampled modes: the actuators' input disturbance of (71)
  const ActuatorPath actuators_;        // continuous MPOC: saturation and disturbance inside the residual
  std::unique_ptr<ContinuousPds> pds_law_;
  std::unique_ptr<ContinuousMpoc> mpoc_law_;
  bool continuous_pds_ = false, held_noise_ = false;
  ArmInputs<double> inputs_;
  Measurement meas_;
  RealTimePath<>::Command cmd_;
  int obs_status_ = 0;
  // loop.mode continuous: the estimate lives in the plant's auxiliary states; copied out per sample
  Eigen::VectorXd w_cont_, v_cont_;
  double u_ob_cont_ = 0;
  // the whole-beam metric: interpolation rows onto uniform points (beam_interpolation_rows)
  Eigen::VectorXd xi_fine_;
  const Eigen::MatrixXd beam_rows_;
  Eigen::VectorXd beam_fine_ = Eigen::VectorXd::Zero(beam_rows_.rows());
};

}  // namespace

Eigen::MatrixXd beam_interpolation_rows(const SpatialOperator<double>& op, Eigen::VectorXd& xi) {
  const int n = op.dofs();
  xi = Eigen::VectorXd::LinSpaced(kBeamMaxPoints, 0.0, op.length);
  Eigen::MatrixXd E(kBeamMaxPoints, n);
  auto fill = [&](const auto& built) {
    for (int i = 0; i < kBeamMaxPoints; ++i) E.row(i) = built.evaluation_row(xi(i), 0);
  };
  if (op.method == SpatialMethod::Chebyshev) fill(ChebyshevOperator<double>(op.length, n));
  else fill(FiniteDifferenceOperator<double>(op.length, n));
  return E;
}

void run_closed_loop(const SimulationConfig& cfg, const std::function<void(const SampleRecord&, const Plant&)>& on_sample) {
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const LoopView&)>(
                           [&](const SampleRecord& r, const LoopView& v) { on_sample(r, v.plant); }));
}

void run_closed_loop(const SimulationConfig& cfg, const std::function<void(const SampleRecord&, const LoopView&)>& on_sample) {
  ClosedLoopRun(cfg).run(on_sample);
}

std::vector<ModeFrequency> compute_modes(const SimulationConfig& cfg, int count) {
  const Model model(arm_parameters(cfg), /*allow_zero_tip_mass=*/true);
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
    const Eigen::VectorXcd evs = eigenvalues(A);
    std::vector<double> om;
    for (int i = 0; i < n; ++i) {
      const auto ev = evs(i);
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
