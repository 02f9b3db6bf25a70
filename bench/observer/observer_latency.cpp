// Latency of PdeObserver::step(): per-call wall time (steady_clock) over many calls, reported
// as min / median / p99 / p99.9 / max, for Chebyshev and FD operators at several N, dynamic and
// compile-time sizes. A bench program, not a test: numbers depend on the machine and its load.
//
//   flexarm-bench-observer [--calls K] [--csv FILE]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

using namespace flexarm;

namespace {
struct Row {
  std::string method, size_kind;
  int n;
  double min, median, p99, p999, max, mean;
};

template <typename Obs, typename Op>
Row measure(const char* method, const char* kind, Obs& obs, const Op& op, int calls) {
  obs.configure(ObserverSettings{}, 1e-3);
  obs.reset(tip_load_shape(op, 0.1), tip_load_shape(op, 0.0));
  Measurement m;
  m.theta = 0.62;
  m.theta_d = 0.0;
  std::vector<double> dt(calls);
  for (int k = 0; k < 2000; ++k) (void)obs.step(m, 1.0, 0.5);  // warm-up
  for (int k = 0; k < calls; ++k) {
    const double t = k * 1e-3;
    m.theta = 0.62 * std::cos(2.827 * t);
    m.theta_d = -0.62 * 2.827 * std::sin(2.827 * t);
    const auto t0 = std::chrono::steady_clock::now();
    const ObserverStatus s = obs.step(m, 10.0 * std::sin(t), 5.0 * std::cos(t));
    const auto t1 = std::chrono::steady_clock::now();
    if (s != ObserverStatus::Ok) std::fprintf(stderr, "step failed\n");
    dt[k] = std::chrono::duration<double, std::micro>(t1 - t0).count();
  }
  std::vector<double> s = dt;
  std::sort(s.begin(), s.end());
  auto q = [&](double p) { return s[std::min<std::size_t>(s.size() - 1, static_cast<std::size_t>(p * (s.size() - 1)))]; };
  double mean = 0;
  for (double v : dt) mean += v;
  mean /= dt.size();
  return {method, kind, op.dofs(), s.front(), q(0.5), q(0.99), q(0.999), s.back(), mean};
}

template <int N>
Row fixed_cheb(const Model& model, int calls) {
  const ChebyshevOperator<double, N> op(1.0);
  PdeObserver<double, N> obs(model, op);
  return measure("chebyshev", "fixed", obs, op, calls);
}
}  // namespace

int main(int argc, char** argv) {
  int calls = 20000;
  std::string csv;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--calls") && i + 1 < argc) calls = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--calls K] [--csv FILE]\n", argv[0]);
      return 1;
    }
  }
  const Model model;
  std::vector<Row> rows;
  for (int n : {8, 16, 24, 32, 48}) {
    const ChebyshevOperator<double> op(1.0, n);
    PdeObserver<double> obs(model, op);
    rows.push_back(measure("chebyshev", "dynamic", obs, op, calls));
  }
  rows.push_back(fixed_cheb<8>(model, calls));
  rows.push_back(fixed_cheb<16>(model, calls));
  rows.push_back(fixed_cheb<20>(model, calls));
  rows.push_back(fixed_cheb<24>(model, calls));
  rows.push_back(fixed_cheb<32>(model, calls));
  for (int n : {16, 32, 64}) {
    const FiniteDifferenceOperator<double> op(1.0, n);
    PdeObserver<double> obs(model, op);
    rows.push_back(measure("fd", "dynamic", obs, op, calls));
  }
  std::printf("PdeObserver::step() latency, %d calls each, %u hardware threads (us)\n", calls,
              std::thread::hardware_concurrency());
  std::printf("%-10s %-8s %4s %8s %8s %8s %8s %8s %8s\n", "method", "size", "N", "min", "median", "p99", "p99.9", "max",
              "mean");
  for (const Row& r : rows)
    std::printf("%-10s %-8s %4d %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f\n", r.method.c_str(), r.size_kind.c_str(), r.n, r.min,
                r.median, r.p99, r.p999, r.max, r.mean);
  if (!csv.empty()) {
    std::ofstream o(csv);
    o << "method,size,N,min_us,median_us,p99_us,p999_us,max_us,mean_us\n";
    for (const Row& r : rows)
      o << r.method << ',' << r.size_kind << ',' << r.n << ',' << r.min << ',' << r.median << ',' << r.p99 << ',' << r.p999
        << ',' << r.max << ',' << r.mean << '\n';
  }
  return 0;
}
