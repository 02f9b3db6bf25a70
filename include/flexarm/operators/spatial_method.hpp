#pragma once
/// @file spatial_method.hpp
/// Which spatial discretisation (discretization.method) and its node range, apart from the
/// operators (operators/spatial_operator.hpp): what the configuration needs. No Eigen.
#include "flexarm/numerics/ranges.hpp"

namespace flexarm {

/// The spatial discretisation (discretization.method): chebyshev | fd.
enum class SpatialMethod { Chebyshev, FiniteDifference };

/// The config word of a method ("chebyshev", "fd"), for messages.
constexpr const char* method_name(SpatialMethod m) noexcept { return m == SpatialMethod::Chebyshev ? "chebyshev" : "fd"; }

/// discretization.nodes: the unknown nodes each method's operator accepts (its constructor
/// checks them; so does the configuration validator).
inline Range nodes_range(SpatialMethod m) {
  return m == SpatialMethod::Chebyshev ? closed("discretization.nodes", 4, 64, "chebyshev") : closed("discretization.nodes", 4, 4096, "fd");
}

}  // namespace flexarm
