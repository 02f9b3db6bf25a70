#pragma once
/// @file no_observer.hpp
/// observer.type: none. The "estimate" is the exact beam state handed to observe_state() each
/// sample (exact-state feedback, a simulation study or a rig with a full-field sensor). Same
/// shape as PdeObserver / ModalObserver (docs/architecture.md, "Blocks").
///  - inputs : the beam state (w, v) on the unknown nodes, the measurement (unused);
///  - state  : a copy of the last state given;
///  - outputs: w_hat = w, v_hat = v, u_ob = 0.
/// configure() allocates; everything else is noexcept and allocation-free.
#include <Eigen/Core>

#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

template <typename Scalar = double, int N = Eigen::Dynamic>
class NoObserver {
 public:
  using DofVector = Eigen::Matrix<Scalar, N, 1>;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  /// Not RT (allocates for dynamic N).
  explicit NoObserver(int dofs = N == Eigen::Dynamic ? 0 : N) : w_(DofVector::Zero(dofs)), v_(DofVector::Zero(dofs)) {}
  /// RT-safe: the state the next controller step sees. Vectors of another size are ignored.
  template <typename V1, typename V2>
  void observe_state(const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
    if (w.size() != w_.size() || v.size() != v_.size()) return;
    w_ = w;
    v_ = v;
  }
  /// RT-safe.
  template <typename V1, typename V2>
  void reset(const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
    observe_state(w, v);
  }
  /// Nothing to integrate. RT-safe.
  ObserverStatus step(const Measurement&, Scalar, Scalar) noexcept { return ObserverStatus::Ok; }
  Scalar injection(const Measurement&) const noexcept { return Scalar(0); }
  const DofVector& w_hat() const noexcept { return w_; }
  const DofVector& v_hat() const noexcept { return v_; }
  Scalar u_ob() const noexcept { return Scalar(0); }

 private:
  DofVector w_, v_;
};

}  // namespace flexarm
