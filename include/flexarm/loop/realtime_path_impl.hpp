#pragma once
/// @file realtime_path_impl.hpp
/// The members of RealTimePath that instantiate the blocks (loop/realtime_path.hpp, "Build
/// time"). The library compiles them for N = Eigen::Dynamic and 20 (src/loop/realtime_path.cpp);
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
  sensor_.configure(op_dyn_, s.sensors, T);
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
  // the registered controller of s.controller (loop/block_kind.hpp, FLEXARM_CONTROLLERS)
  auto choose = [&](auto tag, const auto& settings) {  // tag: unparen<void (block)>
    using B = typename decltype(tag)::type;
    if constexpr (std::is_constructible_v<B, const Model&, const Op&>)
      controller_.template emplace<B>(controller_model_, op_).configure(settings, T);
    else
      controller_.template emplace<B>().configure(settings, T);
  };
  switch (s.controller) {
#define FLEXARM_CONTROLLER_CASE(kind, word, block, settings, member, from_config) \
  case ControllerKind::kind:                                                    \
    choose(detail::unparen<void block>{}, s.member);                          \
    break;
    FLEXARM_CONTROLLERS(FLEXARM_CONTROLLER_CASE)
#undef FLEXARM_CONTROLLER_CASE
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

namespace detail {
// the blocks with no linear state (analysis only): no sampled law, open loop, observer none
template <typename B, int N>
constexpr bool stateless_block_v = std::is_same_v<B, std::monostate> || std::is_same_v<B, OpenLoopController> ||
                                   std::is_same_v<B, NoObserver<double, N>>;
template <int N, typename B>
Eigen::VectorXd block_linear_state(const B& b) {
  if constexpr (stateless_block_v<B, N>) {
    (void)b;
    return Eigen::VectorXd();
  } else {
    return b.linear_state();
  }
}
template <int N, typename B>
void set_block_linear_state(B& b, const Eigen::VectorXd& x) {
  if constexpr (stateless_block_v<B, N>) {
    (void)b;
    if (x.size() != 0) throw std::invalid_argument("RealTimePath::set_linear_state: wrong size");
  } else {
    b.set_linear_state(x);
  }
}
}  // namespace detail

template <int N>
Eigen::VectorXd RealTimePath<N>::linear_state() const {
  const bool with_observer = controller_reads_estimate();
  if (with_observer && !has_observer())
    throw std::invalid_argument("observer.type: the linearisation of the real-time path needs an observer (pde or modal) "
                                "for a controller that reads the estimate (got none)");
  auto state = [](const auto& b) { return detail::block_linear_state<N>(b); };
  const Eigen::VectorXd xo = with_observer ? std::visit(state, observer_) : Eigen::VectorXd();
  const Eigen::VectorXd xc = std::visit(state, controller_);
  Eigen::VectorXd x(xo.size() + xc.size());
  x << xo, xc;
  return x;
}

template <int N>
void RealTimePath<N>::set_linear_state(const Eigen::VectorXd& x) {
  auto size = [](const auto& b) { return detail::block_linear_state<N>(b).size(); };
  const Eigen::Index no = controller_reads_estimate() ? std::visit(size, observer_) : 0;
  const Eigen::Index nc = std::visit(size, controller_);
  if (x.size() != no + nc) throw std::invalid_argument("RealTimePath::set_linear_state: wrong size");
  if (no > 0) std::visit([&](auto& o) { detail::set_block_linear_state<N>(o, x.head(no)); }, observer_);
  std::visit([&](auto& c) { detail::set_block_linear_state<N>(c, x.tail(nc)); }, controller_);
  limits_.reset();
}

}  // namespace flexarm
