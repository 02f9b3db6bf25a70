#pragma once
/// @file realtime_path.hpp
/// The real-time part of one sample of the sampled loop (src/closed_loop.cpp, Table 2 at t = nT)
/// as one object: sensor processing -> MPOC step -> PDE observer step. docs/embedding.md.
///
///   RealTimePath<20> rt(nominal, ChebyshevOperator<double, 20>(l));   // not RT (allocates)
///   rt.configure(observer_settings, mpoc_settings, sensor_settings, T); // not RT, may throw
///   rt.reset(w_hat0, v_hat0);                                          // RT
///   every period:  const RealTimePath<20>::Output o = rt.step(theta, thd, w, v, ref.evaluate(t));
///                  actuate(o.u.tau, o.u.F_b);                          // always finite
///
/// step() is noexcept, allocation-free (tests/realtime/test_realtime_path.cpp), bounded: the
/// sensor's w''' estimate (one or four dot products of length N), the controller (two N x N
/// matrix-vector products, O(1) law), the observer (one N x N product, one LU solve of size N,
/// O(N) updates). The command is computed before the observer step, which only prepares the
/// next sample: a caller that wants the command out first uses command() + advance_observer().
///
/// Faults: a non-finite measurement or estimate makes the controller return its safe command
/// (the last finite one, or zero with fault_action zero) with u.fault != 0, and the observer
/// reject the sample (state unchanged, observer != Ok). So does a measurement outside the
/// configured plausibility limits (MpocSettings::limits / ObserverSettings::limits, config
/// faults.*: fault 4, observer RejectedMeasurement), and an estimate beyond
/// faults.estimate_max (a diverged observer: observer Diverged, controller fault 5). As a last guard step() replaces a
/// non-finite command by zero and sets fault = 3 (cannot happen with MpocController; kept so that
/// the actuator never sees NaN whatever the controller does).
///
/// In a real embedding the `sensor` stage is what turns raw readings into a Measurement; here it
/// is SensorModel (exact or the paper's noise model, and the w''' estimators) applied to the
/// beam state given to step(), as in the simulation.
#include <Eigen/Dense>
#include <cmath>

#include "flexarm/control/mpoc.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/spatial_operator.hpp"
#include "flexarm/sensors/measurement.hpp"
#include "flexarm/sensors/sensor_model.hpp"

namespace flexarm {

template <int N = Eigen::Dynamic>
class RealTimePath {
 public:
  using Op = SpatialOperator<double, N>;
  using Observer = PdeObserver<double, N>;
  using Controller = MpocController<double, N>;
  using DofVector = typename Op::DofVector;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  struct Output {
    Measurement m;                                  ///< the processed measurement
    MpocOutput u;                                   ///< command (finite) and diagnostics, fault flag
    ObserverStatus observer = ObserverStatus::Ok;  ///< status of the observer step of this sample
  };

  /// The observer's and controller's model and operator (the estimate's grid). Not RT.
  RealTimePath(const Model& nominal, const Op& op)
      : observer_(nominal, op), controller_(nominal, op), op_dyn_(op.template cast<double, Eigen::Dynamic>()) {}

  /// Validate, allocate and prefactorise for the period T. Throws std::invalid_argument. Not RT.
  void configure(const ObserverSettings& os, const MpocSettings& ms, const SensorSettings& ss, double T) {
    sensor_.configure(op_dyn_, ss);
    observer_.configure(os, T);
    controller_.configure(ms, T);
  }

  /// Initial estimate; controller back to nominal parameters and a zero held command. RT-safe.
  template <typename V1, typename V2>
  void reset(const Eigen::MatrixBase<V1>& w_hat, const Eigen::MatrixBase<V2>& v_hat) noexcept {
    observer_.reset(w_hat, v_hat);
    controller_.reset();
  }

  /// One sample: measure the beam state (theta, thd, nodal w, v), compute the command held over
  /// the period, then advance the observer over the period with that command. RT-safe.
  /// w, v: contiguous vectors (VectorXd, Matrix<double, N, 1>, segments, Plant::w()).
  template <typename V1, typename V2>
  Output step(double theta, double theta_d, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
              const ReferenceSample& ref) noexcept {
    Output o;
    o.m = measure(theta, theta_d, w, v);
    o.u = command(o.m, ref);
    o.observer = observer_.step(o.m, o.u.tau, o.u.F_b);
    return o;
  }

  /// The deadline-critical half of step(): the command for measurement m (no observer step).
  /// Call advance_observer(m, u) afterwards in the same period. RT-safe.
  MpocOutput command(const Measurement& m, const ReferenceSample& ref) noexcept {
    MpocOutput u = controller_.step(m, ref, observer_.w_hat(), observer_.v_hat(), observer_.injection(m));
    if (!std::isfinite(u.tau) || !std::isfinite(u.F_b)) {  // never NaN to an actuator
      u.tau = 0;
      u.F_b = 0;
      u.fault = 3;
    }
    return u;
  }
  /// The second half: advance the observer over the period with the applied command. RT-safe.
  ObserverStatus advance_observer(const Measurement& m, const MpocOutput& u) noexcept {
    return observer_.step(m, u.tau, u.F_b);
  }
  /// Sensor processing only. RT-safe.
  template <typename V1, typename V2>
  Measurement measure(double theta, double theta_d, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
    static_assert(is_contiguous_vector<V1>::value && is_contiguous_vector<V2>::value,
                  "RealTimePath: pass contiguous double vectors (no temporary may be made in the RT path)");
    return sensor_.measure(theta, theta_d, w, v);
  }

  const Observer& observer() const noexcept { return observer_; }
  const Controller& controller() const noexcept { return controller_; }
  const SensorModel& sensor() const noexcept { return sensor_; }
  Observer& observer() noexcept { return observer_; }
  Controller& controller() noexcept { return controller_; }

 private:
  Observer observer_;
  Controller controller_;
  SpatialOperator<double> op_dyn_;
  SensorModel sensor_;
};

}  // namespace flexarm
