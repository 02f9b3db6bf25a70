#include "flexarm/sensors/analog_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "flexarm/numerics/eigen_decomposition.hpp"

namespace flexarm {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void check(const AnalogFilterSettings& s, const std::string& key) {
  if (s.active()) visit_ranges(s, key.c_str(), CheckRange{});
}

// |H(j w)|^2 of the all-pole prototype with poles p and unit DC gain
double gain2(const std::vector<std::complex<double>>& p, double w) {
  double g = 1;
  for (const auto& pk : p) g *= std::norm(pk) / std::norm(std::complex<double>(0, w) - pk);
  return g;
}

// the prototype's poles for a -3 dB frequency of 1 rad/s
std::vector<std::complex<double>> prototype_poles(AnalogFilterType type, int n) {
  std::vector<std::complex<double>> p;
  if (type == AnalogFilterType::Butterworth) {
    for (int k = 1; k <= n; ++k) p.push_back(std::polar(1.0, kPi * (2 * k + n - 1) / (2.0 * n)));
    return p;
  }
  // Bessel: the roots of the reverse Bessel polynomial theta_n(s) = sum a_k s^k,
  // a_k = (2n - k)! / (2^(n - k) k! (n - k)!) (unit group delay at DC), from its companion matrix
  auto fact = [](int m) {
    double f = 1;
    for (int i = 2; i <= m; ++i) f *= i;
    return f;
  };
  std::vector<double> a(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) a[static_cast<std::size_t>(k)] = fact(2 * n - k) / (std::pow(2.0, n - k) * fact(k) * fact(n - k));
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < n; ++k) comp(0, k) = -a[static_cast<std::size_t>(n - 1 - k)] / a[static_cast<std::size_t>(n)];
  for (int k = 1; k < n; ++k) comp(k, k - 1) = 1;
  const Eigen::VectorXcd r = eigenvalues(comp);
  for (int k = 0; k < n; ++k) p.push_back(r(k));
  // normalise by magnitude: the -3 dB frequency w3 of the delay-normalised filter (bisection on
  // the monotone |H|^2), then p / w3
  double lo = 1e-3, hi = 1e3;
  for (int it = 0; it < 200; ++it) {
    const double mid = std::sqrt(lo * hi);
    (gain2(p, mid) > 0.5 ? lo : hi) = mid;
  }
  const double w3 = std::sqrt(lo * hi);
  for (auto& pk : p) pk /= w3;
  return p;
}

struct Section {
  bool pair = false;
  double w0 = 0, zeta = 0;
};

std::vector<Section> sections(const AnalogFilterSettings& s) {
  std::vector<Section> out;
  const double wc = 2 * kPi * s.cutoff_hz;
  for (const auto& p : prototype_poles(s.type, s.order)) {
    if (std::abs(p.imag()) < 1e-9 * std::abs(p)) out.push_back({false, -p.real() * wc, 1.0});
    else if (p.imag() > 0) out.push_back({true, std::abs(p) * wc, -p.real() / std::abs(p)});
  }
  std::stable_sort(out.begin(), out.end(), [](const Section& a, const Section& b) { return !a.pair && b.pair; });
  return out;
}

}  // namespace

const char* sensor_channel_name(int channel) noexcept {
  static const char* const names[] = {"theta", "theta_d", "w_tip", "w_tip_d", "w3"};
  return channel >= 0 && channel < kSensorChannels ? names[channel] : "?";
}

const char* sensor_filter_prefix(int channel) noexcept {
  static const char* const prefixes[] = {"sensors.filter.theta", "sensors.filter.theta_d", "sensors.filter.w_tip",
                                         "sensors.filter.w_tip_d", "sensors.filter.w3"};
  return channel >= 0 && channel < kSensorChannels ? prefixes[channel] : "sensors.filter.?";
}

AnalogFilterModel analog_filter_model(const AnalogFilterSettings& s, const std::string& key) {
  check(s, key);
  AnalogFilterModel m;
  if (!s.active()) return m;
  int i = 0, in = -1;  // in: the state that feeds the next section (-1: the input u)
  for (const Section& sec : sections(s)) {
    auto feed = [&](int row, double gain) {
      if (in < 0) m.B(row) += gain;
      else m.A(row, in) += gain;
    };
    if (!sec.pair) {  // x' = w0 (in - x)
      m.A(i, i) = -sec.w0;
      feed(i, sec.w0);
      m.steady(i) = 1;
      in = i;
      i += 1;
    } else {  // x1' = w0 x2, x2' = w0 (in - x1) - 2 zeta w0 x2
      m.A(i, i + 1) = sec.w0;
      m.A(i + 1, i) = -sec.w0;
      m.A(i + 1, i + 1) = -2 * sec.zeta * sec.w0;
      feed(i + 1, sec.w0);
      m.steady(i) = 1;
      in = i;
      i += 2;
    }
  }
  m.n = i;
  m.C(in) = 1;
  return m;
}

