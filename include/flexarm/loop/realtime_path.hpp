#pragma once
/// @file realtime_path.hpp
/// The real-time part of one sample of the sampled loop (Table 2 at t = nT) as one object:
/// sensor processing -> controller step -> actuator limits -> observer step. The sampled
/// simulation (src/loop/closed_loop.cpp), flexarm-rt, the benchmarks and the fuzz target all run this
/// class; loop/assembly.hpp builds it from a configuration (docs/architecture.md, docs/embedding.md).
///
///   RealTimePath<20> rt(observer_model, controller_model, ChebyshevOperator<double, 20>(l)); // not RT
///   rt.configure(realtime_settings(cfg), T);   // not RT: picks the blocks, allocates, may throw
///   rt.reset(w_hat0, v_hat0);                   // RT
///   every period:  const auto o = rt.step(t, theta, thd, w, v, ref.evaluate(t));
///                  actuate(o.u.tau, o.u.F_b);   // always finite, within the actuator limits
///
/// The blocks (observer: PDE | modal | none; controller: MPOC | PDS | LQG | open loop) are
/// chosen once in configure() and held in std::variant members: step() dispatches with
/// std::visit (a jump table, no virtual call, no allocation).
///
/// step() is noexcept, allocation-free (tests/realtime/test_realtime_path.cpp), bounded: the
/// sensor's w''' estimate (one or four dot products of length N), the controller (MPOC: two
/// N x N matrix-vector products, O(1) law), the actuator limits (O(1)), the observer (PDE: one
/// N x N product, one LU solve of size N, O(N) updates). The command is computed before the
/// observer step, which only prepares the next sample: a caller that wants the command out first
/// uses measure() + command() + advance_observer().
///
/// Faults: a non-finite measurement or estimate makes the controller return its safe command
/// (the last finite one, or zero with fault_action zero) with u.fault != Ok, and the observer
/// reject the sample (state unchanged, observer != Ok). So does a measurement outside the
/// configured plausibility limits (faults.*: MeasurementOutOfRange, observer RejectedMeasurement),
/// and an estimate beyond faults.estimate_max (observer Diverged, controller EstimateOutOfRange).
/// As a last guard command() replaces a non-finite command by zero with fault CommandReplaced,
/// so that the actuator never sees NaN whatever the controller does.
///
/// Build time: the constructor, configure(), command() and advance_observer() (which instantiate
/// every block) are defined in loop/realtime_path_impl.hpp and compiled once in the library for
/// N = Eigen::Dynamic (flexarm_rt_core, src/loop/realtime_path.cpp) and N = 20 (flexarm_rt,
/// src/loop/realtime_path_fixed.cpp: link flexarm::flexarm_rt for it). Code that needs another N, or that must
/// compile the blocks with its own flags (tests/realtime: Eigen's malloc guard), includes
/// realtime_path_impl.hpp instead of this header.
///
/// In a real embedding the `sensor` stage is what turns raw readings into a Measurement; here it
/// is SensorModel (exact or noisy, quantised, delayed, and the w''' estimators) applied to the
/// beam state given to step(), as in the simulation.
#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include "flexarm/control/actuator_limits.hpp"
#include "flexarm/control/controller.hpp"
#include "flexarm/control/lqg.hpp"
#include "flexarm/control/mpoc.hpp"
#include "flexarm/control/pds.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/loop/block_kind.hpp"
#include "flexarm/loop/open_loop.hpp"
#include "flexarm/observer/modal_observer.hpp"
#include "flexarm/observer/no_observer.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/spatial_operator.hpp"
#include "flexarm/sensors/measurement.hpp"
#include "flexarm/sensors/sensor_model.hpp"

namespace flexarm {

/// Everything the path's blocks are configured with (loop/assembly.hpp fills it from a config).
struct RealTimePathSettings {
  ObserverKind observer = ObserverKind::Pde;
  ObserverSettings observer_settings;
  ControllerKind controller = ControllerKind::Mpoc;
  // each registered controller's settings (loop/block_kind.hpp, FLEXARM_CONTROLLERS)
#define FLEXARM_CONTROLLER_SETTINGS(kind, word, block, settings, member, from_config) settings member;
  FLEXARM_CONTROLLERS(FLEXARM_CONTROLLER_SETTINGS)
#undef FLEXARM_CONTROLLER_SETTINGS
  SensorSettings sensors;
  ActuatorLimitSettings actuators;
};

template <int N = Eigen::Dynamic>
class RealTimePath {
 public:
  using Op = SpatialOperator<double, N>;
  using DofVector = typename Op::DofVector;
  using Observer = std::variant<PdeObserver<double, N>, ModalObserver<double, N>, NoObserver<double, N>>;
  /// The registered controllers' blocks (loop/block_kind.hpp, FLEXARM_CONTROLLERS), in their
  /// order, then std::monostate: ControllerKind::External (no sampled law).
#define FLEXARM_CONTROLLER_BLOCK(kind, word, block, settings, member, from_config) typename detail::unparen<void block>::type,
  using Controller = std::variant<FLEXARM_CONTROLLERS(FLEXARM_CONTROLLER_BLOCK) std::monostate>;
#undef FLEXARM_CONTROLLER_BLOCK
  /// What the controller returned, its own output type (diagnostics for the record);
  /// ControlCommand also for "no sampled law" (External) before any command.
  using Diagnostics = std::variant<ControlCommand, MpocOutput>;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  /// The command of one sample after the actuator limits.
  struct Command {
    double tau = 0, F_b = 0;                       ///< what the actuators deliver (finite, limited)
    ControllerFault fault = ControllerFault::Ok;  ///< the controller's fault flag
    int saturated = 0;                             ///< ActuatorLimits bits that acted
    Diagnostics diagnostics;                       ///< the controller's own output (before the limits)
  };
  struct Output {
    Measurement m;                                  ///< the processed measurement
    Command u;                                      ///< command (finite) and fault flag
    ObserverStatus observer = ObserverStatus::Ok;  ///< status of the observer step of this sample
  };

