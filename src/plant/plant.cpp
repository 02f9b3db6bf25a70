#include "flexarm/plant/plant.hpp"

#include <idas/idas.h>  // IDAS: IDA plus forward sensitivities (same functions)
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "flexarm/beam/clamped_modes.hpp"
#include "flexarm/numerics/pair_elimination.hpp"
#include "plant_exponential.hpp"

#include <sundials/sundials_linearsolver.h>

namespace flexarm {

struct Plant::Ida {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr, yp = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  bool initialised = false;
  std::string last_error;
  int ns = 0;  // forward sensitivities (enable_sensitivities)
  N_Vector *yS = nullptr, *ypS = nullptr;
  ~Ida() {
    if (mem) IDAFree(&mem);
    if (yS) N_VDestroyVectorArray(yS, ns);
    if (ypS) N_VDestroyVectorArray(ypS, ns);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (yp) N_VDestroy(yp);
    if (ctx) SUNContext_Free(&ctx);
  }
};

namespace {

// Linear solver for IDA's Newton systems that uses the structure of the Jacobian
//   J = [[cj I, -I], [Kq, Dq]]   (rows: q' - p = 0, beam equations; columns: q = [theta, w], p = [thd, v])
// Eliminating the rates leaves the (N+1) x (N+1) system (Kq + cj Dq) xq = b2 + Dq b1, xp = cj xq - b1:
// an eighth of the LU work of the full (2N+2) system and a quarter of the solve. Eigen's LU
// replaces SUNDIALS' unblocked dense GETRF/GETRS, which dominated the run time (callgrind: 60 %).
// A feedback law's auxiliary states: their position/rate pairs are eliminated alike, the rest
// stays in the factorised system (numerics/pair_elimination.hpp).
struct StructuredSolver {
  int n1 = 0, size = 0;  // n1 = N + 1 positions
  PairElimination pe;
};
SUNLinearSolver_Type ss_gettype(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID ss_getid(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int ss_setup(SUNLinearSolver S, SUNMatrix A) {
  auto* c = static_cast<StructuredSolver*>(S->content);
  c->pe.setup(Eigen::Map<const Eigen::MatrixXd>(SUNDenseMatrix_Data(A), c->size, c->size), c->n1);
  return SUNLS_SUCCESS;
}
int ss_solve(SUNLinearSolver S, SUNMatrix /*A*/, N_Vector x, N_Vector b, realtype /*tol*/) {
  auto* c = static_cast<StructuredSolver*>(S->content);
  c->pe.solve(Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(b), c->size),
              Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(x), c->size));
  return SUNLS_SUCCESS;
}
int ss_free(SUNLinearSolver S) {
  delete static_cast<StructuredSolver*>(S->content);
  S->content = nullptr;
  SUNLinSolFreeEmpty(S);
  return SUNLS_SUCCESS;
}
SUNLinearSolver make_structured_solver(SUNContext ctx, int n_unknown_nodes, int size) {
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return nullptr;
  auto* c = new StructuredSolver;
  c->n1 = n_unknown_nodes + 1;
  c->size = size;
  S->content = c;
  S->ops->gettype = ss_gettype;
  S->ops->getid = ss_getid;
  S->ops->setup = ss_setup;
  S->ops->solve = ss_solve;
  S->ops->free = ss_free;
  return S;
}

int res_trampoline(realtype t, N_Vector y, N_Vector yp, N_Vector r, void* user) {
  return static_cast<Plant*>(user)->residual(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), N_VGetArrayPointer(r));
}
int jac_trampoline(realtype t, realtype cj, N_Vector y, N_Vector yp, N_Vector /*r*/, SUNMatrix J, void* user,
                   N_Vector, N_Vector, N_Vector) {
  return static_cast<Plant*>(user)->jacobian(t, cj, N_VGetArrayPointer(y), N_VGetArrayPointer(yp),
                                              SUNDenseMatrix_Data(J));
}
int sens_res_trampoline(int ns, realtype t, N_Vector y, N_Vector yp, N_Vector /*r*/, N_Vector* yS, N_Vector* ypS, N_Vector* rS,
                        void* user, N_Vector, N_Vector, N_Vector) {
  constexpr int kMax = 16;  // enable_sensitivities allows at most this many parameters
  const double* s[kMax];
  const double* sp[kMax];
  double* r[kMax];
  for (int i = 0; i < ns; ++i) {
    s[i] = N_VGetArrayPointer(yS[i]);
    sp[i] = N_VGetArrayPointer(ypS[i]);
    r[i] = N_VGetArrayPointer(rS[i]);
  }
  return static_cast<Plant*>(user)->sensitivity_residual(t, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), s, sp, r);
}
// IDA's absolute tolerances of a state [positions (nbeam + 1); rates (nbeam + 1); aux...]:
// atol everywhere, atol * velocity_atol_scale on the beam rates (the plant and its sensitivities)
void fill_absolute_tolerances(const IntegratorSettings& s, int nbeam, int size, double* a) {
  for (int i = 0; i < size; ++i) a[i] = s.atol;
  for (int j = 0; j < nbeam; ++j) a[nbeam + 2 + j] = s.atol * s.velocity_atol_scale;
}
// SUNDIALS prints its own errors to stderr by default; keep the last one for our exception instead.
void quiet_error_handler(int /*code*/, const char* /*module*/, const char* function, char* msg, void* data) {
  auto* last = static_cast<std::string*>(data);
  *last = std::string(function ? function : "IDA") + ": " + (msg ? msg : "");
}
void check_flag(int flag, const char* what) {
  if (flag < 0) throw IntegrationError(std::string("SUNDIALS call failed: ") + what + " (flag " + std::to_string(flag) + ")");
}
}  // namespace

