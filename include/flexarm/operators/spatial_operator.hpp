#pragma once
/// @file spatial_operator.hpp
/// The one interface between a spatial discretisation of the beam and the beam equations.
///
/// Both discretisations (Chebyshev collocation, finite differences) describe the deflection
/// w(xi) by its values at the grid nodes xi_1..xi_N (xi_N = l, the tip); the clamped root
/// xi_0 = 0 carries w = 0 and is not an unknown. The beam equations (beam/beam_dynamics.hpp)
/// need only what this struct holds:
///  - node positions and lumped quadrature weights (the distributed mass rho A q_j of node j),
///  - the elastic operator S: the elastic generalised force on node j is EI (S w)_j,
///    i.e. q_j EI w''''(xi_j) inside the beam and -EI w'''(l) at the tip node,
///  - derivative-evaluation matrices D_k (w^(k) at every node, root included).
/// See docs/discretisation.md for why the boundary conditions are built into the
/// reconstruction (no row replacement) and why the spectrum of the clamped operator is real.
#include <Eigen/Dense>
#include <array>
#include <string>

#include "flexarm/numerics/ranges.hpp"
#include "flexarm/operators/spatial_method.hpp"

namespace flexarm {
namespace detail {
/// The operators are built in long double and cast to their Scalar (src/operators/).
using LD = long double;
using MatLD = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
using VecLD = Eigen::Matrix<LD, Eigen::Dynamic, 1>;
}  // namespace detail

template <int N>
struct NodeCount {
  static constexpr int value = (N == Eigen::Dynamic) ? Eigen::Dynamic : N + 1;
};

/// Discrete spatial operator data. Scalar: floating type; N: number of unknown nodes
/// (compile-time) or Eigen::Dynamic. Immutable once built; all members are preallocated.
template <typename Scalar, int N = Eigen::Dynamic>
struct SpatialOperator {
  static constexpr int Dofs = N;
  static constexpr int Nodes = NodeCount<N>::value;
  using DofVector = Eigen::Matrix<Scalar, Dofs, 1>;
  using NodeVector = Eigen::Matrix<Scalar, Nodes, 1>;
  using DofMatrix = Eigen::Matrix<Scalar, Dofs, Dofs>;
  using NodeDofMatrix = Eigen::Matrix<Scalar, Nodes, Dofs>;

  SpatialMethod method = SpatialMethod::Chebyshev;  ///< the discretisation that built it
  Scalar length{1};        ///< beam length l
  NodeVector xi_all;       ///< all grid nodes xi_0 = 0 .. xi_N = l
  DofVector xi;            ///< unknown nodes xi_1..xi_N
  NodeVector weights;      ///< model quadrature on all nodes: int f ~ sum_j weights_j f(xi_j)
  DofVector mass_weights;  ///< weights of the unknown nodes (weights without the root)
  DofMatrix stiffness;     ///< S: elastic generalised force on node j is EI (S w)_j
  std::array<NodeDofMatrix, 5> D;  ///< D[k] w = w^(k) at all nodes, k = 0..4

  int dofs() const noexcept { return static_cast<int>(xi.size()); }
  int nodes() const noexcept { return static_cast<int>(xi_all.size()); }

  /// Quadrature of a grid function given on the unknown nodes (root value 0). RT-safe.
  template <typename V>
  Scalar integrate(const V& f) const noexcept { return mass_weights.dot(f); }

  /// w'''(l), the consistent tip shear / EI: the tip row of S with its sign. RT-safe.
  /// Chebyshev: exactly the derivative of the reconstruction; FD: backward difference of curvature.
  template <typename V>
  Scalar tip_third_derivative(const V& w) const noexcept { return -stiffness.row(dofs() - 1).dot(w); }

  /// w''(0), the consistent root curvature: xi^T S w (so that int xi w'''' = l w'''(l) + w''(0)
  /// holds exactly for the discrete operator). RT-safe.
  template <typename V>
  Scalar root_second_derivative(const V& w) const noexcept { return xi.dot(stiffness * w); }

  /// int_0^l w''^2 dxi with the model quadrature. RT-safe (fixed size) .
  template <typename V>
  Scalar bending_integral(const V& w) const {
    return weights.dot((D[2] * w).cwiseAbs2());
  }

  /// Cast to another scalar type / size (e.g. build in long double, run in double).
  template <typename S2, int N2 = N>
  SpatialOperator<S2, N2> cast() const {
    SpatialOperator<S2, N2> o;
    o.method = method;
    o.length = static_cast<S2>(length);
    o.xi_all = xi_all.template cast<S2>();
    o.xi = xi.template cast<S2>();
    o.weights = weights.template cast<S2>();
    o.mass_weights = mass_weights.template cast<S2>();
    o.stiffness = stiffness.template cast<S2>();
    for (int k = 0; k < 5; ++k) o.D[k] = D[k].template cast<S2>();
    return o;
  }
};

}  // namespace flexarm
