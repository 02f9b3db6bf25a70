// flexarm-bench: Google Benchmark timings of the real-time path (docs/performance.md).
//
//   BM_ObserverStep/N     PdeObserver::step (PD injection, model thdd, 1 substep, T = 1 ms)
//   BM_ControllerStep/N   MpocController::step (adaptation off), on the observer's estimate
//   BM_ImplicitControllerStep[_Fixed]/20  the same with controller.mpoc.discretization implicit
//   BM_LoopStep/N         RealTimePath::step: sensor processing (noisy, strain-gauge w''') +
//                         MPOC step + observer step, i.e. everything a control period runs
//   ..._FD/N              the same with the finite-difference operator
//   ..._Fixed/N           compile-time size (N = 20, the default, and 24)
//   BM_LqgStep/N          LqgController::step (default controller.lqg: rigid + 15 modes, delay 1,
//                         4 outputs) on the same measurements, T = 1 ms; _Fixed/20 compile-time N
//   BM_PlantAdvance/N     the simulation plant (IDA, rtol 1e-8): Plant::advance(1 ms) under a
//                         smooth open-loop torque; counters sim_s_per_wall_s = simulated seconds
//                         per wall second, sim_s_per_cpu_s per CPU second of the thread (not
//                         real-time code: for sizing the flexarm-rt demo)
//
// Chebyshev N in {8, 16, 20, 24, 32, 48, 64} (dynamic size), FD N in {8, ..., 64}. The
// measurements cycle through 1000 precomputed samples of a synthetic moving arm so that the
// data are not constant; each benchmark reports the mean time per call (use
// --benchmark_repetitions=K --benchmark_report_aggregates_only=true for medians).
#include <benchmark/benchmark.h>

#include <time.h>

#include <cmath>
#include <vector>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/lqg.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/realtime_path_impl.hpp"  // N = 24 is not among the sizes the library compiles

#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"
#include "flexarm/plant/plant.hpp"

using namespace flexarm;

