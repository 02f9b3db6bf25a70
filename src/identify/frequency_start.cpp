#include "flexarm/identify/frequency_start.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <stdexcept>

#include "flexarm/loop/closed_loop.hpp"

namespace flexarm {

namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr int kZeroPad = 8;             // grid step = 1 / (8 record length)
constexpr double kPeakFloor = 1e-3;     // peaks below this fraction of the largest are dropped
constexpr double kMinDamping = 1e-4;    // damping ratio used when the peak width is not resolved
constexpr double kMaxMatchLog = 0.6931; // a peak matches a model mode within a factor 2
constexpr double kPrior = 1e-4;         // weight of |ln p - ln p_given|^2 in the frequency match
constexpr double kMaxModeFraction = 1.5;  // modes the given model puts above this many times Nyquist are not matched

const char* const kMassStiffness[] = {"EI", "rho_A", "tip_mass", "hub_inertia"};

bool is_mass_stiffness(const std::string& n) {
  for (const char* m : kMassStiffness)
    if (n == m) return true;
  return false;
}

/// windowed, detrended samples
std::vector<double> prepare(const std::vector<double>& y) {
  const std::size_t n = y.size();
  // least-squares line a + b k
  double sk = 0, sy = 0, skk = 0, sky = 0;
  for (std::size_t k = 0; k < n; ++k) {
    sk += k;
    sy += y[k];
    skk += double(k) * k;
    sky += k * y[k];
  }
  const double det = n * skk - sk * sk;
  const double b = det != 0 ? (n * sky - sk * sy) / det : 0.0, a = (sy - b * sk) / n;
  std::vector<double> w(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double hann = 0.5 - 0.5 * std::cos(kTwoPi * (k + 0.5) / n);
    w[k] = hann * (y[k] - a - b * k);
  }
  return w;
}

double dtft_abs(const std::vector<double>& w, double f, double dt) {
  std::complex<double> s = 0, z = std::polar(1.0, -kTwoPi * f * dt), p = 1;
  for (double v : w) {
    s += v * p;
    p *= z;
  }
  return std::abs(s);
}

/// maximiser of g on [a, b] (golden section, unimodal near a peak)
template <class G>
double golden_max(G g, double a, double b) {
  const double r = 0.6180339887498949;
  double c = b - r * (b - a), d = a + r * (b - a), gc = g(c), gd = g(d);
  for (int i = 0; i < 80 && b - a > 1e-12 * std::abs(b); ++i) {
    if (gc > gd) {
      b = d, d = c, gd = gc, c = b - r * (b - a), gc = g(c);
    } else {
      a = c, c = d, gc = gd, d = a + r * (b - a), gd = g(d);
    }
  }
  return 0.5 * (a + b);
}

/// the frequency f beyond f0 (direction dir) where g first falls to level (bisection after stepping)
template <class G>
double half_level(G g, double f0, double level, double step, double dir, double f_lo, double f_hi) {
  double inside = f0, out = f0;
  for (int i = 0; i < 400; ++i) {
    out = inside + dir * step;
    if (out <= f_lo || out >= f_hi) return std::clamp(out, f_lo, f_hi);
    if (g(out) < level) break;
    inside = out;
  }
  for (int i = 0; i < 60; ++i) {
    const double m = 0.5 * (inside + out);
    (g(m) < level ? out : inside) = m;
  }
  return 0.5 * (inside + out);
}

/// half-power full width of the peak of g at fp [Hz]
template <class G>
double half_power_width(G g, double fp, double step, double f_lo, double f_hi) {
  const double level = g(fp) / std::sqrt(2.0);
  return half_level(g, fp, level, step, +1, f_lo, f_hi) - half_level(g, fp, level, step, -1, f_lo, f_hi);
}

}  // namespace

std::vector<MeasuredMode> spectral_peaks(const std::vector<double>& y, double dt, double f_min, int count) {
  const std::size_t n = y.size();
  if (n < 8 || !(dt > 0)) return {};
  const std::vector<double> w = prepare(y);
  const double nyq = 0.5 / dt, step = 1.0 / (kZeroPad * n * dt);
  auto g = [&](double f) { return dtft_abs(w, f, dt); };
  std::vector<double> grid;
  for (double f = std::max(f_min, step); f < nyq; f += step) grid.push_back(f);
  std::vector<double> mag(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) mag[i] = g(grid[i]);
  // the window's own half-power width (a pure tone), to be removed from the measured widths
  std::vector<double> tone(n);
  for (std::size_t k = 0; k < n; ++k) tone[k] = 0.5 - 0.5 * std::cos(kTwoPi * (k + 0.5) / n);
  auto gw = [&](double f) { return dtft_abs(tone, f, dt); };
  const double window_width = 2.0 * half_level(gw, 0.0, gw(0.0) / std::sqrt(2.0), step, +1, -1.0, nyq);
  std::vector<MeasuredMode> peaks;
  for (std::size_t i = 1; i + 1 < grid.size(); ++i) {
    if (!(mag[i] > mag[i - 1] && mag[i] >= mag[i + 1])) continue;
    MeasuredMode m;
    m.freq_hz = golden_max(g, grid[i - 1], grid[i + 1]);
    m.magnitude = g(m.freq_hz);
    const double width = half_power_width(g, m.freq_hz, step, 0.0, nyq);
    const double extra = width * width - window_width * window_width;
    m.damping = extra > 0 ? std::sqrt(extra) / (2.0 * m.freq_hz) : 0.0;
    peaks.push_back(m);
  }
  double top = 0;
  for (const auto& p : peaks) top = std::max(top, p.magnitude);
  peaks.erase(std::remove_if(peaks.begin(), peaks.end(), [&](const MeasuredMode& p) { return p.magnitude < kPeakFloor * top; }),
              peaks.end());
  std::sort(peaks.begin(), peaks.end(), [](const MeasuredMode& a, const MeasuredMode& b) { return a.magnitude > b.magnitude; });
  if (peaks.size() > static_cast<std::size_t>(std::max(count, 0))) peaks.resize(static_cast<std::size_t>(std::max(count, 0)));
  std::sort(peaks.begin(), peaks.end(), [](const MeasuredMode& a, const MeasuredMode& b) { return a.freq_hz < b.freq_hz; });
  return peaks;
}

