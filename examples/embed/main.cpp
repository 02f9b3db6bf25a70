// Embedding flexarm (docs/embedding.md): configure outside the loop, step inside it.
// A PDE observer and the MPOC controller on a fixed-size Chebyshev grid (N = 20) run 500 samples
// of 1 ms on synthetic measurements; exit status 0 only if every command is finite.
#include <cmath>
#include <cstdio>

#include <flexarm/control/mpoc.hpp>
#include <flexarm/observer/pde_observer.hpp>
#include <flexarm/operators/chebyshev_operator.hpp>

int main() {
  using namespace flexarm;
  const double T = 1e-3;
  Parameters p;                                    // the paper's arm (Table 3) with a 1 kg m^2 hub:
  p.hub_inertia = 1.0;                             // the sampled law at T = 1 ms needs it (docs/mpoc.md)
  const Model model(p);
  const ChebyshevOperator<double, 20> op(model.length());
  PdeObserver<double, 20> observer(model, op);     // configure: allocates, may throw (not RT)
  MpocController<double, 20> controller(model, op);
  observer.configure(ObserverSettings{}, T);
  controller.configure(MpocSettings{}, T);
  const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
  int bad = 0;
  for (int k = 0; k < 500; ++k) {                  // step: noexcept, no allocation
    const double t = k * T;
    Measurement m;                                 // from the sensors; here synthetic
    m.theta = 0.6 * std::cos(2.8 * t);
    m.theta_d = -1.7 * std::sin(2.8 * t);
    m.w_tip = 1e-3 * std::sin(12 * t);
    m.w_tip_d = 12e-3 * std::cos(12 * t);
    const MpocOutput u = controller.step(m, ref.evaluate(t), observer.w_hat(), observer.v_hat(), observer.injection(m));
    if (!std::isfinite(u.tau) || !std::isfinite(u.F_b)) ++bad;  // actuate(u.tau, u.F_b) here
    (void)observer.step(m, u.tau, u.F_b);          // prepares the next sample
  }
  std::printf("flexarm-embed: 500 samples, %d non-finite commands, w_hat(l) = %.3g m\n", bad, observer.w_tip_hat());
  return bad == 0 ? 0 : 1;
}
