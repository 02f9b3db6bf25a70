#pragma once
/// @file plant.hpp
/// The simulated arm: the semi-discrete PDE model (beam/beam_dynamics.hpp), integrated by
/// SUNDIALS IDAS (IDA's variable-order BDF plus forward sensitivities for identification,
/// enable_sensitivities; integrator.type: ida, the reference) or by the fixed-step
/// generalised-alpha method (integrator.type: generalized_alpha, beam/generalized_alpha.hpp:
/// Newton on the same residual with the same analytic Jacobian) or by exponential stepping
/// (integrator.type: exponential: x' = A x + N(t, x) with A the arm linearised at rest, a
/// continuous law's gradient folded in, propagated exactly by e^{hA} and the phi-functions,
/// the remainder N = f - A x by Cox-Matthews ETD-RK4), on the full nodal model
/// (plant.model: full) or on its Galerkin projection onto the first plant.modes clamped modes
/// (plant.model: modal; the rotation coupling, hub row and gravity kept). docs/fast-plant.md.
///
/// Block (Drake style)
///  - inputs : hub torque tau, tip force F_b, disturbances d1, d2 (zero-order hold, set_inputs),
///             or a ContinuousFeedback law evaluated inside the residual (set_feedback);
///  - state  : theta, w_1..w_N, thd, v_1..v_N (+ the feedback law's auxiliary states);
///  - outputs: theta, thd, thdd, w and w_t on the grid, w(l), w_t(l), w'''(l), w''(0),
///             energy E = T + V (eqs. 5-6) and the input power.
/// advance(T) integrates one sample period; IDA is re-initialised (with consistent
/// accelerations computed from the model, not IDACalcIC) only when the held inputs changed;
/// the generalised-alpha history restarts from the consistent accelerations then.
/// Not real-time (IDA allocates internally on re-init); intended for simulation.
#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>
#include "flexarm/beam/beam_dynamics.hpp"
#include "flexarm/beam/generalized_alpha.hpp"
#include "flexarm/numerics/dense_factorizations.hpp"
#include "flexarm/plant/integrator_settings.hpp"

namespace flexarm {

struct PlantExponential;  // src/plant/plant_exponential.hpp

/// Raised when IDA fails; what() gives the simulated time and IDA's cause.
class IntegrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Cumulative solver statistics.
struct IntegratorStats {
  long steps = 0, residual_evals = 0, jacobian_evals = 0, restarts = 0;
};

/// A control law evaluated inside the plant's residual (continuous-time feedback).
/// y is the plant state [theta, w(N), thd, v(N), aux...].
class ContinuousFeedback {
 public:
  virtual ~ContinuousFeedback() = default;
  /// number of auxiliary states (e.g. the integral of the tracking error)
  virtual int aux_size() const { return 0; }
  /// inputs at time t; when dtau/dF are non-null, also their gradients w.r.t. y (length y.size())
  virtual void inputs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& tau, double& F_b,
                      double* dtau, double* dF) = 0;
  /// true when the law holds sampled values (sample-and-hold measurement noise) that jump at the
  /// end of every advance(): the plant then stops exactly there, and the caller announces each
  /// jump with Plant::restart_history(). false: the law is continuous in t, IDA steps freely.
  virtual bool jumps_at_samples() const { return false; }
  /// whether auxiliary state k is a rate (excluded from the position-only local error test)
  virtual bool aux_is_rate(int /*k*/) const { return false; }
  /// auxiliary state derivatives z' = f(t, y); gradient rows d f_i / d y into dz (aux_size x y.size()) if non-null
  virtual void aux_rhs(double /*t*/, const Eigen::Ref<const Eigen::VectorXd>& /*y*/, Eigen::Ref<Eigen::VectorXd> /*zdot*/,
                       Eigen::MatrixXd* /*dz*/) {}
};