Plant::Plant(const Model& model, const Op& op, const IntegratorSettings& settings)
    : beam_(model, op), settings_(settings), ida_(std::make_unique<Ida>()) {
  visit_ranges(settings, CheckRange{});
  if (model.tip_mass() <= 0) throw ParameterError("plant.tip_mass must be > 0 for time simulation");
  ga_mode_ = settings.type == IntegratorType::GeneralizedAlpha;
  auto_mode_ = settings.type == IntegratorType::Auto;
  exp_mode_ = settings.type == IntegratorType::Exponential || auto_mode_;
  if (exp_mode_) {
    visit_exponential_ranges(settings, CheckRange{});
    ex_ = std::make_unique<PlantExponential>();
  }
  if (ga_mode_) visit_generalized_alpha_ranges(settings, CheckRange{});
  n_ = op.dofs();
  modal_ = settings.model == PlantModel::Modal;
  nr_ = n_;
  if (modal_) {
    check_range(plant_modes_range(n_), settings.modes);
    nr_ = settings.modes;
    Eigen::MatrixXd all;
    Eigen::VectorXd om;
    double imag_ratio = 0;
    clamped_modes(beam_, all, om, imag_ratio);
    Phi_ = all.leftCols(nr_);
    omega_ = om.head(nr_);
    const Eigen::MatrixXd PtM = Phi_.transpose() * beam_.node_masses().asDiagonal();
    const Eigen::MatrixXd Mm = PtM * Phi_;
    Pi_ = Mm.ldlt().solve(PtM);  // eta = Mm^-1 Phi^T diag(mu) w: exact on the span of the modes
  }
  set_feedback(nullptr);
  check_flag(SUNContext_Create(nullptr, &ida_->ctx), "SUNContext_Create");
}

Plant::~Plant() = default;

void Plant::set_feedback(ContinuousFeedback* law) {
  if (law && hub_motion_) throw std::invalid_argument("Plant::set_feedback: not with a prescribed hub motion");
  if (law && !sens_plus_.empty()) throw std::invalid_argument("Plant::set_feedback: not with forward sensitivities");
  if (auto_mode_) exp_mode_ = !(law && law->aux_size() > 0) && sens_plus_.empty();  // auto: IDA where exponential does not apply
  if (law && (ga_mode_ || exp_mode_) && law->aux_size() > 0)
    throw std::invalid_argument(std::string("integrator.type: '") + (ga_mode_ ? "generalized_alpha" : "exponential") +
                                "' does not integrate a feedback law's own states (loop.mode continuous, or "
                                "controller.pds.continuous with controller.pds.ki != 0); use integrator.type 'ida' or 'auto'");
  law_ = law;
  if (ex_) ex_->configured = false;  // the law's gradient is folded into A
  const int naux = law ? law->aux_size() : 0;
  if (naux != naux_ || size_ == 0) {
    const Eigen::VectorXd old = y_, oldx = x_;
    naux_ = naux;
    size_ = 2 * n_ + 2 + naux_;
    rsize_ = 2 * nr_ + 2 + naux_;
    y_ = Eigen::VectorXd::Zero(size_);
    yp_ = Eigen::VectorXd::Zero(size_);
    if (old.size() >= 2 * n_ + 2) y_.head(2 * n_ + 2) = old.head(2 * n_ + 2);
    resize_state();
    if (modal_ && oldx.size() >= 2 * nr_ + 2) x_.head(2 * nr_ + 2) = oldx.head(2 * nr_ + 2);
    if (ida_ && ida_->mem) {  // size changed: rebuild IDA objects
      IDAFree(&ida_->mem);
      SUNLinSolFree(ida_->LS);
      SUNMatDestroy(ida_->A);
      N_VDestroy(ida_->y);
      N_VDestroy(ida_->yp);
      ida_->mem = nullptr;
      ida_->LS = nullptr;
      ida_->A = nullptr;
      ida_->y = ida_->yp = nullptr;
      ida_->initialised = false;
    }
  }
  need_reinit_ = true;
}

void Plant::resize_state() {
  rw_.resize(n_);
  grad_tau_.resize(size_);
  grad_F_.resize(size_);
  Jb_.resize(n_ + 1, 2 * n_ + 2);
  dz_.resize(naux_, size_);
  const int q = nr_ + 1;
  if (modal_) {
    x_ = Eigen::VectorXd::Zero(rsize_);
    xp_ = Eigen::VectorXd::Zero(rsize_);
    yn_.resize(size_);
    ypn_.resize(size_);
    rn_.resize(size_);
    Jn_.resize(size_, size_);
    Jr0_.resize(size_, rsize_);
  }
  acc_ = Eigen::VectorXd::Zero(q);
  a1_.resize(q);
  da_.resize(q);
  xpred_.resize(q);
  vpred_.resize(q);
  yal_ = Eigen::VectorXd::Zero(rsize_);
  ypal_ = Eigen::VectorXd::Zero(rsize_);
  rres_.resize(rsize_);
  Jga_.resize(rsize_, rsize_);
  Gga_.resize(q, q);
  ga_jac_valid_ = false;
}

