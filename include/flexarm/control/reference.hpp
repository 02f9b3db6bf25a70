#pragma once
/// @file reference.hpp
/// Joint-angle references theta_r(t) with their first two derivatives.
/// cosine: theta_r = c + a_r cos(omega_r t) (paper Section 5: c = 0); constant; quintic point-to-point move
/// (zero velocity and acceleration at both ends); spin_up: the spin-up manoeuvre of Kane, Ryan and
/// Banerjee (1987), theta = (W/Ts) (t^2/2 + (Ts/(2 pi))^2 (cos(2 pi t/Ts) - 1)) for t < Ts and
/// W (t - Ts/2) after (rate W reached at Ts with zero jerk at both ends). evaluate() is RT-safe.
#include <cmath>
#include <stdexcept>
#include <string>

#include "flexarm/numerics/ranges.hpp"

namespace flexarm {

struct ReferenceSample {
  double r = 0, rd = 0, rdd = 0;
};

class Reference {
 public:
  enum class Type { Cosine, Constant, Quintic, SpinUp };
  /// The declared ranges of reference.duration (quintic) and reference.spin_time (spin_up).
  static Range duration_range() { return above("reference.duration", 0); }
  static Range spin_time_range() { return above("reference.spin_time", 0); }
  /// theta_r = offset + amplitude cos(omega t) (offset 0: the paper's; offset = -amplitude: a start at rest)
  static Reference cosine(double amplitude, double omega, double offset = 0.0) {
    return Reference(Type::Cosine, amplitude, omega, offset, 0, 0, 1);
  }
  static Reference constant(double value) { return Reference(Type::Constant, 0, 0, value, 0, 0, 1); }
  /// move from `start` to `target` during [t0, t0 + duration]
  static Reference quintic(double start, double target, double t0, double duration) {
    check_range(duration_range(), duration);
    return Reference(Type::Quintic, 0, 0, start, target, t0, duration);
  }
  /// spin up to the rate `rate` [rad/s] during [0, duration] (Kane, Ryan and Banerjee 1987)
  static Reference spin_up(double rate, double duration) {
    check_range(spin_time_range(), duration);
    return Reference(Type::SpinUp, 0, rate, 0, 0, 0, duration);
  }
  Type type() const noexcept { return type_; }

  ReferenceSample evaluate(double t) const noexcept {
    ReferenceSample s;
    switch (type_) {
      case Type::Cosine:
        s.r = v0_ + a_ * std::cos(w_ * t);
        s.rd = -a_ * w_ * std::sin(w_ * t);
        s.rdd = -a_ * w_ * w_ * std::cos(w_ * t);
        break;
      case Type::Constant:
        s.r = v0_;
        break;
      case Type::Quintic: {
        const double tau = std::min(std::max((t - t0_) / T_, 0.0), 1.0);
        const double d = v1_ - v0_;
        const double p = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
        const double dp = 30 * tau * tau * (1 - 2 * tau + tau * tau);
        const double ddp = 60 * tau * (1 - 3 * tau + 2 * tau * tau);
        const bool inside = (t > t0_) && (t < t0_ + T_);
        s.r = v0_ + d * p;
        s.rd = inside ? d * dp / T_ : 0.0;
        s.rdd = inside ? d * ddp / (T_ * T_) : 0.0;
        break;
      }
      case Type::SpinUp: {
        const double pi = 3.14159265358979323846, k = w_ / T_, c = T_ / (2 * pi);
        if (t < T_) {
          s.r = k * (0.5 * t * t + c * c * (std::cos(t / c) - 1));
          s.rd = k * (t - c * std::sin(t / c));
          s.rdd = k * (1 - std::cos(t / c));
        } else {
          s.r = w_ * (t - 0.5 * T_);
          s.rd = w_;
          s.rdd = 0;
        }
        break;
      }
    }
    return s;
  }

 private:
  Reference(Type t, double a, double w, double v0, double v1, double t0, double T)
      : type_(t), a_(a), w_(w), v0_(v0), v1_(v1), t0_(t0), T_(T) {}
  Type type_;
  double a_, w_, v0_, v1_, t0_, T_;
};

}  // namespace flexarm
