// Exponential stepping of the plant (integrator.type: exponential; docs/fast-plant.md,
// "Exponential stepping"). The plant's own equations, written as x' = A x + N(t, x):
//   - A: the arm linearised at rest (theta = 0, w = 0, no motion): the central differences of f
//     below, so it carries whatever the config switches on (damping, the modal projection, a
//     prescribed hub, a continuous law's gradient);
//   - N = f - A x: the exact remainder, f the accelerations of the same residual (centrifugal and
//     Coriolis terms, the w^2 hub inertia, gravity, the extensions, the held inputs). Its position
//     rows are zero (q' = p is linear), so N lives on the rate rows only.
// The linear part is propagated exactly over any step (e^{hA} and the phi-functions, computed
// once per sample length); the remainder by Cox and Matthews' ETD-RK4 (J. Comput. Phys. 176,
// 2002), which is exact for x' = A x + const (held inputs, gravity at a fixed angle) and of
// classical order 4 in N. Error estimate: the embedded order-3 solution that takes the first-same-
// as-last stage N(x_{n+1}) in place of N(c) (the RK4(3) pair of the same stages), e = F3 (N1 - Nc),
// measured on the positions in the max norm (weights rtol |x| + atol; stricter than IDA's RMS: the
// error of a step sits in the hub angle and the tip, a few of the N + 1 positions). Sub-steps
// are dt / 2^j; a sample whose largest sub-step error exceeds 1 is redone on the next finer level,
// and the level is coarsened again after samples with errors below 1/32 (the order-4 estimate
// grows 16x when the step doubles).
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "flexarm/plant/plant.hpp"
#include "plant_exponential.hpp"

