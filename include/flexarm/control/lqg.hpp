#pragma once
/// @file lqg.hpp
/// Discrete-time LQG with integral action (controller.type: lqg; docs/lqg.md).
///
/// Design (configure(), not RT): the arm's own linearisation at rest (beam/linear_arm.hpp),
/// reduced to the rigid mode and the first `modes` free-hub flexible modes (aliased ones
/// included), exact zero-order hold at T, `delay` samples (0 or 1) of computation delay, the
/// command increment du as the LQR input (penalty r_tau, r_F), integrators of the measured
/// theta - theta_r and w(l) (weights q_int_theta, q_int_w_tip; 0 drops the state), a steady-state
/// Kalman filter on the chosen outputs, and a static feed-forward from the reference's rdd and
/// gravity (the quasi-static command that holds w(l) = 0 while the hub follows theta_r).
///
/// Real time (step()): fixed cost O(n_z^2) with n_z = 2 (1 + modes), noexcept, allocation-free
/// once configured; a non-finite input or command returns the last finite command and a
/// ControllerFault. The controller uses its own Kalman filter: the observer's estimate in the
/// ControllerInput is not read.
#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "flexarm/control/controller.hpp"
#include "flexarm/model/parameters.hpp"
#include "flexarm/numerics/ranges.hpp"
#include "flexarm/operators/spatial_operator.hpp"
#include "flexarm/control/lqg_settings.hpp"
#include "flexarm/sensors/analog_filter.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

/// The designed LQG (plain matrices; built by design_lqg, not RT). Estimator state
/// z = [eta, eta', f] over the r = 1 + modes rigid + flexible modes and the nf states f of the
/// modelled anti-alias filters (none by default); LQR state X = [z - z_ref; u_a - u_ff; integrators].
struct LqgDesign {
  int nz = 0, ni = 0, ny = 0, delay = 1;
  int r = 0, nf = 0;          ///< modes (rigid + flexible) and filter states: nz = 2 r + nf
  double T = 0, g = 0;
  Eigen::MatrixXd Ad, Bd;     ///< nz x nz, nz x 2 (exact ZOH)
  Eigen::VectorXd Bg;         ///< nz: the ZOH image of the gravity load per unit g cos(theta)
  Eigen::MatrixXd Cy;         ///< 5 x nz: all five physical outputs of LinearArm::C on the reduced state (the filters' inputs)
  Eigen::MatrixXi out_index;  ///< ny x 1: the rows of Cy the filter uses
  Eigen::MatrixXd Cm;         ///< ny x nz: the measured outputs (a filtered channel reads its filter's output)
  Eigen::MatrixXd L;          ///< nz x ny: Kalman measurement-update gain
  Eigen::MatrixXd K;          ///< 2 x (nz + 2 + ni): LQR gain on X (du = -K X)
  Eigen::MatrixXd Qx, Rx, Ax, Bx;  ///< the augmented LQR problem (for tests and analysis)
  /// feed-forward per unit rdd and per unit g cos(theta_r): reduced reference state and command
  Eigen::VectorXd zff_acc, zff_grav;  ///< nz (the eta part; eta' of the reference = [rd, 0...]; f at rest)
  Eigen::Vector2d uff_acc, uff_grav;
  Eigen::VectorXd z_rate;     ///< nz: reduced state of the rigid rate thd = 1 (eta' part)
  Eigen::VectorXd z_angle;    ///< nz: reduced state of theta = 1, w = 0 (the filters at rest on it)
  Eigen::MatrixXd F_rest;     ///< nf x 5: the filter states at rest under constant outputs y (f = F_rest y)
  Eigen::VectorXd omega;      ///< the design's modal frequencies [rad/s] (rigid first)
  Eigen::MatrixXd Tq;         ///< (N + 1) x r: q = Tq eta (the kept mode shapes)
  Eigen::MatrixXd Tq_inv;     ///< r x (N + 1): eta = Tq_inv q (rows of the modal inverse)
  int int_output[2] = {-1, -1};  ///< the output (0 theta - theta_r, 2 w(l)) of each integrator state
  double dare_residual = 0, kalman_residual = 0;
};

/// Designs the LQG on `model` (the controller's nominal arm) and the operator. Throws
/// std::invalid_argument naming the controller.lqg key for bad settings, std::runtime_error
/// when a Riccati equation has no stabilising solution. Not RT.
LqgDesign design_lqg(const Model& model, const SpatialOperator<double>& op, const LqgSettings& s, double T);