std::vector<double> free_hub_frequencies_hz(const SimulationConfig& cfg, const Parameters& p, int count) {
  SimulationConfig c = cfg;
  c.plant = p;
  std::vector<double> f;
  for (const ModeFrequency& m : compute_modes(c, count)) f.push_back(m.free_hub / kTwoPi);
  return f;
}

namespace {

const std::vector<double>& bounds_for(const IdentifyBounds& b, const std::string& name) {
  if (name == "EI") return b.EI;
  if (name == "rho_A") return b.rho_A;
  if (name == "tip_mass") return b.tip_mass;
  if (name == "hub_inertia") return b.hub_inertia;
  if (name == "kelvin_voigt") return b.kelvin_voigt;
  return b.air_damping;
}

void clamp_to_bounds(const IdentifyConfig& id, const std::string& name, double& v) {
  const auto& b = bounds_for(id.bounds, name);
  if (!b.empty()) v = std::clamp(v, b[0], b[1]);
}

/// Gauss-Newton with a weak prior: the least change in ln p (of the fitted mass/stiffness
/// parameters) that gives the model's free-hub frequencies of `modes` the measured values.
Parameters match_frequencies(const SimulationConfig& cfg, const std::vector<std::string>& names, const std::vector<int>& modes,
                             const std::vector<double>& target_hz) {
  std::vector<std::string> ms;
  for (const auto& n : names)
    if (is_mass_stiffness(n)) ms.push_back(n);
  const int P = static_cast<int>(ms.size()), K = static_cast<int>(modes.size());
  const int count = *std::max_element(modes.begin(), modes.end());
  Parameters given = cfg.plant;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(P);
  auto at = [&](const Eigen::VectorXd& v) {
    Parameters p = given;
    for (int i = 0; i < P; ++i) plant_parameter(p, ms[i]) = plant_parameter(given, ms[i]) * std::exp(v(i));
    return p;
  };
  auto residual = [&](const Eigen::VectorXd& v) {
    const std::vector<double> f = free_hub_frequencies_hz(cfg, at(v), count);
    Eigen::VectorXd r(K + P);
    for (int k = 0; k < K; ++k) r(k) = std::log(f[modes[k] - 1] / target_hz[k]);
    r.tail(P) = std::sqrt(kPrior) * v;
    return r;
  };
  for (int it = 0; it < 30 && P > 0; ++it) {
    const Eigen::VectorXd r = residual(u);
    Eigen::MatrixXd J(K + P, P);
    for (int i = 0; i < P; ++i) {
      Eigen::VectorXd v = u;
      v(i) += 1e-6;
      J.col(i) = (residual(v) - r) / 1e-6;
    }
    const Eigen::VectorXd du = J.colPivHouseholderQr().solve(-r);
    double lambda = 1;  // halve the step until the residual decreases
    while (lambda > 1e-3 && residual(u + lambda * du).squaredNorm() >= r.squaredNorm()) lambda *= 0.5;
    if (lambda <= 1e-3) break;
    u += lambda * du;
    if ((lambda * du).norm() < 1e-12) break;
  }
  Parameters p = at(u);
  for (const auto& n : ms) clamp_to_bounds(cfg.identify, n, plant_parameter(p, n));
  return p;
}

/// least-squares amplitude factor a with data ~ a * model on the theta channel
double theta_gain(const SimulationConfig& cfg, const RunData& d) {
  const ReplayOutputs y = replay_inputs(cfg, d.t, d.tau, d.F_b, false);
  double sy = 0, ss = 0;
  for (std::size_t i = 1; i < d.t.size(); ++i) {
    sy += y.theta[i] * d.theta[i];
    ss += y.theta[i] * y.theta[i];
  }
  return ss > 0 && sy > 0 ? sy / ss : 1.0;
}

bool has(const std::vector<std::string>& names, const char* n) { return std::find(names.begin(), names.end(), n) != names.end(); }

/// damping coefficients from the measured damping ratios: zeta_k = c_kv w_k / 2 (Kelvin-Voigt,
/// stiffness proportional) + c_a / (2 rho_A (1 + mu) w_k) (air, beam mass only, approximate)
void set_damping(FrequencyStart& fs, const std::vector<std::string>& names, const IdentifyConfig& id) {
  const bool kv = has(names, "kelvin_voigt"), air = has(names, "air_damping");
  if (!kv && !air) return;
  Parameters& p = fs.start;
  const double g = 1.0 / (p.rho_A * (1.0 + p.tip_mass / (p.rho_A * p.length)));
  auto zeta = [&](std::size_t k) { return std::max(fs.measured[k].damping, kMinDamping); };
  auto omega = [&](std::size_t k) { return kTwoPi * fs.model_hz_start[k]; };
  double c_kv = 0, c_a = 0;
  if (kv && air && fs.measured.size() >= 2) {
    Eigen::Matrix2d A;
    A << omega(0) / 2, g / (2 * omega(0)), omega(1) / 2, g / (2 * omega(1));
    const Eigen::Vector2d c = A.fullPivLu().solve(Eigen::Vector2d(zeta(0), zeta(1)));
    c_kv = c(0), c_a = c(1);
  }
  if (!(c_kv > 0 && c_a > 0)) {  // one mode or an unphysical split: each explains a share of mode 1
    const double share = kv && air ? 0.5 : 1.0;
    c_kv = share * 2 * zeta(0) / omega(0);
    c_a = share * 2 * zeta(0) * omega(0) / g;
  }
  if (kv) p.kelvin_voigt = c_kv, clamp_to_bounds(id, "kelvin_voigt", p.kelvin_voigt);
  if (air) p.air_damping = c_a, clamp_to_bounds(id, "air_damping", p.air_damping);
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.5g", v);
  return b;
}

}  // namespace

