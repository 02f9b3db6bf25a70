// Validation (src/config/schema.hpp): the ranges of every key and the rules between keys, the
// only place they live. The enumerated options arrive as enums (the loader rejects other words),
// so the rules below compare enums. Blocks keep only their own invariants (their configure()).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "config/schema.hpp"
#include "flexarm/model/parameters.hpp"

namespace flexarm::config {

namespace {

// Validation.

class Validator {
 public:
  Validator(const SimulationConfig& c, const std::map<std::string, Location>* where, std::string source)
      : c_(c), where_(where), source_(std::move(source)) {}

  void run() {
    // finite numbers (programmatic configs; the loader already rejects non-finite text)
    SimulationConfig copy = c_;
    for (const Field& f : fields())
      if (f.kind == Kind::Real) {
        const double v = *static_cast<const double*>(f.get(copy));
        require(std::isfinite(v), f.path, "must be a finite number (got " + format_number(v) + ")");
      }

    // plant: reuse the model's checks
    try {
      const Model model(c_.plant);
      (void)model;
    } catch (const ParameterError& e) {
      std::string msg = e.what();
      std::string key = msg.substr(0, msg.find(' '));
      if (key.rfind("plant.", 0) == 0) {
        msg = msg.substr(key.size() + 1);
      } else {
        key = "plant";
      }
      bad(key, msg);
    }

    const auto& d = c_.discretization;
    const int nmax = d.method == SpatialMethod::Chebyshev ? 64 : 4096;
    require(d.nodes >= 4 && d.nodes <= nmax, "discretization.nodes",
            "must be in [4, " + std::to_string(nmax) + "] for method " + word("discretization.method") + " (got " + std::to_string(d.nodes) + ")");

    const auto& in = c_.integrator;
    require(in.rtol > 0 && in.rtol < 1, "integrator.rtol", "must be > 0 and < 1 (got " + format_number(in.rtol) + ")");
    require(in.rtol >= 1e-14, "integrator.rtol",
            "must be >= 1e-14 (below round-off IDA cannot meet it) (got " + format_number(in.rtol) + ")");
    require(in.atol > 0, "integrator.atol", "must be > 0 (got " + format_number(in.atol) + ")");
    require(in.atol < 1, "integrator.atol", "must be < 1 (an absolute error of 1 m or 1 rad) (got " + format_number(in.atol) + ")");
    require(in.max_order >= 1 && in.max_order <= 5, "integrator.max_order",
            "must be in [1, 5] (got " + std::to_string(in.max_order) + ")");
    require(in.max_steps >= 1, "integrator.max_steps", "must be >= 1 (got " + std::to_string(in.max_steps) + ")");
    require(in.velocity_atol_scale > 0, "integrator.velocity_atol_scale",
            "must be > 0 (got " + format_number(in.velocity_atol_scale) + ")");
    require(in.step > 0 && std::isfinite(in.step), "integrator.step", "must be > 0 (got " + format_number(in.step) + ")");
    require(in.rho_inf >= 0 && in.rho_inf <= 1, "integrator.rho_inf", "must be in [0, 1] (got " + format_number(in.rho_inf) + ")");
    require(in.exp_max_level >= 0 && in.exp_max_level <= 24, "integrator.exp_max_level",
            "must be in [0, 24] (got " + std::to_string(in.exp_max_level) + ")");
    require(in.exp_max_substep > 0 && std::isfinite(in.exp_max_substep), "integrator.exp_max_substep",
            "must be > 0 (got " + format_number(in.exp_max_substep) + ")");
    if (in.type == IntegratorType::GeneralizedAlpha) {
      const double k = c_.sampling_period / in.step;
      require(in.step <= c_.sampling_period * (1 + 1e-12) && std::fabs(k - std::round(k)) <= 1e-9 * k, "integrator.step",
              "must divide sampling.period (" + format_number(c_.sampling_period) + " s) into a whole number of steps (got " +
                  format_number(in.step) + ")");
    }
    if (in.type == IntegratorType::GeneralizedAlpha || in.type == IntegratorType::Exponential) {
      // these steps integrate the arm's own unknowns only (auto takes IDA for such a law)
      const bool aux = (c_.controller == ControllerKind::Mpoc && c_.loop_mode == LoopMode::Continuous) ||
                       (c_.controller == ControllerKind::Pds && c_.pds.continuous && c_.pds.ki != 0);
      require(!aux, "integrator.type",
              "'" + word("integrator.type") + "' does not integrate a feedback law's own states (loop.mode continuous, or "
              "controller.pds.continuous with controller.pds.ki != 0): use 'ida' or 'auto'");
    }
    require(in.model == PlantModel::Full || (in.modes >= 1 && in.modes <= d.nodes), "plant.modes",
            "must be in [1, discretization.nodes = " + std::to_string(d.nodes) + "] (got " + std::to_string(in.modes) + ")");

    require(c_.sampling_period > 0, "sampling.period", "must be > 0 (got " + format_number(c_.sampling_period) + ")");
    require(c_.t_end > 0, "simulation.t_end", "must be > 0 (got " + format_number(c_.t_end) + ")");
    if (!(c_.sampling_period <= c_.t_end)) {
      const std::string msg = "must be <= simulation.t_end (got " + format_number(c_.sampling_period) + " > " +
                              format_number(c_.t_end) + ")";
      if (!location("sampling.period").line && location("simulation.t_end").line)
        fail(location("simulation.t_end"), "sampling.period", msg);
      bad("sampling.period", msg);
    }
    require(c_.output_every >= 1, "simulation.output_every", "must be >= 1 (got " + std::to_string(c_.output_every) + ")");
    require(c_.profile_every >= 1, "simulation.profile_every", "must be >= 1 (got " + std::to_string(c_.profile_every) + ")");

    const auto& r = c_.reference;
    require(r.duration > 0, "reference.duration", "must be > 0 (got " + format_number(r.duration) + ")");
    require(r.spin_time > 0, "reference.spin_time", "must be > 0 (got " + format_number(r.spin_time) + ")");
    check_extensions();

    const auto& ob = c_.observer;
    require(ob.settings.modes >= 1 && ob.settings.modes <= c_.discretization.nodes, "observer.modes",
            "must be in [1, discretization.nodes] (got " + std::to_string(ob.settings.modes) + ")");
    require(ob.type != ObserverKind::Modal || !ob.settings.paper_injection, "observer.injection",
            "the modal observer supports only 'pd' (got '" + word("observer.injection") + "')");
    require(ob.settings.kp >= 0, "observer.kp", "must be >= 0 (got " + format_number(ob.settings.kp) + ")");
    require(ob.settings.kd >= 0, "observer.kd", "must be >= 0 (got " + format_number(ob.settings.kd) + ")");
    require(ob.settings.rho_inf >= 0 && ob.settings.rho_inf <= 1, "observer.rho_inf",
            "must be in [0, 1] (got " + format_number(ob.settings.rho_inf) + ")");
    require(ob.settings.substeps >= 1 && ob.settings.substeps <= 1000, "observer.substeps",
            "must be in [1, 1000] (got " + std::to_string(ob.settings.substeps) + ")");
    require(ob.settings.epsilon > 0, "observer.epsilon", "must be > 0 (got " + format_number(ob.settings.epsilon) + ")");
    require(std::abs(c_.w_tip_hat0) < c_.plant.length, "initial.w_tip_hat",
            "must be smaller than plant.length in magnitude (got " + format_number(c_.w_tip_hat0) + ")");
    check_faults();

    const auto& se = c_.sensors;
    require(se.sigma >= 0, "sensors.sigma", "must be >= 0 (got " + format_number(se.sigma) + ")");
    for (const auto& [key, v] : {std::pair<const char*, double>{"sensors.noise.theta", se.sigma_theta},
                                 {"sensors.noise.theta_d", se.sigma_theta_d},
                                 {"sensors.noise.w_tip", se.sigma_w_tip},
                                 {"sensors.noise.w_tip_d", se.sigma_w_tip_d},
                                 {"sensors.noise.w3", se.sigma_w3}})
      require(std::isfinite(v) && v >= 0, key, "must be >= 0 (got " + format_number(v) + ")");
    require(se.gauge_spacing > 0 && (se.w3 != W3Source::StrainGauge || se.gauge_spacing < c_.plant.length), "sensors.gauge_spacing",
            "must be > 0 (and < plant.length for the strain gauge) (got " + format_number(se.gauge_spacing) + ")");
    require(se.difference_spacing > 0 && (se.w3 != W3Source::BackwardDifference || 3 * se.difference_spacing < c_.plant.length),
            "sensors.difference_spacing",
            "must be > 0 (and < plant.length / 3 for the backward difference) (got " + format_number(se.difference_spacing) + ")");
    check_inputs_and_identify();

    check_lqg();
    const auto& mp = c_.mpoc;
    const auto& ms = mp.settings;
    require(std::isfinite(ms.lambda_theta) && ms.lambda_theta > 0, "controller.mpoc.lambda_theta",
            "must be > 0 (got " + format_number(ms.lambda_theta) + ")");
    require(std::isfinite(ms.lambda_omega) && ms.lambda_omega > 0, "controller.mpoc.lambda_omega",
            "must be > 0 (got " + format_number(ms.lambda_omega) + ")");
    require(std::isfinite(ms.c_f) && ms.c_f >= 0, "controller.mpoc.c_f", "must be >= 0 (got " + format_number(ms.c_f) + ")");
    require(std::isfinite(ms.c_delta1) && ms.c_delta1 >= 0, "controller.mpoc.c_delta1",
            "must be >= 0 (got " + format_number(ms.c_delta1) + ")");
    require(std::isfinite(ms.c_delta2) && ms.c_delta2 >= 0, "controller.mpoc.c_delta2",
            "must be >= 0 (got " + format_number(ms.c_delta2) + ")");
    require(std::isfinite(ms.zeta1) && ms.zeta1 >= 0 && (ms.regularization != Regularization::Tanh || ms.zeta1 > 0), "controller.mpoc.zeta1",
            "must be >= 0 (> 0 with regularization 'tanh') (got " + format_number(ms.zeta1) + ")");
    require(std::isfinite(ms.zeta2) && ms.zeta2 >= 0 && (ms.regularization != Regularization::Tanh || ms.zeta2 > 0), "controller.mpoc.zeta2",
            "must be >= 0 (> 0 with regularization 'tanh') (got " + format_number(ms.zeta2) + ")");
    require(std::isfinite(ms.d_tau_bound) && ms.d_tau_bound >= 0, "controller.mpoc.d_tau_bound",
            "must be >= 0 (got " + format_number(ms.d_tau_bound) + ")");
    require(std::isfinite(ms.d_F_bound) && ms.d_F_bound >= 0, "controller.mpoc.d_F_bound",
            "must be >= 0 (got " + format_number(ms.d_F_bound) + ")");
    require(mp.discretization != MpocDiscretizationChoice::Implicit || c_.loop_mode == LoopMode::Sampled, "controller.mpoc.discretization",
            "'implicit' is a sampled law: needs loop.mode 'sampled'");
    require(mp.discretization != MpocDiscretizationChoice::Implicit || ms.regularization != Regularization::Tanh, "controller.mpoc.discretization",
            "'implicit' resolves the saturation layer or the set-valued sign: needs regularization 'saturation' or 'none'");
    require(std::isfinite(ms.reach_min1) && ms.reach_min1 >= 0, "controller.mpoc.reach_min1",
            "must be >= 0 (0: none) (got " + format_number(ms.reach_min1) + ")");
    require(std::isfinite(ms.reach_min2) && ms.reach_min2 >= 0, "controller.mpoc.reach_min2",
            "must be >= 0 (0: none) (got " + format_number(ms.reach_min2) + ")");
    require(std::isfinite(ms.reach_max1) && ms.reach_max1 >= 0 && (ms.reach_max1 == 0 || ms.reach_max1 >= ms.reach_min1),
            "controller.mpoc.reach_max1", "must be 0 (unbounded) or >= reach_min1 (got " + format_number(ms.reach_max1) + ")");
    require(std::isfinite(ms.reach_max2) && ms.reach_max2 >= 0 && (ms.reach_max2 == 0 || ms.reach_max2 >= ms.reach_min2),
            "controller.mpoc.reach_max2", "must be 0 (unbounded) or >= reach_min2 (got " + format_number(ms.reach_max2) + ")");
    require(std::isfinite(ms.equivalent_bandwidth) && ms.equivalent_bandwidth >= 0, "controller.mpoc.equivalent_bandwidth",
            "must be >= 0 (0: unfiltered) (got " + format_number(ms.equivalent_bandwidth) + ")");
    require(std::isfinite(ms.drift_bandwidth) && ms.drift_bandwidth >= 0, "controller.mpoc.drift_bandwidth",
            "must be >= 0 (0: no drift correction) (got " + format_number(ms.drift_bandwidth) + ")");
    require(std::isfinite(ms.layer_gain_max) && ms.layer_gain_max >= 0, "controller.mpoc.layer_gain_max",
            "must be >= 0 (0: unbounded) (got " + format_number(ms.layer_gain_max) + ")");
    require(std::isfinite(ms.root_damping), "controller.mpoc.root_damping",
            "must be finite (got " + format_number(ms.root_damping) + ")");
    const char* gain_keys[4] = {"controller.mpoc.adaptation.gain_M", "controller.mpoc.adaptation.gain_s1",
                                "controller.mpoc.adaptation.gain_s2", "controller.mpoc.adaptation.gain_m"};
    for (int i = 0; i < 4; ++i)
      require(std::isfinite(ms.adaptation.gain[i]) && ms.adaptation.gain[i] >= 0, gain_keys[i],
              "must be >= 0 (got " + format_number(ms.adaptation.gain[i]) + ")");
    require(ms.adaptation.lower > 0 && ms.adaptation.lower <= 1, "controller.mpoc.adaptation.lower",
            "must be in (0, 1] (a fraction of the nominal value) (got " + format_number(ms.adaptation.lower) + ")");
    require(std::isfinite(ms.adaptation.upper) && ms.adaptation.upper >= 1, "controller.mpoc.adaptation.upper",
            "must be >= 1 (a multiple of the nominal value) (got " + format_number(ms.adaptation.upper) + ")");
    require(c_.loop_mode == LoopMode::Sampled || c_.controller == ControllerKind::Mpoc, "loop.mode",
            "'continuous' is for controller.type 'mpoc' (PDS: controller.pds.continuous; none: sampled inputs)");
    require(c_.loop_mode == LoopMode::Sampled || c_.observer.type != ObserverKind::Modal, "loop.mode",
            "'continuous' supports observer.type 'pde' or 'none' (the modal observer is sampled only)");
    require(c_.loop_mode == LoopMode::Sampled || !c_.observer.settings.paper_injection, "loop.mode",
            "'continuous' supports only observer.injection 'pd' (the paper variant is explicit, sampled only)");
    require(c_.loop_mode == LoopMode::Sampled || c_.sensors.w3 == W3Source::Exact, "loop.mode",
            "'continuous' reads the plant's exact outputs (with sample-and-hold noise for sensors.type 'noisy'): "
            "use sensors.w3 'exact'");
    require(std::isfinite(c_.uncertainty.percent) && c_.uncertainty.percent > -90 && c_.uncertainty.percent < 900,
            "uncertainty.percent", "must be in (-90, 900) (got " + format_number(c_.uncertainty.percent) + ")");
    const std::pair<const char*, double> arm[] = {{"uncertainty.arm.rho_A", c_.uncertainty.arm_rho_A},
                                                  {"uncertainty.arm.EI", c_.uncertainty.arm_EI},
                                                  {"uncertainty.arm.tip_mass", c_.uncertainty.arm_tip_mass},
                                                  {"uncertainty.arm.hub_inertia", c_.uncertainty.arm_hub_inertia}};
    for (const auto& [key, f] : arm)
      require(std::isfinite(f) && f > 0.1 && f < 10, key, "must be in (0.1, 10) (got " + format_number(f) + ")");
    require(std::isfinite(c_.actuators.tau_max) && c_.actuators.tau_max >= 0, "actuators.tau_max",
            "must be >= 0 (0: unlimited) (got " + format_number(c_.actuators.tau_max) + ")");
    require(std::isfinite(c_.actuators.F_max) && c_.actuators.F_max >= 0, "actuators.F_max",
            "must be >= 0 (0: unlimited) (got " + format_number(c_.actuators.F_max) + ")");
    require(std::isfinite(c_.metrics.t_from) && c_.metrics.t_from >= 0, "metrics.t_from",
            "must be >= 0 (got " + format_number(c_.metrics.t_from) + ")");
    require(std::isfinite(c_.metrics.t_to) && c_.metrics.t_to >= c_.metrics.t_from, "metrics.t_to",
            "must be >= metrics.t_from (got " + format_number(c_.metrics.t_to) + ")");
    require(c_.metrics.tc_fraction > 0 && c_.metrics.tc_fraction < 1, "metrics.tc_fraction",
            "must be in (0, 1) (got " + format_number(c_.metrics.tc_fraction) + ")");
    require(std::isfinite(c_.disturbance.input_ratio) && std::abs(c_.disturbance.input_ratio) < 1, "disturbance.input_ratio",
            "must be in (-1, 1) (got " + format_number(c_.disturbance.input_ratio) + ")");
  }