void Plant::expand(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y) const {
  const int n = n_, m = nr_;
  y(0) = x(0);
  y.segment(1, n).noalias() = Phi_ * x.segment(1, m);
  y(n + 1) = x(m + 1);
  y.segment(n + 2, n).noalias() = Phi_ * x.segment(m + 2, m);
  if (naux_ > 0) y.tail(naux_) = x.tail(naux_);
}

void Plant::project(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> x) const {
  const int n = n_, m = nr_;
  x(0) = y(0);
  x.segment(1, m).noalias() = Pi_ * y.segment(1, n);
  x(m + 1) = y(n + 1);
  x.segment(m + 2, m).noalias() = Pi_ * y.segment(n + 2, n);
  if (naux_ > 0) x.tail(naux_) = y.tail(naux_);
}

void Plant::set_prescribed_hub(HubMotion motion) {
  if (motion && law_) throw std::invalid_argument("Plant::set_prescribed_hub: not with a continuous feedback law");
  if (motion && !sens_plus_.empty()) throw std::invalid_argument("Plant::set_prescribed_hub: not with forward sensitivities");
  hub_motion_ = std::move(motion);
  if (ex_) ex_->configured = false;  // the hub row of A changes
  need_reinit_ = true;
}

void Plant::set_state(double t, double theta, double theta_d, const Eigen::VectorXd& w, const Eigen::VectorXd& v) {
  if ((w.size() != 0 && w.size() != n_) || (v.size() != 0 && v.size() != n_))
    throw std::invalid_argument("Plant::set_state: w and v must have one value per unknown node");
  if (hub_motion_) {
    double thdd = 0;
    hub_motion_(t, theta, theta_d, thdd);
  }
  t_ = t;
  y_.setZero();
  y_(0) = theta;
  y_(n_ + 1) = theta_d;
  if (w.size()) y_.segment(1, n_) = w;
  if (v.size()) y_.segment(n_ + 2, n_) = v;
  if (modal_) project(y_, x_);  // the modal model starts from the projection of (w, v)
  need_reinit_ = true;
  sens_.setZero();
  consistent_yp();
}

void Plant::set_full_state(double t, const Eigen::VectorXd& y) {
  if (y.size() != size_) throw std::invalid_argument("Plant::set_full_state: state must have " + std::to_string(size_) + " entries");
  t_ = t;
  y_ = y;
  if (modal_) project(y_, x_);
  need_reinit_ = true;
  sens_.setZero();
  consistent_yp();
}

void Plant::restart_history() {
  need_reinit_ = true;
  consistent_yp();
}

void Plant::set_inputs(const ArmInputs<double>& u) {
  if (u.tau != held_.tau || u.F_b != held_.F_b || u.d1 != held_.d1 || u.d2 != held_.d2) {
    held_ = u;
    need_reinit_ = true;  // the residual jumps: restart the BDF history
  }
}

ArmInputs<double> Plant::inputs_at(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double* dtau, double* dF) const {
  ArmInputs<double> u = held_;
  if (law_) law_->inputs(t, y, u.tau, u.F_b, dtau, dF);
  return u;
}

ArmInputs<double> Plant::current_inputs() const {
  ArmInputs<double> u = inputs_at(t_, y_, nullptr, nullptr);
  if (hub_motion_) u.tau = hub_torque_;
  return u;
}

void Plant::consistent_yp() {
  if (modal_ && exp_mode_ && ex_->configured) {  // the stepper's own accelerations (no Jacobian per sample)
    const int q = nr_ + 1;
    xp_.setZero();
    xp_.head(q) = x_.segment(q, q);
    exp_accelerations(t_, x_, xp_.segment(q, q));
    expand(x_, y_);
    expand(xp_, yp_);
    ArmInputs<double> u0 = inputs_at(t_, y_, nullptr, nullptr);
    hub_torque_ = u0.tau;
    if (hub_motion_) {  // the torque the hub equation takes: its residual with tau = 0
      u0.tau = 0;
      double rth = 0;
      beam_.residual(y_(0), y_(n_ + 1), y_.segment(1, n_), y_.segment(n_ + 2, n_), yp_(n_ + 1), yp_.segment(n_ + 2, n_), u0,
                     rth, rw_);
      hub_torque_ = rth;
    }
    return;
  }
  if (modal_) {
    consistent_yp_modal();
    return;
  }
  const ArmInputs<double> u = inputs_at(t_, y_, nullptr, nullptr);
  yp_.head(1)(0) = y_(n_ + 1);
  yp_.segment(1, n_) = y_.segment(n_ + 2, n_);
  double thdd = 0;
  Eigen::VectorXd vd(n_);
  if (hub_motion_) {
    double th = 0, thd = 0;
    hub_motion_(t_, th, thd, thdd);
    beam_.node_accelerations(y_(0), y_(n_ + 1), y_.segment(1, n_), y_.segment(n_ + 2, n_), u, thdd, vd);
    // the torque the hub equation takes: its residual with tau = 0
    ArmInputs<double> u0 = u;
    u0.tau = 0;
    double rth = 0;
    beam_.residual(y_(0), y_(n_ + 1), y_.segment(1, n_), y_.segment(n_ + 2, n_), thdd, vd, u0, rth, rw_);
    hub_torque_ = rth;
  } else {
    beam_.accelerations(y_(0), y_(n_ + 1), y_.segment(1, n_), y_.segment(n_ + 2, n_), u, thdd, vd);
    hub_torque_ = u.tau;
  }
  yp_(n_ + 1) = thdd;
  yp_.segment(n_ + 2, n_) = vd;
  if (naux_ > 0) {
    Eigen::VectorXd zd(naux_);
    law_->aux_rhs(t_, y_, zd, nullptr);
    yp_.tail(naux_) = zd;
  }
}