namespace {

constexpr double kT = 1e-3;
constexpr int kSamples = 1000;

enum class Method { Chebyshev, FD };

SpatialOperator<double> make_op(Method m, int n) {
  if (m == Method::Chebyshev) return ChebyshevOperator<double>(1.0, n);
  return FiniteDifferenceOperator<double>(1.0, n);
}

/// Synthetic arm states (hub on the paper's cosine, beam in the tip-load shape with an
/// oscillating amplitude) and the references at the same instants.
struct Samples {
  std::vector<double> theta, theta_d;
  std::vector<Eigen::VectorXd> w, v;
  std::vector<ReferenceSample> ref;
  explicit Samples(const SpatialOperator<double>& op) {
    const Eigen::VectorXd shape = tip_load_shape(op, 1.0);
    const Reference r = Reference::cosine(0.62, 0.9 * M_PI);
    for (int k = 0; k < kSamples; ++k) {
      const double t = k * kT;
      theta.push_back(0.62 * std::cos(2.827 * t));
      theta_d.push_back(-0.62 * 2.827 * std::sin(2.827 * t));
      w.push_back(0.01 * std::sin(12.0 * t) * shape);
      v.push_back(0.12 * std::cos(12.0 * t) * shape);
      ref.push_back(r.evaluate(t));
    }
  }
};

// The benchmarked path comes from the one assembly (loop/assembly.hpp): the paper's arm, the
// PDE observer, MPOC, a noisy sensor with the strain-gauge estimate of w3 = w_xxx(l), T = 1 ms.
SimulationConfig bench_config(const SpatialOperator<double>& op) {
  SimulationConfig c;
  c.sensors.type = SensorType::Noisy;
  c.sensors.w3 = W3Source::StrainGauge;
  c.controller = ControllerKind::Mpoc;
  c.observer.type = ObserverKind::Pde;
  c.sampling_period = kT;
  c.w_tip_hat0 = 0.0;
  c.discretization.method = op.method;
  c.discretization.nodes = op.dofs();
  return c;
}

template <int N>
struct Fixture {
  Samples samples;
  RealTimePath<N> path;
  std::vector<Measurement> meas;
  Fixture(const SpatialOperator<double, N>& op, const SpatialOperator<double>& op_dyn)
      : samples(op_dyn), path(make_realtime_path(bench_config(op_dyn), op)) {
    for (int k = 0; k < kSamples; ++k)
      meas.push_back(path.measure(samples.theta[k], samples.theta_d[k], samples.w[k], samples.v[k]));
    for (int k = 0; k < 2 * kSamples; ++k) step(k);  // warm-up
  }
  void step(int k) {
    const int i = k % kSamples;
    benchmark::DoNotOptimize(path.step(samples.theta[i], samples.theta_d[i], samples.w[i], samples.v[i], samples.ref[i]));
  }
};

template <int N>
void observer_bench(benchmark::State& st, Fixture<N>& f) {
  int k = 0;
  for (auto _ : st) {
    const int i = k++ % kSamples;
    benchmark::DoNotOptimize(f.path.advance_observer(f.meas[i], 1.0, 0.5));
  }
}
template <int N>
void controller_bench(benchmark::State& st, Fixture<N>& f) {
  int k = 0;
  auto& ctl = *f.path.template controller_if<MpocController<double, N>>();
  for (auto _ : st) {
    const int i = k++ % kSamples;
    benchmark::DoNotOptimize(ctl.step(f.meas[i], f.samples.ref[i], f.path.w_hat(), f.path.v_hat(), f.path.injection(f.meas[i])));
  }
}
template <int N>
void loop_bench(benchmark::State& st, Fixture<N>& f) {
  int k = 0;
  for (auto _ : st) f.step(k++);
}

template <void (*Body)(benchmark::State&, Fixture<Eigen::Dynamic>&)>
void dynamic_bench(benchmark::State& st, Method m) {
  const int n = static_cast<int>(st.range(0));
  const SpatialOperator<double> op = make_op(m, n);
  Fixture<Eigen::Dynamic> f(op, op);
  Body(st, f);
  st.counters["N"] = n;
}

template <int N, void (*Body)(benchmark::State&, Fixture<N>&)>
void fixed_bench(benchmark::State& st) {
  const ChebyshevOperator<double, N> op(1.0);
  Fixture<N> f(op, ChebyshevOperator<double>(1.0, N));
  Body(st, f);
  st.counters["N"] = N;
}

/// The implicit MPOC step (docs/mpoc-implicit.md) on the observer's estimate: one body for the
/// fixed and the dynamic size.
template <int N>
void implicit_controller_bench(benchmark::State& st, Fixture<N>& f, const SpatialOperator<double, N>& op) {
  MpocSettings s;
  s.discretization = MpocDiscretization::Implicit;
  s.root_damping = 1e-3;
  MpocController<double, N> ctl(Model{}, op);
  ctl.configure(s, kT);
  int k = 0;
  for (auto _ : st) {
    const int i = k++ % kSamples;
    benchmark::DoNotOptimize(ctl.step(f.meas[i], f.samples.ref[i], f.path.w_hat(), f.path.v_hat(), f.path.injection(f.meas[i])));
  }
  st.counters["N"] = op.dofs();
}
template <int N>
void BM_ImplicitControllerStep(benchmark::State& st) {
  const ChebyshevOperator<double, N> op(1.0);
  Fixture<N> f(op, ChebyshevOperator<double>(1.0, N));
  implicit_controller_bench<N>(st, f, op);
}
void BM_ImplicitControllerStep_Dynamic(benchmark::State& st) {
  const SpatialOperator<double> op = make_op(Method::Chebyshev, static_cast<int>(st.range(0)));
  Fixture<Eigen::Dynamic> f(op, op);
  implicit_controller_bench<Eigen::Dynamic>(st, f, op);
}

void BM_ObserverStep(benchmark::State& st) { dynamic_bench<observer_bench<Eigen::Dynamic>>(st, Method::Chebyshev); }
void BM_ControllerStep(benchmark::State& st) { dynamic_bench<controller_bench<Eigen::Dynamic>>(st, Method::Chebyshev); }
void BM_LoopStep(benchmark::State& st) { dynamic_bench<loop_bench<Eigen::Dynamic>>(st, Method::Chebyshev); }
void BM_ObserverStep_FD(benchmark::State& st) { dynamic_bench<observer_bench<Eigen::Dynamic>>(st, Method::FD); }
void BM_ControllerStep_FD(benchmark::State& st) { dynamic_bench<controller_bench<Eigen::Dynamic>>(st, Method::FD); }
void BM_LoopStep_FD(benchmark::State& st) { dynamic_bench<loop_bench<Eigen::Dynamic>>(st, Method::FD); }

/// The LQG step on the fixture's measurements (its Kalman filter, not the observer).
template <int N>
void lqg_bench(benchmark::State& st, Fixture<N>& f, const SpatialOperator<double, N>& op) {
  LqgController<double, N> c(Model{}, op);
  c.configure(LqgSettings{}, kT);
  const typename SpatialOperator<double, N>::DofVector z = SpatialOperator<double, N>::DofVector::Zero(op.dofs());
  int k = 0;
  for (auto _ : st) {
    const int i = k++ % kSamples;
    benchmark::DoNotOptimize(c.step(ControllerInput<double, N>{i * kT, f.meas[i], f.samples.ref[i], z, z, 0.0}));
  }
}
void BM_LqgStep(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const SpatialOperator<double> op = make_op(Method::Chebyshev, n);
  Fixture<Eigen::Dynamic> f(op, op);
  lqg_bench<Eigen::Dynamic>(st, f, op);
  st.counters["N"] = n;
}
void BM_LqgStep_Fixed20(benchmark::State& st) {
  const ChebyshevOperator<double, 20> op(1.0);
  Fixture<20> f(op, ChebyshevOperator<double>(1.0, 20));
  lqg_bench<20>(st, f, op);
  st.counters["N"] = 20;
}

void sizes(benchmark::internal::Benchmark* b) {
  for (int n : {8, 16, 20, 24, 32, 48, 64}) b->Arg(n);
}

/// The plant alone: Plant::advance(1 ms) from rest at theta = 0 with gravity and
/// tau = 0.5 sin(2 pi t). Counter: simulated seconds per wall second.
void BM_PlantAdvance(benchmark::State& st, Method m) {
  const int n = static_cast<int>(st.range(0));
  const SpatialOperator<double> op = make_op(m, n);
  Plant plant(Model{}, op);
  plant.set_state(0.0, 0.0, 0.0);
  ArmInputs<double> u;
  long advances = 0;
  timespec c0{}, c1{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
  for (auto _ : st) {
    u.tau = 0.5 * std::sin(2 * M_PI * plant.time());
    plant.set_inputs(u);
    plant.advance(kT);
    ++advances;
  }
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
  const double cpu_s = static_cast<double>(c1.tv_sec - c0.tv_sec) + 1e-9 * static_cast<double>(c1.tv_nsec - c0.tv_nsec);
  // registered with UseRealTime(): kIsRate divides by the wall time of the timed loop
  st.counters["sim_s_per_wall_s"] = benchmark::Counter(static_cast<double>(advances) * kT, benchmark::Counter::kIsRate);
  st.counters["sim_s_per_cpu_s"] = cpu_s > 0 ? static_cast<double>(advances) * kT / cpu_s : 0.0;
  st.counters["ida_steps_per_sim_s"] = plant.stats().steps / plant.time();
  st.counters["N"] = n;
}
void BM_PlantAdvance_Chebyshev(benchmark::State& st) { BM_PlantAdvance(st, Method::Chebyshev); }
void BM_PlantAdvance_FD(benchmark::State& st) { BM_PlantAdvance(st, Method::FD); }

}  // namespace

BENCHMARK(BM_ObserverStep)->Apply(sizes);
BENCHMARK(BM_ControllerStep)->Apply(sizes);
BENCHMARK(BM_LoopStep)->Apply(sizes);
BENCHMARK(BM_ObserverStep_FD)->Apply(sizes);
BENCHMARK(BM_ControllerStep_FD)->Apply(sizes);
BENCHMARK(BM_LoopStep_FD)->Apply(sizes);
BENCHMARK(fixed_bench<20, observer_bench<20>>)->Name("BM_ObserverStep_Fixed/20");
BENCHMARK(fixed_bench<20, controller_bench<20>>)->Name("BM_ControllerStep_Fixed/20");
BENCHMARK(fixed_bench<20, loop_bench<20>>)->Name("BM_LoopStep_Fixed/20");
BENCHMARK(BM_ImplicitControllerStep<20>)->Name("BM_ImplicitControllerStep_Fixed/20");
BENCHMARK(BM_ImplicitControllerStep_Dynamic)->Name("BM_ImplicitControllerStep")->Arg(20);
BENCHMARK(fixed_bench<24, observer_bench<24>>)->Name("BM_ObserverStep_Fixed/24");
BENCHMARK(fixed_bench<24, controller_bench<24>>)->Name("BM_ControllerStep_Fixed/24");
BENCHMARK(fixed_bench<24, loop_bench<24>>)->Name("BM_LoopStep_Fixed/24");
BENCHMARK(BM_LqgStep)->Arg(16)->Arg(20)->Arg(32);
BENCHMARK(BM_LqgStep_Fixed20)->Name("BM_LqgStep_Fixed/20");
BENCHMARK(BM_PlantAdvance_Chebyshev)->Name("BM_PlantAdvance")->Arg(8)->Arg(20)->Arg(32)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlantAdvance_FD)->Name("BM_PlantAdvance_FD")->Arg(16)->Arg(32)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