class Plant {
 public:
  using Op = SpatialOperator<double>;
  /// Builds the IDA problem; throws ParameterError / std::invalid_argument on bad settings.
  Plant(const Model& model, const Op& op, const IntegratorSettings& settings = {});
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  /// Set the state (beam at rest in the rotating frame if w, v are empty) at time t.
  void set_state(double t, double theta, double theta_d, const Eigen::VectorXd& w = {}, const Eigen::VectorXd& v = {});
  /// Set the whole state vector [theta, w, thd, v, aux...] (size 2N + 2 + aux) at time t.
  void set_full_state(double t, const Eigen::VectorXd& y);
  /// Zero-order-hold inputs from now on (ignored for tau/F_b while a feedback law is set).
  void set_inputs(const ArmInputs<double>& u);
  /// Continuous feedback law (nullptr: use the held inputs). The plant does not own it.
  /// With integrator.type generalized_alpha or exponential a law with auxiliary states is rejected
  /// (std::invalid_argument): those steps integrate the arm's own unknowns only; with auto such a
  /// law makes the plant use IDA.
  void set_feedback(ContinuousFeedback* law);
  /// Prescribed hub motion theta(t) (plant.hub: prescribed; e.g. the spin-up of Kane, Ryan and
  /// Banerjee 1987): the hub equation (11) is replaced by thdd = thdd_p(t), the hub torque is an
  /// output (hub_torque(), reported as tau by current_inputs()), tau of the held inputs is
  /// ignored. Call before set_state(), which then takes theta and thd from the motion. An empty
  /// function restores the free hub. Not with a feedback law.
  using HubMotion = std::function<void(double t, double& theta, double& theta_d, double& theta_dd)>;
  void set_prescribed_hub(HubMotion motion);
  bool hub_prescribed() const noexcept { return static_cast<bool>(hub_motion_); }
  /// the torque the hub equation (11) takes for the current state (prescribed hub; else the applied tau)
  double hub_torque() const noexcept { return hub_torque_; }
  /// The residual jumps at time() (a feedback law's held values changed): recompute the
  /// consistent derivatives and restart the BDF history at the next advance().
  void restart_history();
  /// Integrate from time() to time() + dt. Throws IntegrationError on failure.
  void advance(double dt);
  /// Build ahead of time what advance(dt) needs for this sample length (the exponential plant's
  /// linearisation and matrix exponentials, ~5 ms at N = 20; nothing for IDA or generalised-alpha),
  /// so that the first advance(dt) costs what the others do (a fixed-rate loop calls it before its
  /// first period). Call after set_feedback() / set_prescribed_hub(). Not real-time safe.
  void prepare(double dt);

  double time() const noexcept { return t_; }
  double theta() const noexcept { return y_(0); }
  double theta_d() const noexcept { return y_(n_ + 1); }
  double theta_dd() const noexcept { return yp_(n_ + 1); }
  Eigen::Ref<const Eigen::VectorXd> w() const noexcept { return y_.segment(1, n_); }
  Eigen::Ref<const Eigen::VectorXd> w_t() const noexcept { return y_.segment(n_ + 2, n_); }
  Eigen::Ref<const Eigen::VectorXd> w_tt() const noexcept { return yp_.segment(n_ + 2, n_); }
  Eigen::Ref<const Eigen::VectorXd> aux() const noexcept { return y_.tail(naux_); }
  const Eigen::VectorXd& state() const noexcept { return y_; }
  double w_tip() const noexcept { return y_(n_); }
  double w_tip_d() const noexcept { return y_(2 * n_ + 1); }
  double w_tip_dd() const noexcept { return yp_(2 * n_ + 1); }
  /// w'''(l): consistent tip shear / EI
  double w3_tip() const noexcept { return beam_.op().tip_third_derivative(w()); }
  /// w''(0): consistent root curvature
  double w2_root() const noexcept { return beam_.op().root_second_derivative(w()); }
  /// the inputs acting now (held inputs or the feedback law's output)
  ArmInputs<double> current_inputs() const;
  double kinetic_energy() const noexcept { return beam_.kinetic_energy(theta_d(), w(), w_t()); }
  double potential_energy() const { return beam_.potential_energy(theta(), w()); }
  double energy() const { return kinetic_energy() + potential_energy(); }
  double input_power() const { return beam_.input_power(theta_d(), w_t(), current_inputs()); }
  /// power dissipated by the beam's damping (plant.kelvin_voigt, plant.air_damping), >= 0 for smooth states
  double dissipation_power() const noexcept { return beam_.dissipation_power(w_t()); }
  const IntegratorStats& stats() const noexcept { return stats_; }