// The modal model's accelerations: its residual is affine in them, r(a) = r(0) + M a, with the
// (m+1) x (m+1) mass matrix M = dr/da taken from the analytic Jacobian (rate columns at cj = 1
// minus cj = 0). Also expands the state to the nodal y_, yp_ of the outputs.
void Plant::consistent_yp_modal() {
  const int q = nr_ + 1;
  xp_.setZero();
  xp_.head(q) = x_.segment(q, q);
  expand(x_, y_);
  if (naux_ > 0) {
    Eigen::VectorXd zd(naux_);
    law_->aux_rhs(t_, y_, zd, nullptr);
    xp_.tail(naux_) = zd;
  }
  residual(t_, x_.data(), xp_.data(), rres_.data());
  jacobian(t_, 1.0, x_.data(), xp_.data(), Jga_.data());
  Eigen::MatrixXd M = Jga_.block(q, q, q, q);
  jacobian(t_, 0.0, x_.data(), xp_.data(), Jga_.data());
  M -= Jga_.block(q, q, q, q);
  xp_.segment(q, q) = -M.partialPivLu().solve(rres_.segment(q, q));
  expand(xp_, yp_);
  const ArmInputs<double> u = inputs_at(t_, y_, nullptr, nullptr);
  if (hub_motion_) {  // the torque the hub equation takes: its residual with tau = 0
    ArmInputs<double> u0 = u;
    u0.tau = 0;
    double rth = 0;
    beam_.residual(y_(0), y_(n_ + 1), y_.segment(1, n_), y_.segment(n_ + 2, n_), yp_(n_ + 1), yp_.segment(n_ + 2, n_), u0, rth,
                   rw_);
    hub_torque_ = rth;
  } else {
    hub_torque_ = u.tau;
  }
}

void Plant::reinit() {
  consistent_yp();
  Ida& I = *ida_;
  const Eigen::VectorXd& X = xs();
  const Eigen::VectorXd& XP = xps();
  if (!I.mem) {
    I.y = N_VNew_Serial(rsize_, I.ctx);
    I.yp = N_VNew_Serial(rsize_, I.ctx);
    if (!I.y || !I.yp) throw IntegrationError("N_VNew_Serial failed");
  }
  std::copy(X.data(), X.data() + rsize_, N_VGetArrayPointer(I.y));
  std::copy(XP.data(), XP.data() + rsize_, N_VGetArrayPointer(I.yp));
  if (!I.mem) {
    I.mem = IDACreate(I.ctx);
    if (!I.mem) throw IntegrationError("IDACreate failed");
    check_flag(IDAInit(I.mem, res_trampoline, t_, I.y, I.yp), "IDAInit");
    check_flag(IDASetUserData(I.mem, this), "IDASetUserData");
    check_flag(IDASetErrHandlerFn(I.mem, quiet_error_handler, &I.last_error), "IDASetErrHandlerFn");
    {
      N_Vector av = N_VNew_Serial(rsize_, I.ctx);
      fill_absolute_tolerances(settings_, nr_, rsize_, N_VGetArrayPointer(av));
      const int fl = IDASVtolerances(I.mem, settings_.rtol, av);
      N_VDestroy(av);
      check_flag(fl, "IDASVtolerances");
    }
    if (settings_.error_test_positions_only) {
      // Mark the rates as excluded from the local error test (IDASetId + IDASetSuppressAlg).
      N_Vector id = N_VNew_Serial(rsize_, I.ctx);
      double* a = N_VGetArrayPointer(id);
      for (int i = 0; i < rsize_; ++i) a[i] = 1.0;
      for (int i = nr_ + 1; i < 2 * nr_ + 2; ++i) a[i] = 0.0;
      for (int k = 0; k < naux_; ++k)  // a feedback law's own rate states (a continuous observer's v_hat)
        if (law_->aux_is_rate(k)) a[2 * nr_ + 2 + k] = 0.0;
      int fl = IDASetId(I.mem, id);
      N_VDestroy(id);
      check_flag(fl, "IDASetId");
      check_flag(IDASetSuppressAlg(I.mem, SUNTRUE), "IDASetSuppressAlg");
    }
    I.A = SUNDenseMatrix(rsize_, rsize_, I.ctx);
    I.LS = make_structured_solver(I.ctx, nr_, rsize_);
    if (!I.A || !I.LS) throw IntegrationError("dense linear solver creation failed");
    check_flag(IDASetLinearSolver(I.mem, I.LS, I.A), "IDASetLinearSolver");
    check_flag(IDASetJacFn(I.mem, jac_trampoline), "IDASetJacFn");
    check_flag(IDASetMaxOrd(I.mem, settings_.max_order), "IDASetMaxOrd");
    check_flag(IDASetMaxNumSteps(I.mem, settings_.max_steps), "IDASetMaxNumSteps");
  } else {
    check_flag(IDAReInit(I.mem, t_, I.y, I.yp), "IDAReInit");
    ++stats_.restarts;
  }
  if (I.ns > 0) reinit_sensitivities(!I.initialised && !I.yS);
  I.initialised = true;
  need_reinit_ = false;
}