  // model extensions, prescribed hub, internal models, rate limits, sensor delay and quantisation (docs/model.md)
  void check_extensions() const {
    require(c_.hub == HubMode::Free || c_.controller == ControllerKind::None, "plant.hub",
            "'prescribed' moves the hub along the reference: use controller.type 'none'");
    require(c_.hub == HubMode::Free || c_.inputs.tau == 0, "inputs.tau", "must be 0 with plant.hub 'prescribed' (the hub torque is an output)");
    const auto& im = c_.internal_model;
    require(im.kelvin_voigt >= 0, "internal_model.kelvin_voigt", "must be >= 0 (got " + format_number(im.kelvin_voigt) + ")");
    require(im.air_damping >= 0, "internal_model.air_damping", "must be >= 0 (got " + format_number(im.air_damping) + ")");
    const Parameters ob = apply_internal_model(c_.plant, c_, c_.observer.internal_model);
    require(c_.observer.type != ObserverKind::Modal || !ob.has_extensions(), "observer.internal_model",
            "the modal observer has only the paper's model: use 'paper' (or observer.type 'pde')");
    require(c_.observer.type != ObserverKind::Pde || !c_.observer.settings.paper_injection || !ob.has_extensions(), "observer.internal_model",
            "the paper's injection (observer.injection 'paper') runs with the paper's model only: use 'paper'");
    const auto& a = c_.actuators;
    require(a.tau_rate_max >= 0, "actuators.tau_rate_max", "must be >= 0 (0: unlimited) (got " + format_number(a.tau_rate_max) + ")");
    require(a.F_rate_max >= 0, "actuators.F_rate_max", "must be >= 0 (0: unlimited) (got " + format_number(a.F_rate_max) + ")");
    const bool in_residual = (c_.controller == ControllerKind::Mpoc && c_.loop_mode == LoopMode::Continuous) || (c_.controller == ControllerKind::Pds && c_.pds.continuous);
    if (in_residual) {
      const char* why = "acts per sample: not with a law inside the plant residual (loop.mode continuous, controller.pds.continuous)";
      require(a.tau_rate_max == 0, "actuators.tau_rate_max", why);
      require(a.F_rate_max == 0, "actuators.F_rate_max", why);
      require(!c_.sensors.additive, "sensors.noise.enabled",
              "the additive noise is for sampled laws: not with a law inside the plant residual (loop.mode continuous, "
              "controller.pds.continuous)");
    }
    const auto& se = c_.sensors;
    require(se.delay >= 0 && se.delay <= 100000, "sensors.delay", "must be in [0, 100000] samples (got " + std::to_string(se.delay) + ")");
    const std::pair<const char*, double> lsb[] = {{"sensors.quantisation.theta", se.lsb_theta},
                                                  {"sensors.quantisation.theta_d", se.lsb_theta_d},
                                                  {"sensors.quantisation.w_tip", se.lsb_w_tip},
                                                  {"sensors.quantisation.w_tip_d", se.lsb_w_tip_d},
                                                  {"sensors.quantisation.w3", se.lsb_w3}};
    for (const auto& [key, v] : lsb) require(v >= 0, key, "must be >= 0 (0: no quantisation) (got " + format_number(v) + ")");
    // sensors.filter.* (docs/sensors.md, "Anti-alias filters"): ranges of every channel's keys
    // (used or not); a filter is simulated between the samples of a sampled loop only
    const bool sampled = c_.loop_mode == LoopMode::Sampled && !(c_.controller == ControllerKind::Pds && c_.pds.continuous);
    for (int ch = 0; ch < kSensorChannels; ++ch) {
      const std::string key = std::string("sensors.filter.") + sensor_channel_name(ch);
      const AnalogFilterSettings& f = se.filter[ch];
      require(f.order >= 1 && f.order <= 4, key + ".order", "must be 1, 2, 3 or 4 (got " + std::to_string(f.order) + ")");
      require(std::isfinite(f.cutoff_hz) && f.cutoff_hz > 0, key + ".cutoff",
              "must be finite and > 0 Hz (got " + format_number(f.cutoff_hz) + ")");
      require(!f.active() || sampled, key + ".type",
              "an anti-alias filter needs a sampled loop: not with a law inside the plant residual (loop.mode continuous, "
              "controller.pds.continuous); use 'none'");
    }
    require(se.filter_substeps >= 1 && se.filter_substeps <= 1024, "sensors.filter.substeps",
            "must be in [1, 1024] (got " + std::to_string(se.filter_substeps) + ")");
    if (c_.loop_mode == LoopMode::Continuous && c_.controller == ControllerKind::Mpoc) {
      require(se.delay == 0, "sensors.delay", "the continuous loop reads the plant's exact outputs: use 0 (or loop.mode sampled)");
      for (const auto& [key, v] : lsb)
        require(v == 0, key, "the continuous loop reads the plant's exact outputs: use 0 (or loop.mode sampled)");
    }
  }