/// What LqgController::step returns.
struct LqgCommand : ControlCommand {};

/// The LQG block (controller.hpp shape). Scalar/N: the operator type of the loop (the design
/// itself is done in double on a dynamic-size copy of the operator).
template <typename Scalar = double, int N = Eigen::Dynamic>
class LqgController {
 public:
  using Op = SpatialOperator<Scalar, N>;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  /// Keeps the nominal model and a copy of the operator. Not RT.
  LqgController(const Model& nominal, const Op& op)
      : model_(nominal), op_(op.template cast<double, Eigen::Dynamic>()) {}

  /// Designs the gains for period T (see design_lqg) and allocates the workspace. Not RT; throws.
  void configure(const LqgSettings& s, double T) {
    check_range(sampling_period_range(), T);
    d_ = design_lqg(model_, op_, s, T);
    zp_.setZero(d_.nz);
    zf_.setZero(d_.nz);
    X_.setZero(d_.nz + 2 + d_.ni);
    innov_.setZero(d_.ny);
    yall_.setZero(5);
    du_.setZero();
    ff_ = s.feedforward;
    tau_max_ = s.tau_max;
    F_max_ = s.F_max;
    configured_ = true;
    reset();
  }

  /// Back to rest: zero estimate, command and integrators. RT-safe.
  void reset() noexcept {
    zp_.setZero();
    iz_[0] = iz_[1] = 0;
    ua_.setZero();
    last_ = LqgCommand{};
    rdd_prev_ = 0;
    started_ = false;
  }

  /// Initial estimate (e.g. the scenario's faulty w_hat(l)) on the physical state: projected on
  /// the kept modes. Call after reset(). Not RT (small products, allocates temporaries).
  template <typename V1, typename V2>
  void set_initial_estimate(double theta, double thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) {
    const int n = op_.dofs();
    Eigen::VectorXd q(n + 1), qd(n + 1);
    q(0) = theta;
    qd(0) = thd;
    for (int j = 0; j < n; ++j) {
      q(j + 1) = double(w(j));
      qd(j + 1) = double(v(j));
    }
    const int r = d_.r;
    zp_.head(r) = d_.Tq_inv * q;
    zp_.segment(r, r) = d_.Tq_inv * qd;
    // the filters at rest on the initial outputs
    if (d_.nf > 0) zp_.tail(d_.nf) = d_.F_rest * (d_.Cy * zp_);
  }

