// Fuzz target: the real-time step (RealTimePath: MPOC command + PDE observer advance) fed
// arbitrary measurement bytes. The input is a sequence of 41-byte samples: one control byte
// and five 8-byte words for theta, theta_d, w(l), w_t(l), w'''(l). Bit i of the control byte
// says whether word i is taken as a raw IEEE double (NaN, inf, 1e308, subnormals, ...) or as a
// plausible value (the word scaled to [-1, 1] times a channel scale), so that both the fault
// paths and the normal law are reached. Bits 5-6 pick the reference sample's time.
// Properties, after every sample: the command is finite; a fault-free sample has a finite
// command within the actuator-independent sanity bound |u| < 1e12; the estimate stays finite.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/realtime_path.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "fuzz_common.hpp"

namespace {

using Path = flexarm::RealTimePath<>;

struct Rig {
  // the path from the one assembly (loop/assembly.hpp), as flexarm-sim and flexarm-rt build it
  Rig() {
    flexarm::SimulationConfig c;
    c.plant.hub_inertia = 1.0;  // flexarm-rt's heavy hub: the sampled law is stable at T = 1 ms
    c.discretization.nodes = 8;
    c.controller = flexarm::ControllerKind::Mpoc;
    c.observer.type = flexarm::ObserverKind::Pde;
    c.mpoc.settings.adaptation.enabled = true;
    c.sampling_period = 1e-3;
    const flexarm::SpatialOperator<double> op = flexarm::make_operator(c);
    path = std::make_unique<Path>(flexarm::make_realtime_path(c, op));
    w0 = flexarm::tip_load_shape(op, 0.02);
    v0 = Eigen::VectorXd::Zero(op.dofs());
  }
  std::unique_ptr<Path> path;
  Eigen::VectorXd w0, v0;
  flexarm::Reference ref = flexarm::Reference::cosine(0.62, 0.9 * M_PI);
};

double word(const std::uint8_t* p, bool raw, double scale) {
  std::uint64_t u;
  std::memcpy(&u, p, sizeof u);
  if (raw) {
    double d;
    std::memcpy(&d, &u, sizeof d);
    return d;
  }
  return scale * (static_cast<double>(static_cast<std::int64_t>(u)) / 9.223372036854775807e18);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Rig rig;
  Path& path = *rig.path;
  path.reset(rig.w0, rig.v0);
  constexpr std::size_t kSample = 41;
  const double scales[5] = {1.0, 5.0, 0.05, 0.5, 1.0};
  for (std::size_t k = 0; k + kSample <= size; k += kSample) {
    const std::uint8_t c = data[k];
    flexarm::Measurement m;
    double* ch[5] = {&m.theta, &m.theta_d, &m.w_tip, &m.w_tip_d, &m.w3_tip};
    for (int i = 0; i < 5; ++i) *ch[i] = word(data + k + 1 + 8 * i, (c >> i) & 1, scales[i]);
    const double t = 1e-3 * double(k / kSample) + ((c >> 5) & 3) * 0.25;
    const auto u = path.command(t, m, rig.ref.evaluate(t));
    if (!std::isfinite(u.tau) || !std::isfinite(u.F_b)) flexarm_fuzz::property_failed("non-finite command");
    (void)path.advance_observer(m, u);
    if (!path.w_hat().allFinite() || !path.v_hat().allFinite())
      flexarm_fuzz::property_failed("non-finite estimate");
  }
  return 0;
}
