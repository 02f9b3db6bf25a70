#include "flexarm/plant/plant.hpp"

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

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
  ~Ida() {
    if (mem) IDAFree(&mem);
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
// an eighth of the LU work of the full (2N+2) system and a quarter of the solve. With auxiliary
// states (a feedback law's integrator) the full matrix is factorised. Eigen's LU replaces
// SUNDIALS' unblocked dense GETRF/GETRS, which dominated the run time (callgrind: 60 %).
struct StructuredSolver {
  int n1 = 0, size = 0;  // n1 = N + 1 positions
  bool schur = true;
  Eigen::MatrixXd G, Dq, Jfull;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  Eigen::VectorXd rhs;
};
SUNLinearSolver_Type ss_gettype(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID ss_getid(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int ss_setup(SUNLinearSolver S, SUNMatrix A) {
  auto* c = static_cast<StructuredSolver*>(S->content);
  Eigen::Map<const Eigen::MatrixXd> J(SUNDenseMatrix_Data(A), c->size, c->size);
  if (c->schur) {
    const int n1 = c->n1;
    const double cj = J(0, 0);
    c->Dq = J.block(n1, n1, n1, n1);
    c->G = J.block(n1, 0, n1, n1) + cj * c->Dq;
    c->lu.compute(c->G);
  } else {
    c->Jfull = J;
    c->lu.compute(c->Jfull);
  }
  return SUNLS_SUCCESS;
}
int ss_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, realtype /*tol*/) {
  auto* c = static_cast<StructuredSolver*>(S->content);
  Eigen::Map<const Eigen::VectorXd> bb(N_VGetArrayPointer(b), c->size);
  Eigen::Map<Eigen::VectorXd> xx(N_VGetArrayPointer(x), c->size);
  if (c->schur) {
    const int n1 = c->n1;
    const double cj = SUNDenseMatrix_Data(A)[0];  // J(0, 0)
    c->rhs.noalias() = bb.segment(n1, n1) + c->Dq * bb.head(n1);
    xx.head(n1) = c->lu.solve(c->rhs);
    xx.segment(n1, n1) = cj * xx.head(n1) - bb.head(n1);
  } else {
    xx = c->lu.solve(bb);
  }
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
  c->schur = (size == 2 * c->n1);
  c->rhs.resize(c->n1);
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
  if (!(settings.rtol > 0) || !(settings.atol > 0)) throw std::invalid_argument("integrator.rtol and integrator.atol must be > 0");
  if (settings.max_order < 1 || settings.max_order > 5) throw std::invalid_argument("integrator.max_order must be in [1, 5]");
  if (model.tip_mass() <= 0) throw ParameterError("plant.tip_mass must be > 0 for time simulation");
  n_ = op.dofs();
  set_feedback(nullptr);
  check_flag(SUNContext_Create(nullptr, &ida_->ctx), "SUNContext_Create");
}

Plant::~Plant() = default;

void Plant::set_feedback(ContinuousFeedback* law) {
  if (law && hub_motion_) throw std::invalid_argument("Plant::set_feedback: not with a prescribed hub motion");
  law_ = law;
  const int naux = law ? law->aux_size() : 0;
  if (naux != naux_ || size_ == 0) {
    const Eigen::VectorXd old = y_;
    naux_ = naux;
    size_ = 2 * n_ + 2 + naux_;
    y_ = Eigen::VectorXd::Zero(size_);
    yp_ = Eigen::VectorXd::Zero(size_);
    if (old.size() >= 2 * n_ + 2) y_.head(2 * n_ + 2) = old.head(2 * n_ + 2);
    rw_.resize(n_);
    grad_tau_.resize(size_);
    grad_F_.resize(size_);
    Jb_.resize(n_ + 1, 2 * n_ + 2);
    dz_.resize(naux_, size_);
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

void Plant::set_prescribed_hub(HubMotion motion) {
  if (motion && law_) throw std::invalid_argument("Plant::set_prescribed_hub: not with a continuous feedback law");
  hub_motion_ = std::move(motion);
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
  need_reinit_ = true;
  consistent_yp();
}

void Plant::set_full_state(double t, const Eigen::VectorXd& y) {
  if (y.size() != size_) throw std::invalid_argument("Plant::set_full_state: state must have " + std::to_string(size_) + " entries");
  t_ = t;
  y_ = y;
  need_reinit_ = true;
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

void Plant::reinit() {
  consistent_yp();
  Ida& I = *ida_;
  if (!I.mem) {
    I.y = N_VNew_Serial(size_, I.ctx);
    I.yp = N_VNew_Serial(size_, I.ctx);
    if (!I.y || !I.yp) throw IntegrationError("N_VNew_Serial failed");
  }
  std::copy(y_.data(), y_.data() + size_, N_VGetArrayPointer(I.y));
  std::copy(yp_.data(), yp_.data() + size_, N_VGetArrayPointer(I.yp));
  if (!I.mem) {
    I.mem = IDACreate(I.ctx);
    if (!I.mem) throw IntegrationError("IDACreate failed");
    check_flag(IDAInit(I.mem, res_trampoline, t_, I.y, I.yp), "IDAInit");
    check_flag(IDASetUserData(I.mem, this), "IDASetUserData");
    check_flag(IDASetErrHandlerFn(I.mem, quiet_error_handler, &I.last_error), "IDASetErrHandlerFn");
    {
      N_Vector av = N_VNew_Serial(size_, I.ctx);
      double* a = N_VGetArrayPointer(av);
      for (int i = 0; i < size_; ++i) a[i] = settings_.atol;
      for (int j = 0; j < n_; ++j) a[n_ + 2 + j] = settings_.atol * settings_.velocity_atol_scale;
      const int fl = IDASVtolerances(I.mem, settings_.rtol, av);
      N_VDestroy(av);
      check_flag(fl, "IDASVtolerances");
    }
    if (settings_.error_test_positions_only) {
      // Mark the rates as excluded from the local error test (IDASetId + IDASetSuppressAlg).
      N_Vector id = N_VNew_Serial(size_, I.ctx);
      double* a = N_VGetArrayPointer(id);
      for (int i = 0; i < size_; ++i) a[i] = 1.0;
      for (int i = n_ + 1; i < 2 * n_ + 2; ++i) a[i] = 0.0;
      for (int k = 0; k < naux_; ++k)  // a feedback law's own rate states (a continuous observer's v_hat)
        if (law_->aux_is_rate(k)) a[2 * n_ + 2 + k] = 0.0;
      int fl = IDASetId(I.mem, id);
      N_VDestroy(id);
      check_flag(fl, "IDASetId");
      check_flag(IDASetSuppressAlg(I.mem, SUNTRUE), "IDASetSuppressAlg");
    }
    I.A = SUNDenseMatrix(size_, size_, I.ctx);
    I.LS = make_structured_solver(I.ctx, n_, size_);
    if (!I.A || !I.LS) throw IntegrationError("dense linear solver creation failed");
    check_flag(IDASetLinearSolver(I.mem, I.LS, I.A), "IDASetLinearSolver");
    check_flag(IDASetJacFn(I.mem, jac_trampoline), "IDASetJacFn");
    check_flag(IDASetMaxOrd(I.mem, settings_.max_order), "IDASetMaxOrd");
    check_flag(IDASetMaxNumSteps(I.mem, settings_.max_steps), "IDASetMaxNumSteps");
  } else {
    check_flag(IDAReInit(I.mem, t_, I.y, I.yp), "IDAReInit");
    ++stats_.restarts;
  }
  I.initialised = true;
  need_reinit_ = false;
}

void Plant::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("Plant::advance: dt must be > 0");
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
  std::copy(N_VGetArrayPointer(I.y), N_VGetArrayPointer(I.y) + size_, y_.data());
  std::copy(N_VGetArrayPointer(I.yp), N_VGetArrayPointer(I.yp) + size_, yp_.data());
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
  if (y_.allFinite()) consistent_yp();  // outputs: the model's accelerations at y(tout), not IDA's interpolant
  if (!y_.allFinite()) {
    std::ostringstream os;
    os << "plant state became non-finite at t = " << t_ << " s";
    throw IntegrationError(os.str());
  }
}

int Plant::residual(double t, const double* yraw, const double* ypraw, double* rraw) {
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

int Plant::jacobian(double t, double cj, const double* yraw, const double* ypraw, double* Jraw) {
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

}  // namespace flexarm
