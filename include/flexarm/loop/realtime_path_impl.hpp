#pragma once
/// @file realtime_path_impl.hpp
/// The members of RealTimePath that instantiate the blocks (loop/realtime_path.hpp, "Build
/// time"). The library compiles them for N = Eigen::Dynamic and 20 (src/realtime_path.cpp);
/// include this header for another N or to compile the blocks with your own flags.
#include "flexarm/loop/realtime_path.hpp"

namespace flexarm {

template <int N>
RealTimePath<N>::RealTimePath(const Model& observer_model, const Model& controller_model, const Op& op)
    : observer_model_(observer_model),
      controller_model_(controller_model),
      op_(op),
      op_dyn_(op.template cast<double, Eigen::Dynamic>()),
      observer_(std::in_place_type<PdeObserver<double, N>>, observer_model, op),
      controller_(std::in_place_type<MpocController<double, N>>, controller_model, op) {}

template <int N>
void RealTimePath<N>::configure(const RealTimePathSettings& s, double T) {
  sensor_.configure(op_dyn_, s.sensors);
  switch (s.observer) {
    case ObserverKind::Pde:
      observer_.template emplace<PdeObserver<double, N>>(observer_model_, op_);
      std::get<PdeObserver<double, N>>(observer_).configure(s.observer_settings, T);
      break;
    case ObserverKind::Modal:
      observer_.template emplace<ModalObserver<double, N>>(observer_model_, op_);
      std::get<ModalObserver<double, N>>(observer_).configure(s.observer_settings, T);
      break;
    case ObserverKind::None:
      observer_.template emplace<NoObserver<double, N>>(op_.dofs());
      break;
  }
  switch (s.controller) {
    case ControllerKind::Mpoc:
      controller_.template emplace<MpocController<double, N>>(controller_model_, op_);
      std::get<MpocController<double, N>>(controller_).configure(s.mpoc, T);
      break;
    case ControllerKind::Pds:
      controller_.template emplace<PdsController>().configure(s.pds, T);
      break;
    case ControllerKind::Lqg:
      controller_.template emplace<LqgController<double, N>>(controller_model_, op_);
      std::get<LqgController<double, N>>(controller_).configure(s.lqg, T);
      break;
    case ControllerKind::None:
      controller_.template emplace<OpenLoopController>().configure(s.open_loop, T);
      break;
    case ControllerKind::External:
      controller_.template emplace<std::monostate>();
      break;
  }
  limits_ = ActuatorLimits(s.actuators, T);
}

template <int N>
typename RealTimePath<N>::Command RealTimePath<N>::controller_step(const ControllerInput<double, N>& in) noexcept {
  Command out;
  std::visit(
      [&](auto& c) {
        using C = std::decay_t<decltype(c)>;
        if constexpr (!std::is_same_v<C, std::monostate>) {
          const auto r = c.step(in);
          out.tau = r.tau;
          out.F_b = r.F_b;
          out.fault = r.fault;
          out.diagnostics = r;  // MpocOutput, or a ControlCommand (LqgCommand is one)
        }
      },
      controller_);
  return out;
}

template <int N>
typename RealTimePath<N>::Command RealTimePath<N>::command(double t, const Measurement& m,
                                                         const ReferenceSample& ref) noexcept {
  Command out = controller_step(ControllerInput<double, N>{t, m, ref, w_hat(), v_hat(), injection(m)});
  if (!std::isfinite(out.tau) || !std::isfinite(out.F_b)) {  // never NaN to an actuator
    out.tau = 0;
    out.F_b = 0;
    out.fault = ControllerFault::CommandReplaced;
  }
  out.saturated = limits_.apply(out.tau, out.F_b);
  return out;
}

template <int N>
ObserverStatus RealTimePath<N>::advance_observer(const Measurement& m, double tau, double F_b) noexcept {
  return std::visit([&](auto& o) { return o.step(m, tau, F_b); }, observer_);
}

}  // namespace flexarm
