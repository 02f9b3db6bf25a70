#pragma once
/// @file shapes.hpp
/// Admissible deflection shapes on a grid (they satisfy w(0) = w'(0) = 0 and w''(l) = 0).
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {

/// The static tip-load (cantilever) shape scaled to the tip value w_tip:
/// w(xi) = w_tip (3 l xi^2 - xi^3) / (2 l^3). Used as the faulty initial estimate of Section 5.
template <typename Scalar, int N>
typename SpatialOperator<Scalar, N>::DofVector tip_load_shape(const SpatialOperator<Scalar, N>& op, Scalar w_tip) {
  typename SpatialOperator<Scalar, N>::DofVector w(op.dofs());
  const Scalar l = op.length;
  for (int j = 0; j < op.dofs(); ++j) {
    const Scalar x = op.xi(j);
    w(j) = w_tip * (Scalar(3) * l * x * x - x * x * x) / (Scalar(2) * l * l * l);
  }
  return w;
}

}  // namespace flexarm
