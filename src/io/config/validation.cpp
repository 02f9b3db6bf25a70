// Validation (src/io/config/schema.hpp): the range of every key and the rules between keys. A key's
// range is declared once (numerics/ranges.hpp): by the block that owns the key, next to its
// settings (visit_ranges, checked by the block's configure() too), or here for the keys no block
// owns (sampling, simulation, metrics, uncertainty, identify, ...); config_ranges lists them all
// and the validator checks that list. The rules between keys live here only. The enumerated
// options arrive as enums (the loader rejects other words), so the rules below compare enums.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "io/config/schema.hpp"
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

    // every declared range of a single key (config_ranges below)
    for (const auto& [r, v] : config_ranges(c_)) check(r, v);

    const auto& d = c_.discretization;
    const auto& in = c_.integrator;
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
    if (in.model == PlantModel::Modal) check(plant_modes_range(d.nodes), in.modes);

    if (!(c_.sampling_period <= c_.t_end)) {
      const std::string msg = "must be <= simulation.t_end (got " + format_number(c_.sampling_period) + " > " +
                              format_number(c_.t_end) + ")";
      if (!location("sampling.period").line && location("simulation.t_end").line)
        fail(location("simulation.t_end"), "sampling.period", msg);
      bad("sampling.period", msg);
    }
    check_extensions();

    const auto& ob = c_.observer;
    check(observer_modes_range(d.nodes), ob.settings.modes);
    require(ob.type != ObserverKind::Modal || !ob.settings.paper_injection, "observer.injection",
            "the modal observer supports only 'pd' (got '" + word("observer.injection") + "')");
    require(std::abs(c_.w_tip_hat0) < c_.plant.length, "initial.w_tip_hat",
            "must be smaller than plant.length in magnitude (got " + format_number(c_.w_tip_hat0) + ")");
    check_faults();

    const auto& se = c_.sensors;
    require(se.gauge_spacing > 0 && (se.w3 != W3Source::StrainGauge || se.gauge_spacing < c_.plant.length), "sensors.gauge_spacing",
            "must be > 0 (and < plant.length for the strain gauge) (got " + format_number(se.gauge_spacing) + ")");
    require(se.difference_spacing > 0 && (se.w3 != W3Source::BackwardDifference || 3 * se.difference_spacing < c_.plant.length),
            "sensors.difference_spacing",
            "must be > 0 (and < plant.length / 3 for the backward difference) (got " + format_number(se.difference_spacing) + ")");
    check_inputs_and_identify();

    check_lqg();
    const auto& mp = c_.mpoc;
    const auto& ms = mp.settings;
    visit_mpoc_rules(ms, [this](const char* key, bool holds, const char* rule, double v) {
      require(holds, key, std::string(rule) + " (got " + format_number(v) + ")");
    });
    require(mp.discretization != MpocDiscretizationChoice::Implicit || c_.loop_mode == LoopMode::Sampled, "controller.mpoc.discretization",
            "'implicit' is a sampled law: needs loop.mode 'sampled'");
    require(mp.discretization != MpocDiscretizationChoice::Implicit || ms.regularization != Regularization::Tanh, "controller.mpoc.discretization",
            "'implicit' resolves the saturation layer or the set-valued sign: needs regularization 'saturation' or 'none'");
    require(c_.loop_mode == LoopMode::Sampled || c_.controller == ControllerKind::Mpoc, "loop.mode",
            "'continuous' is for controller.type 'mpoc' (PDS: controller.pds.continuous; none: sampled inputs)");
    require(c_.loop_mode == LoopMode::Sampled || c_.observer.type != ObserverKind::Modal, "loop.mode",
            "'continuous' supports observer.type 'pde' or 'none' (the modal observer is sampled only)");
    require(c_.loop_mode == LoopMode::Sampled || !c_.observer.settings.paper_injection, "loop.mode",
            "'continuous' supports only observer.injection 'pd' (the paper variant is explicit, sampled only)");
    require(c_.loop_mode == LoopMode::Sampled || c_.sensors.w3 == W3Source::Exact, "loop.mode",
            "'continuous' reads the plant's exact outputs (with sample-and-hold noise for sensors.type 'noisy'): "
            "use sensors.w3 'exact'");
    require(std::isfinite(c_.metrics.t_to) && c_.metrics.t_to >= c_.metrics.t_from, "metrics.t_to",
            "must be >= metrics.t_from (got " + format_number(c_.metrics.t_to) + ")");
  }

  // model extensions, prescribed hub, internal models, rate limits, sensor delay and quantisation (docs/model.md)
  void check_extensions() const {
    require(c_.hub == HubMode::Free || c_.controller == ControllerKind::None, "plant.hub",
            "'prescribed' moves the hub along the reference: use controller.type 'none'");
    require(c_.hub == HubMode::Free || c_.inputs.tau == 0, "inputs.tau", "must be 0 with plant.hub 'prescribed' (the hub torque is an output)");
    const Parameters ob = apply_internal_model(c_.plant, c_, c_.observer.internal_model);
    require(c_.observer.type != ObserverKind::Modal || !ob.has_extensions(), "observer.internal_model",
            "the modal observer has only the paper's model: use 'paper' (or observer.type 'pde')");
    require(c_.observer.type != ObserverKind::Pde || !c_.observer.settings.paper_injection || !ob.has_extensions(), "observer.internal_model",
            "the paper's injection (observer.injection 'paper') runs with the paper's model only: use 'paper'");
    const auto& a = c_.actuators;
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
    const std::pair<const char*, double> lsb[] = {{"sensors.quantisation.theta", se.lsb_theta},
                                                  {"sensors.quantisation.theta_d", se.lsb_theta_d},
                                                  {"sensors.quantisation.w_tip", se.lsb_w_tip},
                                                  {"sensors.quantisation.w_tip_d", se.lsb_w_tip_d},
                                                  {"sensors.quantisation.w3", se.lsb_w3}};
    // sensors.filter.* (docs/sensors.md, "Anti-alias filters"): a filter is simulated between the
    // samples of a sampled loop only
    const bool sampled = c_.loop_mode == LoopMode::Sampled && !(c_.controller == ControllerKind::Pds && c_.pds.continuous);
    for (int ch = 0; ch < kSensorChannels; ++ch) {
      const std::string key = std::string("sensors.filter.") + sensor_channel_name(ch);
      require(!se.filter[ch].active() || sampled, key + ".type",
              "an anti-alias filter needs a sampled loop: not with a law inside the plant residual (loop.mode continuous, "
              "controller.pds.continuous); use 'none'");
    }
    if (c_.loop_mode == LoopMode::Continuous && c_.controller == ControllerKind::Mpoc) {
      require(se.delay == 0, "sensors.delay", "the continuous loop reads the plant's exact outputs: use 0 (or loop.mode sampled)");
      for (const auto& [key, v] : lsb)
        require(v == 0, key, "the continuous loop reads the plant's exact outputs: use 0 (or loop.mode sampled)");
    }
  }

  // faults.* (docs/hardening.md)
  void check_faults() const {
    const auto& f = c_.faults;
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
      visit_ranges(ch, [this](const Range& r, double v) { check(r, v); });
      const std::string big = ch.f1 >= ch.f0 ? "inputs.chirp.f1" : "inputs.chirp.f0";
      require(std::max(ch.f0, ch.f1) < nyquist, big,
              "must be below the Nyquist frequency 1 / (2 sampling.period) = " + format_number(nyquist) + " Hz");
    }
    if (in.type == InputsType::Multisine) {
      const auto& ms = in.multisine;
      if (ms.frequencies.empty()) {
        visit_ranges(ms, [this](const Range& r, double v) { check(r, v); });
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
    for (const auto& p : identifiable_parameters()) {
      const std::vector<double>& b = id.bounds.*p.bounds;
      require(b.empty() || (b.size() == 2 && b[0] > 0 && b[0] < b[1]), std::string("identify.bounds.") + p.name,
              "must be [] (unbounded) or [lower, upper] with 0 < lower < upper");
    }
    require(id.init_f_min >= 0 && id.init_f_min < nyquist, "identify.init_f_min",
            "must be >= 0 and below the Nyquist frequency " + format_number(nyquist) + " Hz (got " + format_number(id.init_f_min) + ")");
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
  // controller.lqg.* (control/lqg.hpp): the modes against the grid and the outputs here, the
  // Riccati solvability in design_lqg
  void check_lqg() const {
    const auto& q = c_.lqg;
    Range modes = lqg_modes_range(c_.discretization.nodes);
    if (c_.controller != ControllerKind::Lqg) {  // not designed: only the lower bound
      modes.hi = std::numeric_limits<double>::infinity();
      modes.note = nullptr;
    }
    check(modes, q.modes);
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
  void check(const Range& r, double v) const {
    if (!r.contains(v)) bad(r.name(), range_message(r, v));
  }

 private:
  const SimulationConfig& c_;
  const std::map<std::string, Location>* where_;
  std::string source_;
};

}  // namespace

}  // namespace flexarm::config