void Plant::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("Plant::advance: dt must be > 0");
  if (ga_mode_) {
    advance_ga(dt);
    return;
  }
  if (exp_mode_) {
    advance_exp(dt);
    return;
  }
  if (need_reinit_ || !ida_->initialised) reinit();
  Ida& I = *ida_;
  const double tout = t_ + dt;
  // Held (sampled) inputs may change at tout: stop exactly there (re-armed every sample).
  // A continuous feedback law has no jumps: IDA steps freely and interpolates the output
  // (unless it holds sampled values, jumps_at_samples()).
  const bool stop = !law_ || law_->jumps_at_samples();
  if (stop) check_flag(IDASetStopTime(I.mem, tout), "IDASetStopTime");
  double tret = t_;
  long nst0 = 0, nre0 = 0, nje0 = 0;
  IDAGetNumSteps(I.mem, &nst0);
  IDAGetNumResEvals(I.mem, &nre0);
  IDAGetNumJacEvals(I.mem, &nje0);
  int flag = IDA_SUCCESS;
  while (tret < tout) {
    flag = IDASolve(I.mem, tout, &tret, I.y, I.yp, IDA_NORMAL);
    if (flag < 0) break;
    if (flag == IDA_TSTOP_RETURN) break;
  }
  if (flag >= 0 && !stop) tret = tout;  // IDA_NORMAL returned the interpolated y(tout)
  long nst = 0, nre = 0, nje = 0;
  IDAGetNumSteps(I.mem, &nst);
  IDAGetNumResEvals(I.mem, &nre);
  IDAGetNumJacEvals(I.mem, &nje);
  stats_.steps += nst - nst0;
  stats_.residual_evals += nre - nre0;
  stats_.jacobian_evals += nje - nje0;
  std::copy(N_VGetArrayPointer(I.y), N_VGetArrayPointer(I.y) + rsize_, xs().data());
  std::copy(N_VGetArrayPointer(I.yp), N_VGetArrayPointer(I.yp) + rsize_, xps().data());
  if (flag >= 0 && I.ns > 0) {
    double ts = 0;
    flag = IDAGetSens(I.mem, &ts, I.yS);
    for (int i = 0; i < I.ns && flag >= 0; ++i)
      std::copy(N_VGetArrayPointer(I.yS[i]), N_VGetArrayPointer(I.yS[i]) + size_, sens_.col(i).data());
  }
  if (flag < 0) {
    std::ostringstream os;
    char* name = IDAGetReturnFlagName(flag);  // malloc'd by SUNDIALS: the caller frees it (LeakSanitizer)
    os << "IDA failed at t = " << tret << " s: " << (name ? name : "unknown flag") << " (flag " << flag << ")";
    std::free(name);
    if (!I.last_error.empty()) os << ": " << I.last_error;
    need_reinit_ = true;
    throw IntegrationError(os.str());
  }
  t_ = tout;
  if (xs().allFinite()) consistent_yp();  // outputs: the model's accelerations at y(tout), not IDA's interpolant
  if (!xs().allFinite() || !y_.allFinite()) {
    std::ostringstream os;
    os << "plant state became non-finite at t = " << t_ << " s";
    throw IntegrationError(os.str());
  }
}

// Fixed-step generalised-alpha (beam/generalized_alpha.hpp): ceil(dt / step) equal steps, the
// history restarted from the consistent accelerations whenever the residual jumped (held inputs).
void Plant::advance_ga(double dt) {
  const int q = nr_ + 1;
  if (need_reinit_) {
    consistent_yp();
    acc_ = xps().segment(q, q);
    if (stats_.steps > 0) ++stats_.restarts;
    need_reinit_ = false;
  }
  const long k = std::max(1L, static_cast<long>(std::ceil(dt / settings_.step - 1e-9)));
  const double h = dt / static_cast<double>(k);
  if (h != ga_.h) {
    ga_.configure(settings_.rho_inf, h);
    ga_jac_valid_ = false;
  }
  const double t0 = t_;
  for (long i = 0; i < k; ++i) {
    ga_step(h);
    t_ = t0 + static_cast<double>(i + 1) * h;
  }
  t_ = t0 + dt;
  if (xs().allFinite()) consistent_yp();  // outputs: the model's accelerations at the new state
  if (!xs().allFinite() || !y_.allFinite()) {
    std::ostringstream os;
    os << "plant state became non-finite at t = " << t_ << " s";
    need_reinit_ = true;
    throw IntegrationError(os.str());
  }
}