  // faults.* (docs/hardening.md)
  void check_faults() const {
    const auto& f = c_.faults;
    const std::pair<const char*, double> limits[] = {{"faults.theta_max", f.theta_max},
                                                     {"faults.theta_d_max", f.theta_d_max},
                                                     {"faults.w_tip_max", f.w_tip_max},
                                                     {"faults.w_tip_d_max", f.w_tip_d_max},
                                                     {"faults.estimate_max", f.estimate_max}};
    for (const auto& [key, v] : limits) require(v >= 0, key, "must be >= 0 (0: unchecked) (got " + format_number(v) + ")");
    require(f.estimate_max == 0 || std::abs(c_.w_tip_hat0) < f.estimate_max * c_.plant.length, "initial.w_tip_hat",
            "must be smaller than faults.estimate_max * plant.length = " + format_number(f.estimate_max * c_.plant.length) +
                " in magnitude (the initial estimate would count as diverged) (got " + format_number(c_.w_tip_hat0) + ")");
    require(std::abs(c_.theta0) <= f.theta_max || f.theta_max == 0, "initial.theta",
            "must be within faults.theta_max = " + format_number(f.theta_max) + " (got " + format_number(c_.theta0) + ")");
  }

  // inputs.type and its signals, identify.* (docs/config.md, docs/identification.md)
  void check_inputs_and_identify() const {
    const auto& in = c_.inputs;
    const double nyquist = 0.5 / c_.sampling_period;
    require(in.type != InputsType::File || !in.file.empty(), "inputs.type", "is 'file' but inputs.file is not set");
    require(in.type == InputsType::Auto || in.type == InputsType::File || in.file.empty(), "inputs.file",
            "is set but inputs.type is '" + word("inputs.type") + "' (use inputs.type file or auto, or remove inputs.file)");
    if (in.type == InputsType::Chirp) {
      const auto& ch = in.chirp;
      require(ch.f0 >= 0, "inputs.chirp.f0", "must be >= 0 (got " + format_number(ch.f0) + ")");
      require(ch.f1 >= 0, "inputs.chirp.f1", "must be >= 0 (got " + format_number(ch.f1) + ")");
      require(ch.duration > 0, "inputs.chirp.duration", "must be > 0 (got " + format_number(ch.duration) + ")");
      const std::string big = ch.f1 >= ch.f0 ? "inputs.chirp.f1" : "inputs.chirp.f0";
      require(std::max(ch.f0, ch.f1) < nyquist, big,
              "must be below the Nyquist frequency 1 / (2 sampling.period) = " + format_number(nyquist) + " Hz");
    }
    if (in.type == InputsType::Multisine) {
      const auto& ms = in.multisine;
      if (ms.frequencies.empty()) {
        require(ms.count >= 1, "inputs.multisine.count", "must be >= 1 (got " + std::to_string(ms.count) + ")");
        require(ms.f_min > 0, "inputs.multisine.f_min", "must be > 0 (got " + format_number(ms.f_min) + ")");
        require(ms.f_max >= ms.f_min, "inputs.multisine.f_max",
                "must be >= inputs.multisine.f_min (got " + format_number(ms.f_max) + ")");
        require(ms.f_max < nyquist, "inputs.multisine.f_max",
                "must be below the Nyquist frequency 1 / (2 sampling.period) = " + format_number(nyquist) + " Hz");
      }
      for (double f : ms.frequencies)
        require(f > 0 && f < nyquist, "inputs.multisine.frequencies",
                "every frequency must be > 0 and below the Nyquist frequency " + format_number(nyquist) + " Hz (got " +
                    format_number(f) + ")");
    }
    const auto& id = c_.identify;
    try {
      (void)parse_parameter_list(id.fit, "identify.fit");
    } catch (const std::invalid_argument& e) {
      bad("identify.fit", std::string(e.what()).substr(std::string("identify.fit: ").size()));
    }
    const std::pair<const char*, const std::vector<double>*> bounds[] = {{"identify.bounds.EI", &id.bounds.EI},
                                                                         {"identify.bounds.rho_A", &id.bounds.rho_A},
                                                                         {"identify.bounds.tip_mass", &id.bounds.tip_mass},
                                                                         {"identify.bounds.hub_inertia", &id.bounds.hub_inertia},
                                                                         {"identify.bounds.kelvin_voigt", &id.bounds.kelvin_voigt},
                                                                         {"identify.bounds.air_damping", &id.bounds.air_damping}};
    for (const auto& [key, b] : bounds)
      require(b->empty() || (b->size() == 2 && (*b)[0] > 0 && (*b)[0] < (*b)[1]), key,
              "must be [] (unbounded) or [lower, upper] with 0 < lower < upper");
    require(id.loss_scale > 0, "identify.loss_scale", "must be > 0 (got " + format_number(id.loss_scale) + ")");
    require(id.max_iterations >= 1, "identify.max_iterations", "must be >= 1 (got " + std::to_string(id.max_iterations) + ")");
    require(id.function_tolerance >= 0, "identify.function_tolerance", "must be >= 0");
    require(id.parameter_tolerance >= 0, "identify.parameter_tolerance", "must be >= 0");
    require(id.gradient_tolerance >= 0, "identify.gradient_tolerance", "must be >= 0");
    require(id.diff_step > 0 && id.diff_step <= 0.1, "identify.diff_step",
            "must be in (0, 0.1] (got " + format_number(id.diff_step) + ")");
    require(id.floor_factor >= 0 && id.floor_factor <= 1e6, "identify.floor_factor",
            "must be in [0, 1e6] (got " + format_number(id.floor_factor) + ")");
    require(id.max_relative_std > 0, "identify.max_relative_std", "must be > 0 (got " + format_number(id.max_relative_std) + ")");
    require(id.min_sensitivity >= 0, "identify.min_sensitivity", "must be >= 0 (got " + format_number(id.min_sensitivity) + ")");
    require(id.initial_trust_region > 0, "identify.initial_trust_region",
            "must be > 0 (got " + format_number(id.initial_trust_region) + ")");
    // the frequency start and the multi-start (docs/identification.md)
    require(id.init_modes >= 1 && id.init_modes <= 6, "identify.init_modes", "must be in [1, 6] (got " + std::to_string(id.init_modes) + ")");
    require(id.init_f_min >= 0 && id.init_f_min < nyquist, "identify.init_f_min",
            "must be >= 0 and below the Nyquist frequency " + format_number(nyquist) + " Hz (got " + format_number(id.init_f_min) + ")");
    require(id.starts >= 1 && id.starts <= 1000, "identify.starts", "must be in [1, 1000] (got " + std::to_string(id.starts) + ")");
    require(id.start_spread > 0 && id.start_spread < 1, "identify.start_spread",
            "must be in (0, 1) (got " + format_number(id.start_spread) + ")");
    require(id.jobs >= 1 && id.jobs <= 64, "identify.jobs", "must be in [1, 64] (got " + std::to_string(id.jobs) + ")");
  }