namespace flexarm {

std::vector<std::pair<Range, double>> config_ranges(const SimulationConfig& c) {
  std::vector<std::pair<Range, double>> out;
  auto add = [&out](const Range& r, double v) { out.emplace_back(r, v); };
  add(nodes_range(c.discretization.method), c.discretization.nodes);
  visit_ranges(c.integrator, add);  // every integrator's keys, used or not
  visit_exponential_ranges(c.integrator, add);
  visit_generalized_alpha_ranges(c.integrator, add);
  add(sampling_period_range(), c.sampling_period);
  add(above("simulation.t_end", 0), c.t_end);
  add(at_least("simulation.output_every", 1), c.output_every);
  add(at_least("simulation.profile_every", 1), c.profile_every);
  add(Reference::duration_range(), c.reference.duration);  // checked for every reference.type
  add(Reference::spin_time_range(), c.reference.spin_time);
  add(at_least("internal_model.kelvin_voigt", 0), c.internal_model.kelvin_voigt);
  add(at_least("internal_model.air_damping", 0), c.internal_model.air_damping);
  visit_ranges(c.observer.settings, add);
  visit_ranges(c.faults, add);
  visit_ranges(c.sensors, add);
  visit_filter_ranges(c.sensors, add);  // every channel's, used or not
  visit_ranges(c.lqg, add);
  visit_ranges(c.mpoc.settings, add);
  visit_implicit_ranges(c.mpoc.settings, add);  // in either form
  add(Range{"uncertainty.percent", -90, 900}, c.uncertainty.percent);
  const std::pair<const char*, double> arm[] = {{"uncertainty.arm.rho_A", c.uncertainty.arm_rho_A},
                                                {"uncertainty.arm.EI", c.uncertainty.arm_EI},
                                                {"uncertainty.arm.tip_mass", c.uncertainty.arm_tip_mass},
                                                {"uncertainty.arm.hub_inertia", c.uncertainty.arm_hub_inertia}};
  for (const auto& [key, f] : arm) add(Range{key, 0.1, 10}, f);
  add(at_least("actuators.tau_max", 0, "0: unlimited"), c.actuators.tau_max);
  add(at_least("actuators.F_max", 0, "0: unlimited"), c.actuators.F_max);
  add(at_least("actuators.tau_rate_max", 0, "0: unlimited"), c.actuators.tau_rate_max);
  add(at_least("actuators.F_rate_max", 0, "0: unlimited"), c.actuators.F_rate_max);
  add(at_least("metrics.t_from", 0), c.metrics.t_from);
  add(Range{"metrics.tc_fraction", 0, 1}, c.metrics.tc_fraction);
  add(Range{"disturbance.input_ratio", -1, 1}, c.disturbance.input_ratio);
  const auto& id = c.identify;
  add(above("identify.loss_scale", 0), id.loss_scale);
  add(at_least("identify.max_iterations", 1), id.max_iterations);
  add(at_least("identify.function_tolerance", 0), id.function_tolerance);
  add(at_least("identify.parameter_tolerance", 0), id.parameter_tolerance);
  add(at_least("identify.gradient_tolerance", 0), id.gradient_tolerance);
  add(Range{"identify.diff_step", 0, 0.1, true, false}, id.diff_step);
  add(closed("identify.floor_factor", 0, 1e6), id.floor_factor);
  add(above("identify.max_relative_std", 0), id.max_relative_std);
  add(at_least("identify.min_sensitivity", 0), id.min_sensitivity);
  add(above("identify.initial_trust_region", 0), id.initial_trust_region);
  add(closed("identify.init_modes", 1, 6), id.init_modes);
  add(closed("identify.starts", 1, 1000), id.starts);
  add(Range{"identify.start_spread", 0, 1}, id.start_spread);
  add(closed("identify.jobs", 1, 64), id.jobs);
  return out;
}

}  // namespace flexarm

namespace flexarm::config {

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
