#pragma once
/// @file continuous_pds.hpp
/// Simulation side: the PDS law (control/pds.hpp) evaluated continuously inside the plant
/// residual (controller.pds.continuous: true). Not real-time.
#include <Eigen/Dense>

#include "flexarm/control/pds.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/plant/plant.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

/// PDS evaluated continuously inside the plant's residual, from the plant's own exact
/// sensor quantities; one auxiliary state (Int e) when ki != 0.
class ContinuousPds : public ContinuousFeedback {
 public:
  ContinuousPds(const PdsSettings& g, const Reference& ref, const Plant& plant) : g_(g), ref_(ref), plant_(plant) {}
  int aux_size() const override { return g_.ki != 0.0 ? 1 : 0; }
  /// Sample-and-hold measurement noise, as for the continuous MPOC (ContinuousMpoc::hold_noise):
  /// the law sees f q over the sample; the caller restarts the plant's history after each call.
  void hold_noise(const NoiseFactors& f) {
    f_ = f;
    noisy_ = true;
  }
  bool jumps_at_samples() const override { return noisy_; }
  void inputs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& tau, double& F_b, double* dtau,
              double* dF) override {
    const int n = plant_.dofs();
    const ReferenceSample r = ref_.evaluate(t);
    const auto& S = plant_.beam().op().stiffness;
    Measurement m = measurement_from_state(plant_.beam().op(), y);
    apply_noise(m, f_);  // all ones without noise
    const double z = aux_size() ? y(2 * n + 2) : 0.0;
    const PdsCommand c = pds_law(g_, m, r, z);
    tau = c.tau;
    F_b = c.F_b;
    if (dtau) {
      dtau[0] = -g_.kp * f_.theta;
      dtau[n + 1] = -g_.kd * f_.theta_d;
      if (aux_size()) dtau[2 * n + 2] = -g_.ki;
    }
    if (dF) {
      dF[n] += -g_.kpw * f_.w_tip;
      dF[2 * n + 1] += -g_.kdw * f_.w_tip_d;
      for (int k = 0; k < n; ++k) dF[1 + k] += g_.ksw * f_.w3_tip * S(n - 1, k);
    }
  }
  void aux_rhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> zdot,
               Eigen::MatrixXd* dz) override {
    if (!aux_size()) return;
    zdot(0) = f_.theta * y(0) - ref_.evaluate(t).r;  // the integral of the measured error
    if (dz) (*dz)(0, 0) = f_.theta;
  }

 private:
  PdsSettings g_;
  Reference ref_;
  const Plant& plant_;
  NoiseFactors f_;
  bool noisy_ = false;
};

}  // namespace flexarm
