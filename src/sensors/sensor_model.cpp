// SensorModel::configure (sensors/sensor_model.hpp): compiled once here rather than in every
// unit that includes the header (it builds a spatial operator to evaluate off the grid).
#include "flexarm/sensors/sensor_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

namespace flexarm {

namespace {

template <typename A, typename B>
bool same(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  const double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
  return (a - b).cwiseAbs().maxCoeff() <= 1e-12 * scale;
}
std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

void SensorModel::configure(const SpatialOperator<double>& op, const SensorSettings& s, double T) {
  const double l = op.length;
  const int n = op.dofs();
  if (n < 1 || !(l > 0)) throw std::invalid_argument("SensorModel: the spatial operator is empty");
  const bool noisy = s.type == SensorType::Noisy;
  const W3Source mode = s.w3;
  visit_ranges(s, CheckRange{});
  // The spacings must be positive whether used or not; the bound in terms of l applies only
  // to the estimator in use (a short beam with w3 = exact must not trip on the other one).
  const double lmax_g = mode == W3Source::StrainGauge ? l : std::numeric_limits<double>::infinity();
  if (!std::isfinite(s.gauge_spacing) || !(s.gauge_spacing > 0) || !(s.gauge_spacing < lmax_g))
    throw std::invalid_argument("sensors.gauge_spacing must be in (0, l) = (0, " + fmt(l) + ") m (got " +
                                fmt(s.gauge_spacing) + ")");
  const double lmax_d = mode == W3Source::BackwardDifference ? l / 3 : std::numeric_limits<double>::infinity();
  if (!std::isfinite(s.difference_spacing) || !(s.difference_spacing > 0) || !(s.difference_spacing < lmax_d))
    throw std::invalid_argument("sensors.difference_spacing must be in (0, l/3) = (0, " + fmt(l / 3) + ") m (got " +
                                fmt(s.difference_spacing) + ")");

  // sensors.filter.*: the anti-alias filters, stepped at h = T / substeps (docs/sensors.md)
  AnalogFilter filters[kSensorChannels];
  double h = 0;
  if (s.filtered()) {
    visit_filter_ranges(s, CheckRange{});
    if (!std::isfinite(T) || !(T > 0))
      throw std::invalid_argument("sensors.filter: the anti-alias filters need the sampling period: configure(op, s, T) with T > 0 (got " +
                                  fmt(T) + ")");
    h = T / s.filter_substeps;
  }
  for (int c = 0; c < kSensorChannels; ++c)
    filters[c].configure(s.filter[c], h, std::string("sensors.filter.") + sensor_channel_name(c));

  // Evaluation rows of the operator's reconstruction.
  RowVector g_tip, g_in, b0, b1, b2, b3;
  if (mode != W3Source::Exact) {
    auto rows = [&](const auto& built) {
      if (built.dofs() != n || !same(built.xi_all, op.xi_all) || !same(built.stiffness, op.stiffness))
        throw std::invalid_argument(std::string("SensorModel: the spatial operator is not a standard '") + method_name(op.method) +
                                    "' operator (cannot evaluate it off the grid)");
      if (mode == W3Source::StrainGauge) {
        g_tip = built.evaluation_row(l, 2);
        g_in = built.evaluation_row(l - s.gauge_spacing, 2);
      } else {
        const double d = s.difference_spacing;
        b0 = built.evaluation_row(l, 0);
        b1 = built.evaluation_row(l - d, 0);
        b2 = built.evaluation_row(l - 2 * d, 0);
        b3 = built.evaluation_row(std::max(0.0, l - 3 * d), 0);
      }
    };
    if (op.method == SpatialMethod::Chebyshev)
      rows(ChebyshevOperator<double>(l, n));
    else
      rows(FiniteDifferenceOperator<double>(l, n));
  }

  // Commit (nothing below throws except allocation).
  settings_ = s;
  noisy_ = noisy;
  mode_ = mode;
  n_ = n;
  tip_row_ = op.stiffness.row(n - 1);
  gauge_tip_ = g_tip;
  gauge_in_ = g_in;
  bd_[0] = b0;
  bd_[1] = b1;
  bd_[2] = b2;
  bd_[3] = b3;
  inv_dl_ = 1.0 / s.gauge_spacing;
  inv_d3_ = 1.0 / (s.difference_spacing * s.difference_spacing * s.difference_spacing);
  rng_.seed(s.seed);
  normal_ = std::normal_distribution<double>(0.0, 1.0);
  add_rng_.seed(s.noise_seed);
  add_normal_ = std::normal_distribution<double>(0.0, 1.0);
  quantised_ = s.lsb_theta > 0 || s.lsb_theta_d > 0 || s.lsb_w_tip > 0 || s.lsb_w_tip_d > 0 || s.lsb_w3 > 0;
  ring_.assign(static_cast<std::size_t>(s.delay) + 1, Measurement{});
  taken_ = 0;
  filtered_ = s.filtered();
  substeps_ = filtered_ ? s.filter_substeps : 1;
  T_ = T;
  h_ = h;
  const double sigmas[kSensorChannels] = {s.sigma_theta, s.sigma_theta_d, s.sigma_w_tip, s.sigma_w_tip_d, s.sigma_w3};
  for (int c = 0; c < kSensorChannels; ++c) {
    filter_[c] = filters[c];
    // the same noise density as sigma over the sampler's Nyquist band, held over h (docs/sensors.md)
    sub_sigma_[c] = sigmas[c] * std::sqrt(static_cast<double>(substeps_));
  }
  primed_ = false;
  configured_ = true;
}

}  // namespace flexarm