Eigen::VectorXcd analog_filter_poles(const AnalogFilterSettings& s) {
  check(s, "sensors.filter");
  if (!s.active()) return Eigen::VectorXcd();
  const std::vector<std::complex<double>> p = prototype_poles(s.type, s.order);
  Eigen::VectorXcd out(static_cast<Eigen::Index>(p.size()));
  for (std::size_t k = 0; k < p.size(); ++k) out(static_cast<Eigen::Index>(k)) = p[k] * (2 * kPi * s.cutoff_hz);
  return out;
}

std::complex<double> analog_filter_response(const AnalogFilterSettings& s, double f_hz) {
  check(s, "sensors.filter");
  std::complex<double> h = 1;
  if (!s.active()) return h;
  const std::complex<double> jw(0, 2 * kPi * f_hz);
  for (const Section& sec : sections(s))
    h *= sec.pair ? sec.w0 * sec.w0 / (jw * jw + 2 * sec.zeta * sec.w0 * jw + sec.w0 * sec.w0) : sec.w0 / (jw + sec.w0);
  return h;
}

int append_analog_filters(const AnalogFilterSettings* filters, Eigen::MatrixXd& A, Eigen::MatrixXd& B, Eigen::MatrixXd& C,
                          Eigen::MatrixXd* rest) {
  if (C.rows() != kSensorChannels || A.rows() != A.cols() || B.rows() != A.rows() || C.cols() != A.cols())
    throw std::invalid_argument("append_analog_filters: A, B, C do not form a five-output system");
  AnalogFilterModel m[kSensorChannels];
  int nf = 0;
  for (int k = 0; k < kSensorChannels; ++k) {
    m[k] = analog_filter_model(filters[k], std::string("sensors.filter.") + sensor_channel_name(k));
    nf += m[k].n;
  }
  const Eigen::Index nx = A.rows(), nu = B.cols();
  Eigen::MatrixXd Aa = Eigen::MatrixXd::Zero(nx + nf, nx + nf), Ba = Eigen::MatrixXd::Zero(nx + nf, nu);
  Eigen::MatrixXd Ca = Eigen::MatrixXd::Zero(kSensorChannels, nx + nf), R = Eigen::MatrixXd::Zero(nf, kSensorChannels);
  Aa.topLeftCorner(nx, nx) = A;
  Ba.topRows(nx) = B;
  Ca.leftCols(nx) = C;
  Eigen::Index o = nx;
  for (int k = 0; k < kSensorChannels; ++k) {
    const int n = m[k].n;
    if (n == 0) continue;
    Aa.block(o, o, n, n) = m[k].A.topLeftCorner(n, n);
    Aa.block(o, 0, n, nx) = m[k].B.head(n) * C.row(k);  // z' = A_f z + B_f (C_k x)
    Ca.row(k).setZero();
    Ca.block(k, o, 1, n) = m[k].C.head(n);
    R.block(o - nx, k, n, 1) = m[k].steady.head(n);
    o += n;
  }
  A = std::move(Aa);
  B = std::move(Ba);
  C = std::move(Ca);
  if (rest) *rest = std::move(R);
  return nf;
}

void AnalogFilter::configure(const AnalogFilterSettings& s, double h, const std::string& key) {
  AnalogFilterModel m = analog_filter_model(s, key);
  if (m.n > 0 && (!std::isfinite(h) || !(h > 0)))
    throw std::invalid_argument(key + ": the filter's sub-step must be finite and > 0 s (got " + number(h) + ")");
  Eigen::Matrix4d Phi = Eigen::Matrix4d::Identity();
  Eigen::Vector4d G0 = Eigen::Vector4d::Zero(), G1 = Eigen::Vector4d::Zero();
  if (m.n > 0) {
    // exact first-order-hold step: exp of [[A h, B h, 0], [0, 0, 1], [0, 0, 0]] (normalised time)
    const int n = m.n;
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 2, n + 2);
    M.topLeftCorner(n, n) = m.A.topLeftCorner(n, n) * h;
    M.block(0, n, n, 1) = m.B.head(n) * h;
    M(n, n + 1) = 1;
    const Eigen::MatrixXd E = matrix_exponential(M);
    Phi.topLeftCorner(n, n) = E.topLeftCorner(n, n);
    G0.head(n) = E.block(0, n, n, 1);
    G1.head(n) = E.block(0, n + 1, n, 1);
  }
  model_ = m;
  Phi_ = Phi;
  G0_ = G0;
  G1_ = G1;
  h_ = h;
  reset(0.0);
}

}  // namespace flexarm