FrequencyStart frequency_start(const SimulationConfig& cfg, const RunData& data, const std::vector<std::string>& names) {
  FrequencyStart fs;
  fs.start = cfg.plant;
  const IdentifyConfig& id = cfg.identify;
  const double dt = (data.t.back() - data.t.front()) / static_cast<double>(data.t.size() - 1), nyq = 0.5 / dt;
  // the modes the given model puts well below Nyquist (aliased ones are not matched)
  const std::vector<double> given = free_hub_frequencies_hz(cfg, cfg.plant, 6);
  int usable = 0;
  while (usable < id.init_modes && usable < static_cast<int>(given.size()) && given[usable] < kMaxModeFraction * nyq) ++usable;
  const double f_min = id.init_f_min > 0 ? id.init_f_min : 0.5 * given.front();
  const std::vector<MeasuredMode> peaks = spectral_peaks(data.w_tip, dt, f_min, std::max(usable, 1) + 2);
  // match each model mode to the nearest peak (in ln f, within a factor 2), largest peaks first
  for (int k = 0; k < usable; ++k) {
    int best = -1;
    for (int j = 0; j < static_cast<int>(peaks.size()); ++j) {
      const double d = std::abs(std::log(peaks[j].freq_hz / given[k]));
      if (d < kMaxMatchLog && (best < 0 || peaks[j].magnitude > peaks[best].magnitude)) best = j;
    }
    if (best < 0) continue;
    bool taken = false;
    for (const auto& m : fs.measured) taken = taken || m.freq_hz == peaks[best].freq_hz;
    if (taken) continue;
    fs.measured.push_back(peaks[best]);
    fs.mode_index.push_back(k + 1);
    fs.model_hz_given.push_back(given[k]);
  }
  bool any_ms = false;
  for (const auto& n : names) any_ms = any_ms || is_mass_stiffness(n);
  if (fs.measured.empty()) {
    fs.note = "no spectral peak of w_tip above " + fmt(f_min) + " Hz within a factor 2 of the model's modes: start as given";
    return fs;
  }
  std::vector<double> target;
  for (const auto& m : fs.measured) target.push_back(m.freq_hz);
  if (any_ms) fs.start = match_frequencies(cfg, names, fs.mode_index, target);
  bool all_ms = true;
  for (const char* m : kMassStiffness) all_ms = all_ms && has(names, m);
  if (all_ms) {  // scaling all four leaves every frequency unchanged and the outputs ~ 1 / scale
    for (int it = 0; it < 2; ++it) {
      SimulationConfig c = cfg;
      c.plant = fs.start;
      const double a = theta_gain(c, data);
      for (const char* m : kMassStiffness) plant_parameter(fs.start, m) /= a;
      fs.scale /= a;
    }
    for (const char* m : kMassStiffness) clamp_to_bounds(id, m, plant_parameter(fs.start, m));
  }
  const int count = fs.mode_index.back();
  const std::vector<double> now = free_hub_frequencies_hz(cfg, fs.start, count);
  for (int k : fs.mode_index) fs.model_hz_start.push_back(now[k - 1]);
  set_damping(fs, names, id);
  fs.used = true;
  fs.note = std::to_string(fs.measured.size()) + " mode(s) matched";
  return fs;
}

}  // namespace flexarm