  /// One sample: measurement update, LQR on the deviation from the reference, prediction.
  /// Returns the command held over [t, t + T) (with delay 1: the one computed at the previous
  /// sample). RT-safe: noexcept, allocation-free, fixed cost; never non-finite.
  template <int N2>
  LqgCommand step(const ControllerInput<Scalar, N2>& in) noexcept {
    const Measurement& m = in.m;
    const ReferenceSample& ref = in.ref;
    const bool finite = configured_ && std::isfinite(m.theta) && std::isfinite(m.theta_d) && std::isfinite(m.w_tip) &&
                        std::isfinite(m.w_tip_d) && std::isfinite(m.w3_tip) && std::isfinite(ref.r) &&
                        std::isfinite(ref.rd) && std::isfinite(ref.rdd);
    if (!finite) return safe(ControllerFault::NonFiniteInput);
    const int nz = d_.nz, r = d_.r;
    yall_ << m.theta, m.theta_d, m.w_tip, m.w_tip_d, m.w3_tip;
    for (int k = 0; k < d_.ny; ++k) innov_(k) = yall_(d_.out_index(k)) - d_.Cm.row(k).dot(zp_);
    zf_ = zp_;
    zf_.noalias() += d_.L * innov_;
    // reference state and feed-forward at t (and extrapolated to t + T for the delayed command)
    const double gc = ff_ ? d_.g * std::cos(ref.r) : 0.0, acc = ff_ ? ref.rdd : 0.0;
    Eigen::Vector2d uff_now = acc * d_.uff_acc + gc * d_.uff_grav;
    X_.head(nz) = zf_ - ref.r * d_.z_angle - ref.rd * d_.z_rate;
    if (ff_) X_.head(r) -= acc * d_.zff_acc.head(r) + gc * d_.zff_grav.head(r);
    X_.segment(nz, 2) = ua_ - uff_now;
    for (int k = 0; k < d_.ni; ++k) X_(nz + 2 + k) = iz_[integrator_of(k)];
    du_.noalias() = -d_.K * X_;
    // the feed-forward of the sample the new command is applied at
    const double rdd_next = started_ ? 2 * ref.rdd - rdd_prev_ : ref.rdd;
    const double r_next = ref.r + d_.T * ref.rd + 0.5 * d_.T * d_.T * ref.rdd;
    const Eigen::Vector2d uff_next =
        d_.delay == 1 ? Eigen::Vector2d((ff_ ? rdd_next : 0.0) * d_.uff_acc + (ff_ ? d_.g * std::cos(r_next) : 0.0) * d_.uff_grav)
                      : uff_now;
    Eigen::Vector2d u_new = uff_next + (ua_ - uff_now) + du_;
    const Eigen::Vector2d u_raw = u_new;
    if (tau_max_ > 0) u_new(0) = std::min(std::max(u_new(0), -tau_max_), tau_max_);
    if (F_max_ > 0) u_new(1) = std::min(std::max(u_new(1), -F_max_), F_max_);
    if (!u_new.allFinite() || !zf_.allFinite()) return safe(ControllerFault::NonFiniteCommand);
    const Eigen::Vector2d u_out = d_.delay == 1 ? ua_ : u_new;
    // integrators of the measured errors (after the gain: i_{k+1} = i_k + T e_k); held while a
    // command limit is active (conditional integration: no integrator wind-up)
    if (u_new == u_raw) {
      iz_[0] += d_.T * (m.theta - ref.r);
      iz_[1] += d_.T * m.w_tip;
    }
    // prediction with the command applied over [t, t + T) and gravity at the measured angle
    zp_.noalias() = d_.Ad * zf_;
    zp_.noalias() += d_.Bd * u_out;
    if (d_.g != 0.0) zp_ += (d_.g * std::cos(m.theta)) * d_.Bg;
    ua_ = u_new;
    rdd_prev_ = ref.rdd;
    started_ = true;
    last_.tau = u_out(0);
    last_.F_b = u_out(1);
    last_.fault = ControllerFault::Ok;
    return last_;
  }

  /// Analysis only, NOT real-time (allocates): the state the next step() reads,
  /// x = [z_{k|k-1}; u_a; the integrators in use] (the order of lqg_linear_controller), for the
  /// finite-difference linearisation of the real-time path (loop/linear_analysis.hpp).
  Eigen::VectorXd linear_state() const {
    Eigen::VectorXd x(d_.nz + 2 + d_.ni);
    x << zp_, ua_, Eigen::VectorXd::Zero(d_.ni);
    for (int k = 0; k < d_.ni; ++k) x(d_.nz + 2 + k) = iz_[integrator_of(k)];
    return x;
  }
  /// Sets the state of linear_state() (a running controller). Analysis only, NOT real-time;
  /// throws std::invalid_argument on a wrong size.
  void set_linear_state(const Eigen::VectorXd& x) {
    if (x.size() != d_.nz + 2 + d_.ni) throw std::invalid_argument("LqgController::set_linear_state: wrong size");
    zp_ = x.head(d_.nz);
    ua_ = x.segment(d_.nz, 2);
    for (int k = 0; k < d_.ni; ++k) iz_[integrator_of(k)] = x(d_.nz + 2 + k);
    started_ = true;
  }

  const LqgDesign& design() const noexcept { return d_; }
  /// the filtered reduced state z_{k|k} of the last step
  const Eigen::VectorXd& estimate() const noexcept { return zf_; }

 private:
  // integrator k of the design: iz_[0] integrates theta - theta_r, iz_[1] w(l)
  int integrator_of(int k) const noexcept { return d_.int_output[k] == 0 ? 0 : 1; }
  LqgCommand safe(ControllerFault f) noexcept {
    LqgCommand c = last_;
    c.fault = f;
    return c;
  }
  Model model_;
  SpatialOperator<double> op_;
  LqgDesign d_;
  Eigen::VectorXd zp_, zf_, X_, innov_, yall_;
  Eigen::Vector2d ua_ = Eigen::Vector2d::Zero(), du_ = Eigen::Vector2d::Zero();
  double iz_[2] = {0, 0};
  double rdd_prev_ = 0, tau_max_ = 0, F_max_ = 0;
  bool ff_ = true, configured_ = false, started_ = false;
  LqgCommand last_;
};

}  // namespace flexarm