  Location location(const std::string& key) const {
    if (where_) {
      const auto it = where_->find(key);
      if (it != where_->end()) return it->second;
    }
    Location l;
    l.text = source_;
    return l;
  }
  [[noreturn]] void bad(const std::string& key, const std::string& msg) const { fail(location(key), key, msg); }
  // the word of an enumerated option's value, for messages
  std::string word(const char* key) const { return choice_word(*find_field(key), c_); }
  // controller.lqg.* (control/lqg.hpp): ranges here, the Riccati solvability in design_lqg
  void check_lqg() const {
    const auto& q = c_.lqg;
    require(q.modes >= 0 && (q.modes <= c_.discretization.nodes || c_.controller != ControllerKind::Lqg), "controller.lqg.modes",
            "must be in [0, discretization.nodes] with controller.type lqg (got " + std::to_string(q.modes) + ")");
    require(q.delay == 0 || q.delay == 1, "controller.lqg.delay", "must be 0 or 1 (got " + std::to_string(q.delay) + ")");
    const std::pair<const char*, double> nonneg[] = {
        {"controller.lqg.q_theta", q.q_theta},         {"controller.lqg.q_theta_d", q.q_theta_d},
        {"controller.lqg.q_w_tip", q.q_w_tip},         {"controller.lqg.q_w_tip_d", q.q_w_tip_d},
        {"controller.lqg.q_energy", q.q_energy},       {"controller.lqg.q_int_theta", q.q_int_theta},
        {"controller.lqg.q_int_w_tip", q.q_int_w_tip},
        {"controller.lqg.tau_max", q.tau_max},         {"controller.lqg.F_max", q.F_max}};
    for (const auto& [k, v] : nonneg) require(std::isfinite(v) && v >= 0, k, "must be finite and >= 0 (got " + format_number(v) + ")");
    const std::pair<const char*, double> pos[] = {
        {"controller.lqg.r_tau", q.r_tau},                 {"controller.lqg.r_F", q.r_F},
        {"controller.lqg.sigma_theta", q.sigma_theta},     {"controller.lqg.sigma_theta_d", q.sigma_theta_d},
        {"controller.lqg.sigma_w_tip", q.sigma_w_tip},     {"controller.lqg.sigma_w_tip_d", q.sigma_w_tip_d},
        {"controller.lqg.sigma_w3_tip", q.sigma_w3_tip},   {"controller.lqg.process_tau", q.process_tau},
        {"controller.lqg.process_F", q.process_F}};
    for (const auto& [k, v] : pos) require(std::isfinite(v) && v > 0, k, "must be finite and > 0 (got " + format_number(v) + ")");
    try {
      (void)parse_lqg_outputs(c_.lqg_outputs);
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      const std::string key = "controller.lqg.outputs";
      require(false, key, msg.rfind(key, 0) == 0 ? msg.substr(key.size() + (msg.size() > key.size() + 1 ? 1 : 0)) : msg);
    }
    require(c_.controller != ControllerKind::Lqg || c_.loop_mode == LoopMode::Sampled, "loop.mode", "controller.type 'lqg' is a sampled controller: use 'sampled'");
  }