namespace flexarm {

namespace {
constexpr int kCoarsenAfter = 4;        // calm samples before trying a coarser level
constexpr double kCoarsenBelow = 1.0 / 32;
constexpr int kFirstExponential = 3;    // the first ladder comes from one exponential at dt / 8
}  // namespace

int Plant::exponential_level() const noexcept { return exp_mode_ && ex_ ? ex_->level : -1; }

// A at rest: position rows [0 I] (q' = p), rate rows by central differences of f. The rest mass
// matrix (the rate block of dF/dx', from the residual's Jacobian) serves the modal accelerations.
void Plant::exp_configure() {
  PlantExponential& X = *ex_;
  const int s = rsize_, q = nr_ + 1;
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(s), xp0 = Eigen::VectorXd::Zero(s);
  Eigen::MatrixXd J0(s, s), J1(s, s);
  jacobian(t_, 0.0, x0.data(), xp0.data(), J0.data());
  jacobian(t_, 1.0, x0.data(), xp0.data(), J1.data());
  X.Minv0 = (J1 - J0).block(q, q, q, q).inverse();
  X.A = Eigen::MatrixXd::Zero(s, s);
  X.A.block(0, q, q, q).setIdentity();
  X.u0 = X.Minv0.col(0);
  for (Eigen::VectorXd* v : {&X.x0, &X.x, &X.a, &X.b, &X.c, &X.x1, &X.tmp, &X.xp}) v->setZero(s);
  for (Eigen::VectorXd* v : {&X.Nx, &X.Na, &X.Nb, &X.Nc, &X.N1, &X.acc, &X.z, &X.e, &X.err}) v->setZero(q);
  X.stack.setZero(3 * q);
  {
    // The rate rows of A: central differences of the stepper's own accelerations f at rest, exact
    // on the quadratic terms (centrifugal, Coriolis, w^2 inertia) and even ones (gravity cos).
    // A x then matches f's own arithmetic to its rounding: the analytic Jacobian's A (another
    // sequence of operations, a different LU) differs from it by rounding amplified by the stiff
    // collocation modes, which left the remainder stiff: 1.3e-8 relative per 1-ms step on the
    // damped linear arm, against 5e-10 here (docs/fast-plant.md).
    Eigen::VectorXd xd = Eigen::VectorXd::Zero(s), fp(q), fm(q);
    for (int i = 0; i < s; ++i) {
      const double d = 1e-6;
      xd(i) = d;
      exp_accelerations(t_, xd, fp);
      xd(i) = -d;
      exp_accelerations(t_, xd, fm);
      xd(i) = 0;
      X.A.block(q, i, q, 1) = (fp - fm) / (2 * d);
    }
  }
  if (!X.A.allFinite()) throw IntegrationError("exponential stepping: the arm linearised at rest is not finite");
  X.Ap = X.A.middleRows(q, q);
  X.dt = 0;
  X.sets.clear();
  X.levels.clear();
  X.finest = -1;
  X.level = 0;
  X.calm = 0;
  X.configured = true;
}

// Level j needs the phi-functions at h_j and h_{j+1}. One exponential at the finest level asked
// for, the coarser sets by doubling (phi_functions.hpp).
void Plant::exp_ensure_level(int j) {
  PlantExponential& X = *ex_;
  const int s = rsize_, q = nr_ + 1;
  if (static_cast<int>(X.levels.size()) > j && X.levels[static_cast<std::size_t>(j)].built) return;
  const int need = j + 1;
  if (static_cast<int>(X.sets.size()) <= need) X.sets.resize(static_cast<std::size_t>(need) + 1);
  if (X.finest < need) {
    const int top = std::max(need, X.finest < 0 ? X.coarsest + kFirstExponential : need);
    if (static_cast<int>(X.sets.size()) <= top) X.sets.resize(static_cast<std::size_t>(top) + 1);
    const double h = X.dt / std::ldexp(1.0, top);
    X.sets[static_cast<std::size_t>(top)] = phi_functions(h * X.A, q, q);
    for (int i = top - 1; i > X.finest; --i)
      X.sets[static_cast<std::size_t>(i)] = doubled(X.sets[static_cast<std::size_t>(i) + 1]);
    // levels coarser than the old finest keep their sets (they came from an earlier exponential)
    X.finest = top;
  }
  if (static_cast<int>(X.levels.size()) <= j) X.levels.resize(static_cast<std::size_t>(j) + 1);
  const PhiSet& full = X.sets[static_cast<std::size_t>(j)];
  const PhiSet& half = X.sets[static_cast<std::size_t>(j) + 1];
  const double h = X.dt / std::ldexp(1.0, j);
  PlantExponential::Level& L = X.levels[static_cast<std::size_t>(j)];
  L.E = full.E;
  L.E2 = half.E;
  L.Q = 0.5 * h * half.P1;
  L.F.resize(s, 3 * q);
  L.F.leftCols(q) = h * (full.P1 - 3.0 * full.P2 + 4.0 * full.P3);
  L.F.middleCols(q, q) = 2.0 * h * (full.P2 - 2.0 * full.P3);
  L.F.rightCols(q) = h * (4.0 * full.P3 - full.P2);
  L.F3top = L.F.rightCols(q).topRows(q);
  L.built = true;
}

// The rate rows of f(t, x): the accelerations of the plant's own residual.
void Plant::exp_accelerations(double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> acc) {
  const int n = n_, q = nr_ + 1;
  if (!modal_) {
    const ArmInputs<double> u = inputs_at(t, x, nullptr, nullptr);
    double thdd = 0;
    if (hub_motion_) {
      double th = 0, thd = 0;
      hub_motion_(t, th, thd, thdd);
      beam_.node_accelerations(x(0), x(n + 1), x.segment(1, n), x.segment(n + 2, n), u, thdd, acc.tail(n));
    } else {
      beam_.accelerations(x(0), x(n + 1), x.segment(1, n), x.segment(n + 2, n), u, thdd, acc.tail(n));
    }
    acc(0) = thdd;
    return;
  }
  // modal: the residual is affine in the accelerations, r = r0 + M(x) a, and M(x) differs from
  // the rest mass matrix only in the hub entry (the w^2 and foreshortening inertia): Sherman-Morrison
  PlantExponential& X = *ex_;
  X.xp.head(q) = x.segment(q, q);
  X.xp.tail(rsize_ - q).setZero();
  residual(t, x.data(), X.xp.data(), rres_.data());  // also expands x into yn_
  const double delta =
      hub_motion_ ? 0.0
                  : beam_.node_masses().dot(yn_.segment(1, n).cwiseAbs2()) - 2.0 * beam_.foreshortening(yn_.segment(1, n));
  X.z.noalias() = X.Minv0 * rres_.segment(q, q);
  acc = -(X.z - X.u0 * (delta * X.z(0) / (1.0 + delta * X.u0(0))));
}

// N(t, x) on the rate rows: f - A x
void Plant::exp_remainder(double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> N) {
  PlantExponential& X = *ex_;
  exp_accelerations(t, x, X.acc);
  N = X.acc;
  N.noalias() -= X.Ap * x;
  ++stats_.residual_evals;
}

// k ETD-RK4 sub-steps of h from X.x (in place); returns the largest error estimate.
double Plant::exp_sample(double h, int k) {
  PlantExponential& X = *ex_;
  const int q = nr_ + 1;
  const PlantExponential::Level& L = X.levels[static_cast<std::size_t>(X.level)];
  double t = t_, worst = 0;
  exp_remainder(t, X.x, X.Nx);
  for (int i = 0; i < k; ++i) {
    X.tmp.noalias() = L.E2 * X.x;
    X.a = X.tmp;
    X.a.noalias() += L.Q * X.Nx;
    exp_remainder(t + 0.5 * h, X.a, X.Na);
    X.b = X.tmp;
    X.b.noalias() += L.Q * X.Na;
    exp_remainder(t + 0.5 * h, X.b, X.Nb);
    X.c.noalias() = L.E2 * X.a;
    X.e = 2.0 * X.Nb - X.Nx;
    X.c.noalias() += L.Q * X.e;
    exp_remainder(t + h, X.c, X.Nc);
    X.x1.noalias() = L.E * X.x;
    X.stack.head(q) = X.Nx;  // one product with [F1 F2 F3]
    X.stack.segment(q, q) = X.Na + X.Nb;
    X.stack.tail(q) = X.Nc;
    X.x1.noalias() += L.F * X.stack;
    t += h;
    exp_remainder(t, X.x1, X.N1);
    // embedded order 3: N(x_{n+1}) in place of N(c); the error on the positions
    X.e = X.N1 - X.Nc;
    X.err.noalias() = L.F3top * X.e;
    double en = 0;
    for (int r = 0; r < q; ++r)
      en = std::max(en, std::fabs(X.err(r)) / (settings_.rtol * std::fabs(X.x1(r)) + settings_.atol));
    worst = std::max(worst, std::isfinite(en) ? en : std::numeric_limits<double>::infinity());
    X.x.swap(X.x1);
    X.Nx.swap(X.N1);
    ++stats_.steps;
  }
  return worst;
}

// a new sample length: a new ladder, from its coarsest allowed level
void Plant::exp_set_sample_length(double dt) {
  PlantExponential& X = *ex_;
  X.dt = dt;
  X.sets.clear();
  X.levels.clear();
  X.finest = -1;
  X.coarsest = 0;
  while (dt / std::ldexp(1.0, X.coarsest) > settings_.exp_max_substep * (1 + 1e-9) && X.coarsest < settings_.exp_max_level)
    ++X.coarsest;
  X.level = X.coarsest;
}

void Plant::prepare(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("Plant::prepare: dt must be > 0");
  if (!exp_mode_) return;
  PlantExponential& X = *ex_;
  if (!X.configured) exp_configure();
  if (dt != X.dt) exp_set_sample_length(dt);
  exp_ensure_level(X.level);
}

void Plant::advance_exp(double dt) {
  PlantExponential& X = *ex_;
  if (!X.configured) exp_configure();
  if (dt != X.dt) exp_set_sample_length(dt);
  if ((1L << X.level) > settings_.max_steps) {  // integrator.max_steps: sub-steps per sample, as IDA's steps
    std::ostringstream os;
    os << "exponential stepping failed at t = " << t_ << " s: " << (1L << X.level) << " sub-steps of at most "
       << settings_.exp_max_substep << " s per sample exceed integrator.max_steps " << settings_.max_steps;
    throw IntegrationError(os.str());
  }
  X.x0 = xs();
  double worst = 0;
  for (;;) {
    exp_ensure_level(X.level);
    const int k = 1 << X.level;
    const double h = dt / static_cast<double>(k);
    X.x = X.x0;
    worst = exp_sample(h, k);
    if (worst <= 1.0 && X.x.allFinite()) break;
    ++stats_.restarts;  // rejected: the sample again on a finer level
    if (X.level >= settings_.exp_max_level || (2L << X.level) > settings_.max_steps) {
      std::ostringstream os;
      os << "exponential stepping failed at t = " << t_ << " s: error estimate " << worst << " at the finest sub-step "
         << h << " s (integrator.exp_max_level " << settings_.exp_max_level << ", integrator.max_steps "
         << settings_.max_steps << ")";
      throw IntegrationError(os.str());
    }
    ++X.level;
    X.calm = 0;
  }
  if (worst < kCoarsenBelow && X.level > X.coarsest) {
    if (++X.calm >= kCoarsenAfter) {
      --X.level;
      X.calm = 0;
    }
  } else {
    X.calm = 0;
  }
  xs() = X.x;
  t_ += dt;
  consistent_yp();
  if (!xs().allFinite() || !y_.allFinite()) {
    std::ostringstream os;
    os << "plant state became non-finite at t = " << t_ << " s";
    throw IntegrationError(os.str());
  }
}

}  // namespace flexarm