// One step from t_: Newton on the new accelerations a1, the residual taken at the alpha levels
// (x_{n+1-af}, v_{n+1-af}, a_{n+1-am}, t_{n+1-af}), the matrix cx dF/dq + cv dF/dv + ca dF/da
// from the analytic Jacobian (IDA's form with cj = ca / cv in the rate columns). The matrix is
// kept across steps (modified Newton) and rebuilt when the iteration contracts slowly.
void Plant::ga_step(double h) {
  constexpr double kNewtonTol = 1e-8;  // |delta a| <= tol (1 + |a|), max norms
  constexpr int kMaxIterations = 30;
  Eigen::VectorXd& X = xs();
  const int q = nr_ + 1;
  ga_.displacement_predictor(X.head(q), X.segment(q, q), acc_, xpred_);
  ga_.velocity_predictor(X.segment(q, q), acc_, vpred_);
  a1_ = acc_;
  const double cx = ga_.dx_da(), cv = ga_.dv_da(), ca = ga_.da_da();
  const double taf = t_ + (1.0 - ga_.af) * h;
  double prev = std::numeric_limits<double>::infinity();
  bool fresh = false;
  for (int it = 0;; ++it) {
    yal_.head(q) = xpred_ + cx * a1_;
    yal_.segment(q, q) = vpred_ + cv * a1_;
    ypal_.head(q) = yal_.segment(q, q);
    ypal_.segment(q, q) = ga_.am * acc_ + ca * a1_;
    const int bad = residual(taf, yal_.data(), ypal_.data(), rres_.data());
    ++stats_.residual_evals;
    if (bad != 0 || !rres_.allFinite()) {
      std::ostringstream os;
      os << "generalized-alpha step failed at t = " << t_ << " s: non-finite residual (integrator.step " << h << " s)";
      need_reinit_ = true;
      throw IntegrationError(os.str());
    }
    if (!ga_jac_valid_) {
      jacobian(taf, ca / cv, yal_.data(), ypal_.data(), Jga_.data());
      Gga_ = cx * Jga_.block(q, 0, q, q) + cv * Jga_.block(q, q, q, q);
      ga_lu_.compute(Gga_);
      ga_jac_valid_ = true;
      fresh = true;
      ++stats_.jacobian_evals;
    }
    da_ = ga_lu_.solve(rres_.segment(q, q));
    a1_ -= da_;
    const double nrm = da_.cwiseAbs().maxCoeff();
    if (!std::isfinite(nrm) || it >= kMaxIterations) {
      std::ostringstream os;
      os << "generalized-alpha Newton iteration did not converge at t = " << t_ << " s (integrator.step " << h << " s)";
      need_reinit_ = true;
      throw IntegrationError(os.str());
    }
    const double ascale = 1.0 + a1_.cwiseAbs().maxCoeff();
    if (nrm <= kNewtonTol * ascale) break;
    // round-off floor: with a matrix of this step the correction stopped contracting (the stiff
    // collocation rows EI S w cancel to ~1e-9 relative accuracy); accept when it is below
    // 10 kNewtonTol or its effect on the rates, dv_da |delta a|, below 1e-9 (1 + |v|)
    if (fresh && it > 0 && nrm > 0.5 * prev &&
        (nrm <= 10 * kNewtonTol * ascale || cv * nrm <= 1e-9 * (1.0 + vpred_.cwiseAbs().maxCoeff())))
      break;
    if (!fresh && nrm > 0.25 * prev) ga_jac_valid_ = false;  // contracting slowly: new matrix
    prev = nrm;
  }
  ga_.update(X.head(q), X.segment(q, q), acc_, a1_);
  acc_ = a1_;
  ++stats_.steps;
}

int Plant::residual(double t, const double* yraw, const double* ypraw, double* rraw) {
  if (!modal_) return residual_nodal(t, yraw, ypraw, rraw);
  // modal: expand to the nodal state, evaluate the nodal residual, project the beam rows with
  // Phi^T (Galerkin); the kinematic rows are eta' - nu, the hub and auxiliary rows unchanged
  Eigen::Map<const Eigen::VectorXd> x(yraw, rsize_), xp(ypraw, rsize_);
  Eigen::Map<Eigen::VectorXd> r(rraw, rsize_);
  const int n = n_, m = nr_;
  expand(x, yn_);
  expand(xp, ypn_);
  const int flag = residual_nodal(t, yn_.data(), ypn_.data(), rn_.data());
  r.head(m + 1) = xp.head(m + 1) - x.segment(m + 1, m + 1);
  r(m + 1) = rn_(n + 1);
  r.segment(m + 2, m).noalias() = Phi_.transpose() * rn_.segment(n + 2, n);
  if (naux_ > 0) r.tail(naux_) = rn_.tail(naux_);
  return flag;
}

int Plant::jacobian(double t, double cj, const double* yraw, const double* ypraw, double* Jraw) {
  if (!modal_) return jacobian_nodal(t, cj, yraw, ypraw, Jraw);
  Eigen::Map<const Eigen::VectorXd> x(yraw, rsize_), xp(ypraw, rsize_);
  Eigen::Map<Eigen::MatrixXd> J(Jraw, rsize_, rsize_);
  const int n = n_, m = nr_;
  expand(x, yn_);
  expand(xp, ypn_);
  const int flag = jacobian_nodal(t, cj, yn_.data(), ypn_.data(), Jn_.data());
  // columns: J_nodal P with P = diag(1, Phi, 1, Phi, I)
  Jr0_.col(0) = Jn_.col(0);
  Jr0_.middleCols(1, m).noalias() = Jn_.middleCols(1, n) * Phi_;
  Jr0_.col(m + 1) = Jn_.col(n + 1);
  Jr0_.middleCols(m + 2, m).noalias() = Jn_.middleCols(n + 2, n) * Phi_;
  if (naux_ > 0) Jr0_.rightCols(naux_) = Jn_.rightCols(naux_);
  J.setZero();
  for (int i = 0; i <= m; ++i) {
    J(i, i) = cj;
    J(i, m + 1 + i) = -1;
  }
  J.row(m + 1) = Jr0_.row(n + 1);
  J.middleRows(m + 2, m).noalias() = Phi_.transpose() * Jr0_.middleRows(n + 2, n);
  if (naux_ > 0) J.bottomRows(naux_) = Jr0_.bottomRows(naux_);
  return flag;
}