  /// Forward sensitivities (SUNDIALS IDAS) of the state with respect to Ns model parameters p_i,
  /// for identification (docs/identification.md, "Exact gradients"). plus[i] / minus[i] are the
  /// model with p_i times (1 + h) / (1 - h): dF/d ln p_i is their residual difference / 2h (exact
  /// where the residual is linear in p_i, as for EI, rho_A, tip_mass, hub_inertia and the
  /// damping coefficients); F_y s + F_y' s' comes from the analytic Jacobian. The sensitivities
  /// are integrated with the state (staggered corrector, in the local error test) and
  /// re-initialised with consistent s' at every IDA re-initialisation (input change). They
  /// start at zero at set_state() / set_full_state() (the initial state does not depend on p).
  /// Only integrator.type ida (or auto, which then uses IDA), plant.model full, without a feedback law or prescribed hub
  /// (std::invalid_argument otherwise). Call before set_state(). Not real-time safe.
  void enable_sensitivities(const std::vector<Model>& plus, const std::vector<Model>& minus, double h);
  /// d state / d ln p_i at time(): column i, state order [theta, w, thd, v] (size 2N + 2 x Ns);
  /// empty without enable_sensitivities(). Real-time safe (a reference).
  const Eigen::MatrixXd& sensitivities() const noexcept { return sens_; }
  /// IDAS sensitivity residual callback (public for the C trampoline, not user API)
  int sensitivity_residual(double t, const double* y, const double* yp, const double* const* s, const double* const* sp,
                           double* const* rs);
  BeamDynamics<double>& beam() noexcept { return beam_; }
  const BeamDynamics<double>& beam() const noexcept { return beam_; }
  int dofs() const noexcept { return n_; }
  /// true for plant.model: modal
  bool modal() const noexcept { return modal_; }
  /// beam unknowns actually integrated: N (full) or the mode count (modal)
  int reduced_dofs() const noexcept { return nr_; }
  /// the mode shapes in use (N x m; empty for the full model) and their clamped frequencies [rad/s]
  const Eigen::MatrixXd& mode_shapes() const noexcept { return Phi_; }
  const Eigen::VectorXd& mode_frequencies() const noexcept { return omega_; }
  bool generalized_alpha() const noexcept { return ga_mode_; }
  bool exponential() const noexcept { return exp_mode_; }
  /// exponential stepping: the current sub-step level j (dt / 2^j per sub-step); -1 otherwise
  int exponential_level() const noexcept;

  // IDA callbacks in the integration coordinates ([theta, w, thd, v, aux] for the full model,
  // [theta, eta, thd, eta', aux] for the modal one); public for the C trampolines, not user API
  int residual(double t, const double* y, const double* yp, double* r);
  int jacobian(double t, double cj, const double* y, const double* yp, double* J_colmajor);

 private:
  int residual_nodal(double t, const double* y, const double* yp, double* r);
  int jacobian_nodal(double t, double cj, const double* y, const double* yp, double* J_colmajor);
  void resize_state();
  void consistent_yp();
  void consistent_yp_modal();
  void expand(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y) const;  // modal -> nodal
  void project(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> x) const;  // nodal -> modal
  Eigen::VectorXd& xs() noexcept { return modal_ ? x_ : y_; }   // integration state
  Eigen::VectorXd& xps() noexcept { return modal_ ? xp_ : yp_; }
  void advance_ga(double dt);
  // exponential stepping (src/plant/plant_exponential.cpp)
  void advance_exp(double dt);
  void exp_configure();
  void exp_set_sample_length(double dt);
  void exp_ensure_level(int j);
  double exp_sample(double h, int k);
  void exp_accelerations(double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> acc);
  void exp_remainder(double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> N);
  void ga_step(double h);
  void reinit();
  void reinit_sensitivities(bool first);
  void sensitivity_jacobians(double t, const double* y, const double* yp);  // Jy_ = F_y, Jyp_ = F_y'
  void parameter_residuals(const double* y, const double* yp);              // Fp_ = dF / d ln p (beam rows)
  ArmInputs<double> inputs_at(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double* dtau, double* dF) const;
  BeamDynamics<double> beam_;
  IntegratorSettings settings_;
  int n_ = 0, naux_ = 0, size_ = 0;
  int nr_ = 0, rsize_ = 0;  // integrated beam unknowns and integration-state size
  bool modal_ = false, ga_mode_ = false, exp_mode_ = false, auto_mode_ = false;
  double t_ = 0;
  Eigen::VectorXd y_, yp_;
  // modal model: shapes, the mass-weighted projector Mm^-1 Phi^T diag(mu), the reduced state
  Eigen::MatrixXd Phi_, Pi_, Jn_, Jr0_;
  Eigen::VectorXd omega_, x_, xp_, yn_, ypn_, rn_;
  // generalised-alpha workspace
  GeneralizedAlpha<double> ga_;
  Eigen::VectorXd acc_, a1_, da_, xpred_, vpred_, yal_, ypal_, rres_;
  Eigen::MatrixXd Jga_, Gga_;
  Eigen::PartialPivLU<Eigen::MatrixXd> ga_lu_;
  bool ga_jac_valid_ = false;
  ArmInputs<double> held_{};
  ContinuousFeedback* law_ = nullptr;
  HubMotion hub_motion_;
  double hub_torque_ = 0;
  bool need_reinit_ = true;
  IntegratorStats stats_;
  Eigen::VectorXd rw_, grad_tau_, grad_F_;
  Eigen::MatrixXd Jb_, dz_;
  // forward sensitivities: perturbed beams, d y / d ln p, s', workspace
  std::vector<std::unique_ptr<BeamDynamics<double>>> sens_plus_, sens_minus_;
  double sens_h_ = 0;
  Eigen::MatrixXd sens_, sensp_, Jy_, Jyp_, Fp_;
  Eigen::VectorXd rwp_;
  struct Ida;
  std::unique_ptr<Ida> ida_;
  std::unique_ptr<PlantExponential> ex_;
};

}  // namespace flexarm
