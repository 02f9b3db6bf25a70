#pragma once
/// @file pair_elimination.hpp
/// The Newton-matrix solver of the plant's IDA (src/plant/plant.cpp): J x = b for the iteration matrix
/// J = dF/dy + cj dF/dy' of a second-order system written in first order. Unknowns come in
/// position/rate pairs (q_i, p_i) whose kinematic row is exactly cj e_q - e_p (q' - p = 0); the
/// rates are eliminated, p = cj q - b_q, and only the positions and the unpaired unknowns are
/// factorised. The first n1 pairs are (i, n1 + i) (the plant: [theta, w, thd, v]); further pairs
/// are found among the unknowns after 2 n1 (a feedback law's auxiliary states: a continuous
/// observer's w_hat' = v_hat) by their exactly kinematic rows; the remaining auxiliary unknowns
/// stay in the factorised system. The same solution as a full LU of J up to rounding, with an
/// (n1 + n_pairs + n_other)-system instead of the full one (docs/performance.md, "Continuous MPOC
/// loop: what sets IDA's step"). setup() allocates (not real-time safe); solve() allocates
/// nothing once setup() has run for this size (simulation side, not real-time).
#include <Eigen/Core>
#include <Eigen/LU>
#include <vector>

#include "flexarm/numerics/dense_factorizations.hpp"

namespace flexarm {

class PairElimination {
 public:
  /// Factorise J (square). Rows 0..n1-1 must be the plant's kinematic rows, cj = J(0, 0) > 0.
  void setup(const Eigen::Ref<const Eigen::MatrixXd>& J, int n1);
  /// x = J^-1 b for the J of the last setup() (x and b of J's size; they may not alias).
  void solve(const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Ref<Eigen::VectorXd> x);
  /// number of eliminated rates (pairs) and the size of the factorised system, after setup()
  int pairs() const noexcept { return static_cast<int>(P_.size()); }
  int reduced_size() const noexcept { return static_cast<int>(G_.rows()); }

 private:
  void find_pairs(const Eigen::Ref<const Eigen::MatrixXd>& J, int n1);
  double cj_ = 0;
  bool plant_only_ = true;  // size 2 n1: the fixed blocks (Kq + cj Dq) xq = b2 + Dq b1
  int n1_ = 0;
  Eigen::MatrixXd G_, Hr_;  // factorised system; J(rows [R; O], cols R)
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
  Eigen::VectorXd rhs_, bp_, z_;
  std::vector<int> P_, R_, O_, RO_;  // paired positions, their rates, other unknowns; rows [R; O]
};

}  // namespace flexarm