  void require(bool ok, const std::string& key, const std::string& msg) const {
    if (!ok) bad(key, msg);
  }

 private:
  const SimulationConfig& c_;
  const std::map<std::string, Location>* where_;
  std::string source_;
};

}  // namespace

void validate(const SimulationConfig& c, const std::map<std::string, Location>* where, const std::string& source) {
  Validator(c, where, source).run();
}

std::vector<std::string> warnings(const SimulationConfig& c) {
  std::vector<std::string> out;
  auto number = [](const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return std::string(b);
  };
  if (c.controller == ControllerKind::Mpoc && c.loop_mode == LoopMode::Sampled &&
      c.mpoc.discretization == MpocDiscretizationChoice::Explicit && c.sampling_period > 5e-6)
    out.push_back("MPOC sampled with T = " + number("%g", c.sampling_period) +
                  " s and discretization explicit; with the light hub the Table 2 law diverges for T above a few microseconds "
                  "(docs/mpoc-sampling.md); discretization implicit (docs/mpoc-implicit.md) or loop.mode continuous");
  const double nyquist = 0.5 / c.sampling_period;
  for (int ch = 0; ch < kSensorChannels; ++ch) {
    const AnalogFilterSettings& f = c.sensors.filter[ch];
    if (f.active() && f.cutoff_hz > nyquist)
      out.push_back(std::string("sensors.filter.") + sensor_channel_name(ch) + ".cutoff = " + format_number(f.cutoff_hz) +
                    " Hz is above the Nyquist frequency 1 / (2 sampling.period) = " + format_number(nyquist) +
                    " Hz: the filter lets through what the sampler aliases (docs/sensors.md, \"Anti-alias filters\")");
  }
  return out;
}

void fail_key(const std::map<std::string, Location>* where, const std::string& source, const std::string& key,
              const std::string& msg) {
  Validator(SimulationConfig{}, where, source).bad(key, msg);
}

}  // namespace flexarm::config