  /// The observer's and the controller's model and the operator (the estimate's grid). Not RT.
  RealTimePath(const Model& observer_model, const Model& controller_model, const Op& op);
  /// One model for both. Not RT.
  RealTimePath(const Model& nominal, const Op& op) : RealTimePath(nominal, nominal, op) {}

  /// Choose, validate, allocate and prefactorise the blocks for the period T. Throws
  /// std::invalid_argument naming the key. Not RT.
  void configure(const RealTimePathSettings& s, double T);
  /// The PDE observer and MPOC (the paper's Table 2), no actuator limits. Not RT, may throw.
  void configure(const ObserverSettings& os, const MpocSettings& ms, const SensorSettings& ss, double T) {
    RealTimePathSettings s;
    s.observer_settings = os;
    s.mpoc = ms;
    s.sensors = ss;
    configure(s, T);
  }

  /// Initial estimate; controller back to its configured state, actuators at rest. RT-safe.
  template <typename V1, typename V2>
  void reset(const Eigen::MatrixBase<V1>& w_hat, const Eigen::MatrixBase<V2>& v_hat) noexcept {
    std::visit([&](auto& o) { o.reset(w_hat, v_hat); }, observer_);
    std::visit([](auto& c) {
      if constexpr (!std::is_same_v<std::decay_t<decltype(c)>, std::monostate>) c.reset();
    }, controller_);
    limits_.reset();
  }

  /// One sample at time t: measure the beam state (theta, thd, nodal w, v), compute the command
  /// held over the period, then advance the observer over the period with it. RT-safe.
  /// w, v: contiguous vectors (VectorXd, Matrix<double, N, 1>, segments, Plant::w()).
  template <typename V1, typename V2>
  Output step(double t, double theta, double theta_d, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
              const ReferenceSample& ref) noexcept {
    Output o;
    o.m = measure(theta, theta_d, w, v);
    o.u = command(t, o.m, ref);
    o.observer = advance_observer(o.m, o.u.tau, o.u.F_b);
    return o;
  }
  /// The same at t = 0 (for controllers that do not read the time). RT-safe.
  template <typename V1, typename V2>
  Output step(double theta, double theta_d, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
              const ReferenceSample& ref) noexcept {
    return step(0.0, theta, theta_d, w, v, ref);
  }

  /// Sensor processing (and, with observer none, the exact state the controller will see). RT-safe.
  template <typename V1, typename V2>
  Measurement measure(double theta, double theta_d, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                      double theta_dd = std::numeric_limits<double>::quiet_NaN()) noexcept {
    static_assert(is_contiguous_vector<V1>::value && is_contiguous_vector<V2>::value,
                  "RealTimePath: pass contiguous double vectors (no temporary may be made in the RT path)");
    observe_state(w, v);
    return sensor_.measure(theta, theta_d, w, v, theta_dd);
  }
  /// With given noise factors (sample-and-hold noise of a continuous law: no draw, no delay). RT-safe.
  template <typename V1, typename V2>
  Measurement measure_with_noise(double theta, double theta_d, const Eigen::MatrixBase<V1>& w,
                                 const Eigen::MatrixBase<V2>& v, double theta_dd, const NoiseFactors& f) noexcept {
    observe_state(w, v);
    return sensor_.measure_with_noise(theta, theta_d, w, v, theta_dd, f);
  }