int Plant::residual_nodal(double t, const double* yraw, const double* ypraw, double* rraw) {
  Eigen::Map<const Eigen::VectorXd> y(yraw, size_), yp(ypraw, size_);
  Eigen::Map<Eigen::VectorXd> r(rraw, size_);
  const ArmInputs<double> u = inputs_at(t, y, nullptr, nullptr);
  const int n = n_;
  r(0) = yp(0) - y(n + 1);
  r.segment(1, n) = yp.segment(1, n) - y.segment(n + 2, n);
  double rth = 0;
  beam_.residual(y(0), y(n + 1), y.segment(1, n), y.segment(n + 2, n), yp(n + 1), yp.segment(n + 2, n), u, rth, rw_);
  r(n + 1) = rth;
  if (hub_motion_) {  // prescribed hub: thdd = thdd_p(t) replaces (11)
    double th = 0, thd = 0, thdd = 0;
    hub_motion_(t, th, thd, thdd);
    r(n + 1) = yp(n + 1) - thdd;
  }
  r.segment(n + 2, n) = rw_;
  if (naux_ > 0) {
    Eigen::VectorXd zd(naux_);
    law_->aux_rhs(t, y, zd, nullptr);
    r.tail(naux_) = yp.tail(naux_) - zd;
  }
  return y.allFinite() ? 0 : 1;  // recoverable error on NaN: IDA cuts the step
}

int Plant::jacobian_nodal(double t, double cj, const double* yraw, const double* ypraw, double* Jraw) {
  Eigen::Map<const Eigen::VectorXd> y(yraw, size_), yp(ypraw, size_);
  Eigen::Map<Eigen::MatrixXd> J(Jraw, size_, size_);
  const int n = n_;
  J.setZero();
  J(0, 0) = cj;
  J(0, n + 1) = -1;
  for (int j = 0; j < n; ++j) {
    J(1 + j, 1 + j) = cj;
    J(1 + j, n + 2 + j) = -1;
  }
  beam_.residual_jacobian(y(0), y(n + 1), y.segment(1, n), y.segment(n + 2, n), yp(n + 1), yp.segment(n + 2, n), cj, Jb_);
  // beam rows: residual rows n+1 (theta eq) and n+2.. (node eqs), columns [theta, w, thd, v]
  J.block(n + 1, 0, n + 1, 2 * n + 2) = Jb_;
  if (hub_motion_) {
    J.row(n + 1).setZero();
    J(n + 1, n + 1) = cj;
  }
  if (law_) {
    grad_tau_.setZero();
    grad_F_.setZero();
    double tau = 0, F = 0;
    law_->inputs(t, y, tau, F, grad_tau_.data(), grad_F_.data());
    const double l = beam_.model().length();
    // r_th contains -tau - F l ; tip node residual contains -F
    J.row(n + 1) -= (grad_tau_ + l * grad_F_).transpose();
    J.row(2 * n + 1) -= grad_F_.transpose();
    if (naux_ > 0) {
      Eigen::VectorXd zd(naux_);
      dz_.setZero();
      law_->aux_rhs(t, y, zd, &dz_);
      J.bottomRows(naux_) -= dz_;
      for (int k = 0; k < naux_; ++k) J(2 * n + 2 + k, 2 * n + 2 + k) += cj;
    }
  }
  return 0;
}


void Plant::enable_sensitivities(const std::vector<Model>& plus, const std::vector<Model>& minus, double h) {
  const int ns = static_cast<int>(plus.size());
  if (auto_mode_ && !modal_ && !law_ && !hub_motion_) exp_mode_ = false;  // auto: sensitivities are IDA's
  if (ga_mode_ || exp_mode_ || modal_ || law_ || hub_motion_)
    throw std::invalid_argument(
        "Plant::enable_sensitivities: only with integrator.type ida, plant.model full, no feedback law and a free hub");
  if (ns < 1 || ns > 16 || minus.size() != plus.size() || !(h > 0 && h < 0.5))
    throw std::invalid_argument("Plant::enable_sensitivities: 1..16 parameters, plus and minus of equal size, 0 < h < 0.5");
  if (ida_->mem) throw std::invalid_argument("Plant::enable_sensitivities: call before the first advance()");
  sens_plus_.clear();
  sens_minus_.clear();
  for (int i = 0; i < ns; ++i) {
    sens_plus_.push_back(std::make_unique<BeamDynamics<double>>(plus[static_cast<std::size_t>(i)], beam_.op()));
    sens_minus_.push_back(std::make_unique<BeamDynamics<double>>(minus[static_cast<std::size_t>(i)], beam_.op()));
  }
  sens_h_ = h;
  ida_->ns = ns;
  sens_ = Eigen::MatrixXd::Zero(size_, ns);
  sensp_ = Eigen::MatrixXd::Zero(size_, ns);
  Fp_.resize(size_, ns);
  Jy_.resize(size_, size_);
  Jyp_.resize(size_, size_);
  rwp_.resize(n_);
}

