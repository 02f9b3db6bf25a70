#include "flexarm/numerics/pair_elimination.hpp"

namespace flexarm {

namespace {
// Row k is exactly kinematic (cj at k, -1 at one other column j >= first, zeros elsewhere): j, else -1.
int kinematic_partner(const Eigen::Ref<const Eigen::MatrixXd>& J, int k, int first, double cj) {
  if (J(k, k) != cj) return -1;
  int j = -1;
  for (int c = 0; c < J.cols(); ++c) {
    if (c == k || J(k, c) == 0.0) continue;
    if (J(k, c) != -1.0 || c < first || j >= 0) return -1;
    j = c;
  }
  return j;
}
}  // namespace

void PairElimination::find_pairs(const Eigen::Ref<const Eigen::MatrixXd>& J, int n1) {
  const int size = static_cast<int>(J.rows());
  P_.clear();
  R_.clear();
  O_.clear();
  for (int i = 0; i < n1; ++i) {
    P_.push_back(i);
    R_.push_back(n1 + i);
  }
  std::vector<char> paired(size, 0);
  for (int k = 2 * n1; k < size; ++k) {
    const int j = kinematic_partner(J, k, 2 * n1, cj_);
    // the rate's own row must be a dynamic one (not a chain q' = p, p' = r of kinematic rows)
    if (j < 0 || paired[k] || paired[j] || kinematic_partner(J, j, 2 * n1, cj_) >= 0) continue;
    paired[k] = paired[j] = 1;
    P_.push_back(k);
    R_.push_back(j);
  }
  for (int k = 2 * n1; k < size; ++k)
    if (!paired[k]) O_.push_back(k);
  RO_ = R_;
  RO_.insert(RO_.end(), O_.begin(), O_.end());
}

void PairElimination::setup(const Eigen::Ref<const Eigen::MatrixXd>& J, int n1) {
  n1_ = n1;
  cj_ = J(0, 0);
  plant_only_ = J.rows() == 2 * n1;
  if (plant_only_) {
    Hr_ = J.block(n1, n1, n1, n1);
    G_ = J.block(n1, 0, n1, n1) + cj_ * Hr_;
  } else {
    // rows [R; O], unknowns [P; O]: (J_RP + cj J_RR) x_P + J_RO x_O = b_R + J_RR b_P, the O rows alike
    find_pairs(J, n1);
    const int np = static_cast<int>(P_.size()), no = static_cast<int>(O_.size());
    Hr_ = J(RO_, R_);
    G_.resize(np + no, np + no);
    G_.leftCols(np) = J(RO_, P_) + cj_ * Hr_;
    G_.rightCols(no) = J(RO_, O_);
  }
  lu_.compute(G_);
}

void PairElimination::solve(const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Ref<Eigen::VectorXd> x) {
  if (plant_only_) {
    const int n1 = n1_;
    rhs_.noalias() = b.segment(n1, n1) + Hr_ * b.head(n1);
    x.head(n1) = lu_.solve(rhs_);
    x.segment(n1, n1) = cj_ * x.head(n1) - b.head(n1);
    return;
  }
  const int np = static_cast<int>(P_.size());
  bp_ = b(P_);
  rhs_ = b(RO_);
  rhs_.noalias() += Hr_ * bp_;
  z_ = lu_.solve(rhs_);
  x(P_) = z_.head(np);
  x(O_) = z_.tail(z_.size() - np);
  x(R_) = cj_ * z_.head(np) - bp_;
}

}  // namespace flexarm