  /// The deadline-critical half of step(): the controller's command for measurement m at time t,
  /// guarded against NaN and limited by the actuators. Call advance_observer() afterwards in the
  /// same period. RT-safe.
  Command command(double t, const Measurement& m, const ReferenceSample& ref) noexcept;
  /// The same at t = 0. RT-safe.
  Command command(const Measurement& m, const ReferenceSample& ref) noexcept { return command(0.0, m, ref); }
  /// The controller block alone on a given input (an estimate of the caller's own, logged data):
  /// its own output, without the NaN guard and the actuator limits that command() adds
  /// (saturated = 0). With ControllerKind::External: a zero command. RT-safe.
  Command controller_step(const ControllerInput<double, N>& in) noexcept;

  /// The second half: advance the observer over the period with the applied inputs. RT-safe.
  ObserverStatus advance_observer(const Measurement& m, double tau, double F_b) noexcept;
  /// The same with a command (anything with tau and F_b). RT-safe.
  template <typename U>
  ObserverStatus advance_observer(const Measurement& m, const U& u) noexcept {
    return advance_observer(m, u.tau, u.F_b);
  }

  /// The estimate the controller sees (the exact state with observer none). RT-safe.
  const DofVector& w_hat() const noexcept {
    return std::visit([](const auto& o) -> const DofVector& { return o.w_hat(); }, observer_);
  }
  const DofVector& v_hat() const noexcept {
    return std::visit([](const auto& o) -> const DofVector& { return o.v_hat(); }, observer_);
  }
  double w_tip_hat() const noexcept { return w_hat()(op_.dofs() - 1); }
  /// The observer's tip injection of its last step. RT-safe.
  double u_ob() const noexcept {
    return std::visit([](const auto& o) { return double(o.u_ob()); }, observer_);
  }
  /// The injection a controller sees for measurement m. RT-safe.
  double injection(const Measurement& m) const noexcept {
    return std::visit([&](const auto& o) { return double(o.injection(m)); }, observer_);
  }
  bool has_observer() const noexcept { return !std::holds_alternative<NoObserver<double, N>>(observer_); }

  /// Whether the controller reads the observer's estimate (MPOC); the LQG, PDS and open loop do
  /// not, so their linear state leaves the observer out (it does not act on the command). RT-safe.
  bool controller_reads_estimate() const noexcept {
    return std::holds_alternative<MpocController<double, N>>(controller_);
  }
  /// Analysis only, NOT real-time (allocates): the state of the path that the next sample
  /// reads, x = [observer state (when the controller reads the estimate); controller state]
  /// (the blocks' linear_state()), for the finite-difference linearisation of the loop
  /// (linearize_realtime_path, loop/linear_analysis.hpp; docs/lqg.md "Linearising the real-time
  /// path"). Not part of it: the sensor (noise, quantisation, delay: modelled by the analysis),
  /// the actuators' rate-limit memory and the held commands (used on a fault only). Throws
  /// std::invalid_argument for a controller that reads the estimate with observer.type none (its
  /// estimate is the plant's state, not a function of the five outputs).
  Eigen::VectorXd linear_state() const;
  /// Sets the state of linear_state(); the blocks continue as running ones, and the actuators'
  /// rate-limit memory is cleared (the slew limit is inactive for a small step from rest).
  /// Analysis only, NOT real-time; throws std::invalid_argument on a wrong size.
  void set_linear_state(const Eigen::VectorXd& x);

  const Op& op() const noexcept { return op_; }
  const Observer& observer() const noexcept { return observer_; }
  const Controller& controller() const noexcept { return controller_; }
  Observer& observer() noexcept { return observer_; }
  Controller& controller() noexcept { return controller_; }
  /// The block of type B, or nullptr (std::get_if). RT-safe.
  template <typename B> const B* observer_if() const noexcept { return std::get_if<B>(&observer_); }
  template <typename B> B* observer_if() noexcept { return std::get_if<B>(&observer_); }
  template <typename B> const B* controller_if() const noexcept { return std::get_if<B>(&controller_); }
  template <typename B> B* controller_if() noexcept { return std::get_if<B>(&controller_); }
  const SensorModel& sensor() const noexcept { return sensor_; }
  SensorModel& sensor() noexcept { return sensor_; }

 private:
  template <typename V1, typename V2>
  void observe_state(const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
    if (auto* none = std::get_if<NoObserver<double, N>>(&observer_)) none->observe_state(w, v);
  }

  Model observer_model_, controller_model_;
  Op op_;
  SpatialOperator<double> op_dyn_;
  SensorModel sensor_;
  Observer observer_;
  Controller controller_;
  ActuatorLimits limits_;
};

// compiled in the library: run-time size in flexarm_rt_core (src/loop/realtime_path.cpp), N = 20 in
// flexarm_rt (src/loop/realtime_path_fixed.cpp); FLEXARM_COMPILE_BLOCKS_LOCALLY (tests/realtime,
// under Eigen's malloc guard) instantiates them in the including file instead
#ifndef FLEXARM_COMPILE_BLOCKS_LOCALLY
extern template class RealTimePath<Eigen::Dynamic>;
extern template class RealTimePath<20>;
#endif

}  // namespace flexarm