void Plant::sensitivity_jacobians(double t, const double* y, const double* yp) {
  jacobian_nodal(t, 1.0, y, yp, Jyp_.data());  // F_y + F_y'
  jacobian_nodal(t, 0.0, y, yp, Jy_.data());   // F_y
  Jyp_ -= Jy_;
}

void Plant::parameter_residuals(const double* yraw, const double* ypraw) {
  Eigen::Map<const Eigen::VectorXd> y(yraw, size_), yp(ypraw, size_);
  const int n = n_;
  Fp_.setZero();  // the kinematic rows do not depend on p
  for (int i = 0; i < static_cast<int>(sens_plus_.size()); ++i) {
    double rp = 0, rm = 0;
    sens_plus_[static_cast<std::size_t>(i)]->residual(y(0), y(n + 1), y.segment(1, n), y.segment(n + 2, n), yp(n + 1),
                                                      yp.segment(n + 2, n), held_, rp, rwp_);
    Fp_.block(n + 1, i, n + 1, 1) << rp, rwp_;
    sens_minus_[static_cast<std::size_t>(i)]->residual(y(0), y(n + 1), y.segment(1, n), y.segment(n + 2, n), yp(n + 1),
                                                       yp.segment(n + 2, n), held_, rm, rwp_);
    Fp_(n + 1, i) -= rm;
    Fp_.block(n + 2, i, n, 1) -= rwp_;
  }
  Fp_ /= 2 * sens_h_;
}

int Plant::sensitivity_residual(double t, const double* y, const double* yp, const double* const* s, const double* const* sp,
                                double* const* rs) {
  sensitivity_jacobians(t, y, yp);
  parameter_residuals(y, yp);
  for (int i = 0; i < static_cast<int>(sens_plus_.size()); ++i) {
    Eigen::Map<Eigen::VectorXd> r(rs[i], size_);
    r.noalias() = Jy_ * Eigen::Map<const Eigen::VectorXd>(s[i], size_);
    r.noalias() += Jyp_ * Eigen::Map<const Eigen::VectorXd>(sp[i], size_);
    r += Fp_.col(i);
    if (!r.allFinite()) return 1;  // recoverable: IDAS cuts the step
  }
  return 0;
}

// s at time() (continuous across input jumps), s' consistent with the new residual:
// kinematic rows s'_q = s_v; beam rows F_y s + F_y' s' + F_p = 0 solved for the accelerations' part
void Plant::reinit_sensitivities(bool first) {
  Ida& I = *ida_;
  const int q = n_ + 1;
  sensitivity_jacobians(t_, y_.data(), yp_.data());
  parameter_residuals(y_.data(), yp_.data());
  sensp_.topRows(q) = sens_.bottomRows(q);
  const Eigen::MatrixXd rhs = -(Jy_.bottomRows(q) * sens_ + Jyp_.bottomLeftCorner(q, q) * sensp_.topRows(q) + Fp_.bottomRows(q));
  sensp_.bottomRows(q) = Jyp_.bottomRightCorner(q, q).partialPivLu().solve(rhs);
  if (first) {
    I.yS = N_VCloneVectorArray(I.ns, I.y);
    I.ypS = N_VCloneVectorArray(I.ns, I.y);
    if (!I.yS || !I.ypS) throw IntegrationError("N_VCloneVectorArray failed");
  }
  for (int i = 0; i < I.ns; ++i) {
    std::copy(sens_.col(i).data(), sens_.col(i).data() + size_, N_VGetArrayPointer(I.yS[i]));
    std::copy(sensp_.col(i).data(), sensp_.col(i).data() + size_, N_VGetArrayPointer(I.ypS[i]));
  }
  if (!first) {
    check_flag(IDASensReInit(I.mem, IDA_STAGGERED, I.yS, I.ypS), "IDASensReInit");
    return;
  }
  check_flag(IDASensInit(I.mem, I.ns, IDA_STAGGERED, sens_res_trampoline, I.yS, I.ypS), "IDASensInit");
  N_Vector* atol = N_VCloneVectorArray(I.ns, I.y);  // the state's absolute tolerances for every sensitivity
  for (int i = 0; i < I.ns; ++i) fill_absolute_tolerances(settings_, n_, size_, N_VGetArrayPointer(atol[i]));
  const int fl = IDASensSVtolerances(I.mem, settings_.rtol, atol);
  N_VDestroyVectorArray(atol, I.ns);
  check_flag(fl, "IDASensSVtolerances");
  // not in the local error test: the same steps as without sensitivities (residuals consistent with
  // the plain replays of the fit's trial steps), and the positions-only test keeps its long steps
  // (with the sensitivities in it: 8.5x the steps on configs/identify/fit.yaml)
  check_flag(IDASetSensErrCon(I.mem, SUNFALSE), "IDASetSensErrCon");
}

}  // namespace flexarm
