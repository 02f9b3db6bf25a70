// The `flexarm` Python module (pybind11): the library from Python (docs/python.md).
//
// One translation unit that links the flexarm library; it adds no simulation logic of its own:
// configurations go through the C++ loader (io/config_loader), runs through run_rows()
// (io/run_output, the loop behind `flexarm-sim run`), the real-time path through the assembly
// (loop/assembly). Only conversions between Python objects and the library's types live here.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/input_table.hpp"
#include "flexarm/io/run_output.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/linear_analysis.hpp"
#include "flexarm/loop/metrics.hpp"
#include "flexarm/beam/linear_arm.hpp"
#include "flexarm/plant/plant.hpp"
#ifdef FLEXARM_PYTHON_IDENTIFY
#include "flexarm/identify/identification.hpp"
#endif

namespace py = pybind11;
using namespace flexarm;

namespace {

using Vec = Eigen::VectorXd;
using VecRef = Eigen::Ref<const Eigen::VectorXd>;

// ---- Python values -> YAML text (dicts and overrides go through the C++ loader) -------------

std::string yaml_quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string yaml_scalar(const py::handle& v, const std::string& key) {
  if (v.is_none()) return "null";
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return py::str(v).cast<std::string>();
  if (py::isinstance<py::float_>(v)) {
    const double x = v.cast<double>();
    if (std::isnan(x)) return ".nan";
    if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
    return py::repr(v).cast<std::string>();  // shortest text that reads back to the same double
  }
  if (py::isinstance<py::str>(v)) return yaml_quoted(v.cast<std::string>());
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string out = "[";
    for (const py::handle& e : v) out += (out.size() > 1 ? ", " : "") + yaml_scalar(e, key);
    return out + "]";
  }
  // numpy scalars: integers (numpy.int64 has __index__) stay integers, the others become floats
  if (py::hasattr(v, "__index__")) return yaml_scalar(py::int_(v.cast<py::object>()), key);
  if (py::hasattr(v, "__float__")) return yaml_scalar(py::float_(v.cast<py::object>()), key);
  throw py::type_error(key + ": cannot use a value of type " + py::str(v.get_type()).cast<std::string>() +
                       " in a configuration (expected bool, int, float, str, list or dict)");
}

// dst <- src, nested dicts merged key by key
void merge_into(py::dict dst, const py::dict& src) {
  for (const auto& kv : src) {
    if (py::isinstance<py::dict>(kv.second) && dst.contains(kv.first) && py::isinstance<py::dict>(dst[kv.first]))
      merge_into(dst[kv.first].cast<py::dict>(), kv.second.cast<py::dict>());
    else
      dst[kv.first] = kv.second;
  }
}

// {"plant.EI": 1} and {"plant": {"EI": 1}} both become the nested form
py::dict nest_dotted(const py::dict& d) {
  py::dict out;
  for (const auto& kv : d) {
    if (!py::isinstance<py::str>(kv.first)) throw py::type_error("configuration keys must be strings");
    std::string key = kv.first.cast<std::string>();
    py::object value = py::reinterpret_borrow<py::object>(kv.second);
    if (py::isinstance<py::dict>(value)) value = nest_dotted(value.cast<py::dict>());
    for (std::size_t dot; (dot = key.rfind('.')) != std::string::npos; key.erase(dot)) {
      py::dict wrap;
      wrap[py::str(key.substr(dot + 1))] = value;
      value = wrap;
    }
    py::dict one;
    one[py::str(key)] = value;
    merge_into(out, one);
  }
  return out;
}

void emit_yaml(const py::dict& d, int indent, const std::string& prefix, std::string& out) {
  for (const auto& kv : d) {
    const std::string key = kv.first.cast<std::string>();
    out += std::string(std::size_t(indent), ' ') + key + ":";
    if (py::isinstance<py::dict>(kv.second)) {
      out += "\n";
      emit_yaml(kv.second.cast<py::dict>(), indent + 2, prefix + key + ".", out);
    } else {
      out += " " + yaml_scalar(kv.second, prefix + key) + "\n";
    }
  }
}

std::vector<std::string> override_list(const py::object& overrides) {
  std::vector<std::string> out;
  if (overrides.is_none()) return out;
  if (py::isinstance<py::dict>(overrides)) {
    for (const auto& kv : overrides.cast<py::dict>()) {
      const std::string key = py::str(kv.first).cast<std::string>();
      const py::handle v = kv.second;
      // a plain string is the value itself (as with --set key=value); others as YAML
      out.push_back(key + "=" + (py::isinstance<py::str>(v) ? v.cast<std::string>() : yaml_scalar(v, key)));
    }
    return out;
  }
  for (const py::handle& s : overrides) out.push_back(s.cast<std::string>());  // ["key=value", ...]
  return out;
}

// ---- YAML -> Python (Config.to_dict) ------------------------------------------------------

py::object yaml_to_python(const YAML::Node& n) {
  if (n.IsMap()) {
    py::dict d;
    for (auto it = n.begin(); it != n.end(); ++it) d[py::str(it->first.as<std::string>())] = yaml_to_python(it->second);
    return std::move(d);
  }
  if (n.IsSequence()) {
    py::list l;
    for (const auto& e : n) l.append(yaml_to_python(e));
    return std::move(l);
  }
  if (!n.IsScalar()) return py::none();
  const std::string s = n.Scalar();
  if (n.Tag() == "!") return py::str(s);  // quoted in the dump
  if (s == "true" || s == "false") return py::bool_(s == "true");
  if (s == ".inf" || s == "-.inf" || s == ".nan") return py::float_(s == ".nan" ? NAN : (s[0] == '-' ? -INFINITY : INFINITY));
  char* end = nullptr;
  errno = 0;
  const long long i = std::strtoll(s.c_str(), &end, 10);
  if (!s.empty() && *end == '\0' && errno == 0) return py::int_(i);
  const double x = std::strtod(s.c_str(), &end);
  if (!s.empty() && *end == '\0') return py::float_(x);
  return py::str(s);
}

py::dict config_to_dict(const SimulationConfig& c) { return yaml_to_python(YAML::Load(dump_config(c))).cast<py::dict>(); }

py::object config_item(const SimulationConfig& c, const std::string& key) {
  py::object node = config_to_dict(c);
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!py::isinstance<py::dict>(node) || !node.cast<py::dict>().contains(part))
      throw py::key_error("unknown configuration key '" + key + "'" + config_key_suggestion(key));
    node = node.cast<py::dict>()[part.c_str()];
    if (dot == std::string::npos) return node;
    start = dot + 1;
  }
}

// ---- load_config ---------------------------------------------------------------------------

SimulationConfig load_any(const py::object& source, const py::object& overrides) {
  const std::vector<std::string> ov = override_list(overrides);
  if (py::isinstance<SimulationConfig>(source)) return load_config_string(dump_config(source.cast<SimulationConfig>()), ov, "<Config>");
  if (py::isinstance<py::dict>(source)) {
    std::string text;
    emit_yaml(nest_dotted(source.cast<py::dict>()), 0, "", text);
    return load_config_string(text, ov, "<dict>");
  }
  const py::object os = py::module_::import("os");
  if (py::isinstance<py::str>(source) || py::isinstance(source, os.attr("PathLike")))
    return load_config(os.attr("fspath")(source).cast<std::string>(), ov);
  throw py::type_error("load_config: expected a file path, a dict or a flexarm.Config");
}

// run/modes/analyze take a Config or anything load_config takes
SimulationConfig as_config(const py::object& c) {
  if (py::isinstance<SimulationConfig>(c)) return c.cast<SimulationConfig>();
  return load_any(c, py::none());
}

// ---- run -----------------------------------------------------------------------------------

py::array_t<double> column(const std::vector<double>& rows, std::size_t ncols, std::size_t j) {
  const std::size_t n = ncols ? rows.size() / ncols : 0;
  py::array_t<double> a(static_cast<py::ssize_t>(n));
  double* p = a.mutable_data();
  for (std::size_t i = 0; i < n; ++i) p[i] = rows[i * ncols + j];
  return a;
}

py::dict columns_dict(const std::vector<double>& rows, const std::vector<std::string>& names) {
  py::dict d;
  for (std::size_t j = 0; j < names.size(); ++j) d[py::str(names[j])] = column(rows, names.size(), j);
  return d;
}

py::dict metrics_dict(const Metrics& m) {
  py::dict d;
  const auto names = Metrics::names();
  const auto values = m.values();
  for (std::size_t k = 0; k < names.size(); ++k) d[py::str(names[k])] = values[k];
  d["samples"] = m.samples;
  return d;
}

py::dict run(const py::object& config, bool profile) {
  const SimulationConfig cfg = as_config(config);
  std::vector<double> rows, prof;
  RunRowSinks sinks;
  sinks.sample = [&](const double* r, std::size_t n) { rows.insert(rows.end(), r, r + n); };
  if (profile) sinks.profile = [&](const double* r, std::size_t n) { prof.insert(prof.end(), r, r + n); };
  RunOutcome outcome;
  {
    py::gil_scoped_release release;  // the sinks touch no Python object
    outcome = run_rows(cfg, sinks);
  }
  py::dict d = columns_dict(rows, run_csv_header());
  d["metrics"] = metrics_dict(outcome.metrics);
  if (profile) d["profile"] = columns_dict(prof, profile_header());
  d["wall_s"] = outcome.wall_s;
  return d;
}

// ---- modes / analyze / identify ------------------------------------------------------------

py::dict modes(const py::object& config, int count) {
  const SimulationConfig cfg = as_config(config);
  std::vector<ModeFrequency> m;
  {
    py::gil_scoped_release release;
    m = compute_modes(cfg, count);
  }
  std::vector<double> rows;
  for (std::size_t k = 0; k < m.size(); ++k) rows.insert(rows.end(), {double(k + 1), m[k].clamped, m[k].free_hub});
  return columns_dict(rows, {"mode", "clamped_rad_s", "free_hub_rad_s"});
}

py::dict analyze(const py::object& config, double growth_tolerance) {
  const SimulationConfig cfg = as_config(config);
  LoopAnalysis a;
  {
    py::gil_scoped_release release;
    a = analyze_sampled_loop(cfg, growth_tolerance);
  }
  // as the CLI's CSV: NaN for the margins of an unstable loop (LoopAnalysis::margins_defined,
  // scans_defined), the arm's damping (LoopAnalysis::arm_modes)
  const double nan = std::nan("");
  auto margin = [&](double v) { return a.margins_defined ? v : nan; };
  auto scanned = [&](double v) { return a.scans_defined ? v : nan; };
  py::dict d;
  d["T"] = cfg.sampling_period;
  d["spectral_radius"] = a.spectral_radius;
  d["margins_defined"] = a.margins_defined;
  d["disk_margin"] = margin(a.disk_margin);
  d["disk_gain_low"] = margin(a.disk_gain_low);
  d["disk_gain_high"] = margin(a.disk_gain_high);
  d["disk_phase_deg"] = margin(a.disk_phase_deg);
  d["delay_margin_s"] = scanned(a.delay_margin);
  d["multiloop_disk_margin"] = margin(a.multiloop_disk_margin);
  d["multiloop_disk_freq_hz"] = margin(a.multiloop_disk_freq_hz);
  d["disk_margin_tau"] = margin(a.loop_disk_margin[0]);
  d["disk_margin_F"] = margin(a.loop_disk_margin[1]);
  d["delay_cap_s"] = a.delay_cap;
  d["e_fold_s"] = a.e_fold_s;
  // the implicit MPOC's loaded regime (docs/mpoc-implicit.md); NaN for the other controllers, as the CLI's CSV
  d["loaded_spectral_radius"] = a.has_loaded ? a.loaded_spectral_radius : nan;
  d["loaded_worst_hz"] = a.has_loaded ? a.loaded_worst_mode.freq_hz : nan;
  d["plant_modes"] = a.plant_modes;
  d["design_modes"] = a.design_modes;
  std::vector<double> mrows;
  for (const auto& m : a.modes) mrows.insert(mrows.end(), {m.freq_hz, m.damping, m.abs_z});
  d["modes"] = columns_dict(mrows, {"freq_hz", "damping", "abs_z"});
  // the simulated arm's damping and the arm modes nearest to the worst mode / the disk margin (1-based, NaN if none)
  d["kelvin_voigt"] = a.kelvin_voigt;
  d["air_damping"] = a.air_damping;
  std::vector<double> arows;
  for (const auto& m : a.arm_modes) arows.insert(arows.end(), {m.freq_hz, m.damping});
  d["arm_modes"] = columns_dict(arows, {"freq_hz", "damping"});
  auto arm_at = [&](int k, const char* prefix) {
    const bool has = k >= 0 && k < static_cast<int>(a.arm_modes.size());
    d[py::str(std::string(prefix) + "_arm_mode")] = has ? k + 1.0 : nan;
    d[py::str(std::string(prefix) + "_arm_hz")] = has ? a.arm_modes[std::size_t(k)].freq_hz : nan;
    d[py::str(std::string(prefix) + "_arm_damping")] = has ? a.arm_modes[std::size_t(k)].damping : nan;
  };
  arm_at(a.worst_mode_arm_mode, "worst_mode");
  arm_at(a.disk_arm_mode, "disk");
  arm_at(a.loaded_arm_mode, "loaded");
  py::dict ranges;
  for (const auto& r : a.ranges) ranges[py::str(r.parameter)] = py::make_tuple(scanned(r.low), scanned(r.high));
  d["ranges"] = ranges;
  return d;
}

#ifdef FLEXARM_PYTHON_IDENTIFY
py::dict identify(const py::object& config, const py::object& data) {
  const SimulationConfig cfg = as_config(config);
  const py::object os = py::module_::import("os");
  const RunData rd = read_run_data(os.attr("fspath")(data).cast<std::string>(), cfg.identify.use_w3);
  FitResult r;
  {
    py::gil_scoped_release release;
    r = fit_parameters(cfg, rd);
  }
  py::dict d, params;
  for (const auto& e : r.parameters) {
    py::dict p;
    p["initial"] = e.initial;
    p["value"] = e.value;
    p["std_dev"] = e.std_dev;
    p["relative_std"] = e.relative_std;
    p["identifiable"] = e.identifiable;
    p["note"] = e.note;
    params[py::str(e.name)] = p;
  }
  SimulationConfig fitted = cfg;
  fitted.plant = r.fitted;
  d["parameters"] = params;
  d["fitted"] = fitted;
  d["all_identifiable"] = r.all_identifiable;
  d["converged"] = r.converged;
  d["rms_initial"] = r.rms_initial;
  d["rms_final"] = r.rms_final;
  d["iterations"] = r.iterations;
  d["report"] = format_fit_report(r);
  return d;
}
#endif

// ---- real-time blocks and the plant --------------------------------------------------------

ReferenceSample as_reference(const py::object& ref, const Reference& fallback, double t) {
  if (ref.is_none()) return fallback.evaluate(t);
  const auto v = ref.cast<std::vector<double>>();
  if (v.size() != 3) throw py::value_error("ref: expected (r, rd, rdd)");
  return {v[0], v[1], v[2]};
}

void check_size(const VecRef& x, int n, const char* name) {
  if (x.size() != n)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(n) + " values (the operator's unknown nodes), got " +
                          std::to_string(x.size()));
}

/// RealTimePath<> of a config with its operator and reference (python: flexarm.RealTimePath).
struct PyPath {
  SimulationConfig cfg;
  SpatialOperator<double> op;
  Reference ref;
  RealTimePath<> path;
  explicit PyPath(const SimulationConfig& c)
      : cfg(c), op(make_operator(c)), ref(make_reference(c.reference)), path(make_realtime_path(c, op)) {}

  RealTimePath<>::Output step(double t, double theta, double theta_d, const VecRef& w, const VecRef& v, const py::object& r) {
    check_size(w, op.dofs(), "w");
    check_size(v, op.dofs(), "v");
    return path.step(t, theta, theta_d, w, v, as_reference(r, ref, t));
  }
  Measurement measure(double theta, double theta_d, const VecRef& w, const VecRef& v, double theta_dd) {
    check_size(w, op.dofs(), "w");
    check_size(v, op.dofs(), "v");
    return path.measure(theta, theta_d, w, v, theta_dd);
  }
  void reset(const std::optional<Vec>& w_hat, const std::optional<Vec>& v_hat) {
    if (!w_hat && !v_hat) {
      path = make_realtime_path(cfg, op);
      return;
    }
    const Vec w = w_hat ? *w_hat : Vec::Zero(op.dofs()), v = v_hat ? *v_hat : Vec::Zero(op.dofs());
    check_size(w, op.dofs(), "w_hat");
    check_size(v, op.dofs(), "v_hat");
    path.reset(w, v);
  }
};

/// One block of a config's real-time path on its own (python: flexarm.Observer and
/// flexarm.Controller). The block is the one RealTimePath builds and configures (loop/assembly),
/// so a block driven from Python is the block the simulation runs; only one half is used.
struct PyBlock {
  PyPath p;
  explicit PyBlock(const SimulationConfig& c) : p(c) {}
  void reset() { p.reset(std::nullopt, std::nullopt); }
};

/// The config's controller alone: the caller supplies the estimate (python: flexarm.Controller).
struct PyController : PyBlock {
  using PyBlock::PyBlock;
  RealTimePath<>::Command step(double t, const Measurement& m, const VecRef& w_hat, const VecRef& v_hat,
                               const py::object& r, double u_ob) {
    check_size(w_hat, p.op.dofs(), "w_hat");
    check_size(v_hat, p.op.dofs(), "v_hat");
    const ReferenceSample ref = as_reference(r, p.ref, t);
    return p.path.controller_step(ControllerInput<double>{t, m, ref, w_hat, v_hat, u_ob});
  }
};

/// The config's observer alone (python: flexarm.Observer).
struct PyObserver : PyBlock {
  using PyBlock::PyBlock;
};

/// The simulated arm of a config (python: flexarm.Plant).
struct PyPlant {
  SimulationConfig cfg;
  SpatialOperator<double> op;
  InputDisturbance disturbance;
  Plant plant;
  explicit PyPlant(const SimulationConfig& c)
      : cfg(c), op(make_operator(c)), disturbance(input_disturbance(c)), plant(Model(arm_parameters(c)), op, c.integrator) {
    plant.set_state(0.0, c.theta0, c.theta_d0);
  }
  void set_inputs(double tau, double F_b, bool with_disturbance) {
    ArmInputs<double> u;
    u.tau = tau;
    u.F_b = F_b;
    if (with_disturbance) disturbance.apply(tau, F_b, u.tau, u.F_b);
    plant.set_inputs(u);
  }
  void set_state(double t, double theta, double theta_d, const std::optional<Vec>& w, const std::optional<Vec>& v) {
    plant.set_state(t, theta, theta_d, w ? *w : Vec(), v ? *v : Vec());
  }
};

PyObject* g_config_error = nullptr;  // flexarm.ConfigError (set once at import)

void translate(std::exception_ptr p) {
  try {
    if (p) std::rethrow_exception(p);
  } catch (const ConfigError& e) {
    py::object cls = py::reinterpret_borrow<py::object>(g_config_error);
    py::object exc = cls(e.what());
    exc.attr("key") = e.key();
    exc.attr("line") = e.line();
    exc.attr("column") = e.column();
    PyErr_SetObject(g_config_error, exc.ptr());
  } catch (const DataError& e) {  // a bad data file (identify, inputs.file): the CLI's exit code 2
    PyErr_SetString(PyExc_ValueError, e.what());
  }
}

void bind_config(py::module_& m) {
  py::class_<SimulationConfig>(m, "Config", "A validated configuration (flexarm.load_config). Values are read-only; "
                                            "derive a new one with load_config(config, overrides={...}).")
      .def("yaml", &dump_config, "The fully resolved YAML (every key; numbers read back bit-identically).")
      .def("to_dict", &config_to_dict, "Every key as a nested dict.")
      .def("__getitem__", &config_item, py::arg("key"), "The value of a full key path, e.g. config['plant.EI'].")
      .def("__eq__", [](const SimulationConfig& a, const SimulationConfig& b) { return dump_config(a) == dump_config(b); })
      .def("__repr__", [](const SimulationConfig& c) {
        return "<flexarm.Config controller=" + config_value(c, "controller.type") + " observer=" +
               config_value(c, "observer.type") + " T=" + py::repr(py::float_(c.sampling_period)).cast<std::string>() +
               " t_end=" + py::repr(py::float_(c.t_end)).cast<std::string>() + ">";
      })
      .def_property_readonly("t_end", [](const SimulationConfig& c) { return c.t_end; })
      .def_property_readonly("sampling_period", [](const SimulationConfig& c) { return c.sampling_period; });
  m.def("load_config", &load_any, py::arg("source"), py::arg("overrides") = py::none(),
        "Load and validate a configuration: source is a YAML file path, a dict (nested or with dotted keys) or a "
        "Config; overrides a dict {key: value} or a list of 'key=value' strings (as flexarm-sim --set). "
        "Raises flexarm.ConfigError (a ValueError with .key, .line, .column) naming the key.");
  m.def("config_keys", &config_keys, "Every leaf key path the loader knows, in file order.");
}

void bind_runs(py::module_& m) {
  m.attr("RUN_COLUMNS") = run_csv_header();
  m.def("run", &run, py::arg("config"), py::arg("profile") = false,
        "Run the closed loop (as flexarm-sim run): a dict of numpy arrays named as the CLI's CSV columns, "
        "'metrics' (dict), 'wall_s' and, with profile=True, 'profile' (dict t, xi, w, w_hat). Releases the GIL.");
  m.def("modes", &modes, py::arg("config"), py::arg("count") = 6,
        "Natural frequencies at rest (as flexarm-sim modes): mode, clamped_rad_s, free_hub_rad_s.");
  m.def("analyze", &analyze, py::arg("config"), py::arg("growth_tolerance") = 0.0,
        "Linear analysis of the sampled loop (as flexarm-sim analyze).");
#ifdef FLEXARM_PYTHON_IDENTIFY
  m.def("identify", &identify, py::arg("config"), py::arg("data"),
        "Fit plant parameters (identify.* settings) to a recorded run CSV (as flexarm-sim identify); "
        "'fitted' is the config with the estimates.");
#endif
}

// The estimate read-outs RealTimePath and Observer share; path_of(x) gives x's RealTimePath.
template <typename Cls, typename PathOf>
void bind_estimate(Cls& cls, PathOf path_of) {
  using C = typename Cls::type;
  cls.def_property_readonly("w_hat", [path_of](const C& x) { return Vec(path_of(x).path.w_hat()); })
      .def_property_readonly("v_hat", [path_of](const C& x) { return Vec(path_of(x).path.v_hat()); })
      .def_property_readonly("w_tip_hat", [path_of](const C& x) { return path_of(x).path.w_tip_hat(); })
      .def_property_readonly("u_ob", [path_of](const C& x) { return path_of(x).path.u_ob(); })
      .def_property_readonly("dofs", [path_of](const C& x) { return path_of(x).op.dofs(); })
      .def_property_readonly("xi", [path_of](const C& x) { return Vec(path_of(x).op.xi); }, "the unknown nodes (w, v)")
      .def_property_readonly("period", [path_of](const C& x) { return path_of(x).cfg.sampling_period; });
}

void bind_blocks(py::module_& m) {
  py::class_<Measurement>(m, "Measurement", "A processed measurement (sensors/measurement.hpp).")
      .def(py::init<>())
      .def_readwrite("theta", &Measurement::theta)
      .def_readwrite("theta_d", &Measurement::theta_d)
      .def_readwrite("w_tip", &Measurement::w_tip)
      .def_readwrite("w_tip_d", &Measurement::w_tip_d)
      .def_readwrite("w3_tip", &Measurement::w3_tip)
      .def_readwrite("theta_dd", &Measurement::theta_dd);
  using Path = RealTimePath<>;
  py::class_<Path::Command>(m, "Command", "The command of one sample after the actuator limits.")
      .def_readonly("tau", &Path::Command::tau)
      .def_readonly("F_b", &Path::Command::F_b)
      .def_property_readonly("fault", [](const Path::Command& c) { return int(c.fault); })
      .def_readonly("saturated", &Path::Command::saturated);
  py::class_<Path::Output>(m, "StepOutput", "What RealTimePath.step returns: measurement m, command u, observer status.")
      .def_readonly("m", &Path::Output::m)
      .def_readonly("u", &Path::Output::u)
      .def_property_readonly("observer", [](const Path::Output& o) { return int(o.observer); });
  py::class_<PyPath> rt(m, "RealTimePath",
                     "The real-time path of a config (sensor -> controller -> actuator limits -> observer), assembled "
                     "as the simulation assembles it. The C++ step is real-time safe; a call from Python is not "
                     "(it converts arguments and allocates the result).");
  rt.def(py::init([](const py::object& c) { return new PyPath(as_config(c)); }), py::arg("config"))
      .def("step", &PyPath::step, py::arg("t"), py::arg("theta"), py::arg("theta_d"), py::arg("w"), py::arg("v"),
           py::arg("ref") = py::none(), "One sample: measure, command, advance the observer. ref (r, rd, rdd) defaults "
                                        "to the config's reference at t.")
      .def("measure", &PyPath::measure, py::arg("theta"), py::arg("theta_d"), py::arg("w"), py::arg("v"),
           py::arg("theta_dd") = NAN)
      .def("command", [](PyPath& p, double t, const Measurement& mm, const py::object& r) {
             return p.path.command(t, mm, as_reference(r, p.ref, t));
           }, py::arg("t"), py::arg("m"), py::arg("ref") = py::none())
      .def("advance_observer", [](PyPath& p, const Measurement& mm, double tau, double F_b) {
             return int(p.path.advance_observer(mm, tau, F_b));
           }, py::arg("m"), py::arg("tau"), py::arg("F_b"))
      .def("reset", &PyPath::reset, py::arg("w_hat") = py::none(), py::arg("v_hat") = py::none(),
           "Without arguments: rebuilt from the config (initial estimate); else back to the given estimate.")
      .def("reference", [](const PyPath& p, double t) {
             const ReferenceSample s = p.ref.evaluate(t);
             return py::make_tuple(s.r, s.rd, s.rdd);
           }, py::arg("t"), "The config's reference (r, rd, rdd) at t.")
      .def_property_readonly("has_observer", [](const PyPath& p) { return p.path.has_observer(); });
  bind_estimate(rt, [](const PyPath& p) -> const PyPath& { return p; });
}

std::string observer_word(const PyBlock& b) { return config_value(b.p.cfg, "observer.type"); }
std::string controller_word(const PyBlock& b) { return config_value(b.p.cfg, "controller.type"); }

void bind_single_blocks(py::module_& m) {
  py::class_<PyBlock>(m, "_Block");
  py::class_<PyController, PyBlock>(
      m, "Controller",
      "The config's sampled controller (controller.type: mpoc, pds, lqg, none) alone, configured for sampling.period "
      "as the simulation configures it; the caller supplies the measurement and the beam estimate (its own observer, "
      "or logged data). step returns the block's own command: no NaN guard and no actuator limits (RealTimePath adds "
      "them). The C++ step is real-time safe; a call from Python is not.")
      .def(py::init([](const py::object& c) { return new PyController(as_config(c)); }), py::arg("config"))
      .def("step", &PyController::step, py::arg("t"), py::arg("m"), py::arg("w_hat"), py::arg("v_hat"),
           py::arg("ref") = py::none(), py::arg("u_ob") = 0.0,
           "One sample: the command held over [t, t + T). ref (r, rd, rdd) defaults to the config's reference at t; "
           "u_ob is the observer's boundary injection the law sees (Observer.injection(m)).")
      .def("reset", &PyController::reset, "Back to the configured initial state.")
      .def_property_readonly("kind", &controller_word)
      .def_property_readonly("dofs", [](const PyController& c) { return c.p.op.dofs(); })
      .def_property_readonly("period", [](const PyController& c) { return c.p.cfg.sampling_period; });
  py::class_<PyObserver, PyBlock> obs(
      m, "Observer",
      "The config's observer (observer.type: pde, modal, none) alone, configured for sampling.period and at the "
      "config's initial estimate. With type none it holds no estimate of its own (w_hat stays zero). The C++ step is "
      "real-time safe; a call from Python is not.");
  obs.def(py::init([](const py::object& c) { return new PyObserver(as_config(c)); }), py::arg("config"))
      .def("step", [](PyObserver& o, const Measurement& mm, double tau, double F_b) {
             return int(o.p.path.advance_observer(mm, tau, F_b));
           }, py::arg("m"), py::arg("tau"), py::arg("F_b"),
           "Advance over one period with measurement m and the applied inputs; 0 = ok, 1 = measurement rejected, "
           "2 = diverged (ObserverStatus).")
      .def("injection", [](const PyObserver& o, const Measurement& mm) { return o.p.path.injection(mm); }, py::arg("m"),
           "The boundary injection u_ob the controller sees for measurement m.")
      .def("reset", [](PyObserver& o, const std::optional<Vec>& w, const std::optional<Vec>& v) { o.p.reset(w, v); },
           py::arg("w_hat") = py::none(), py::arg("v_hat") = py::none(),
           "Without arguments: the config's initial estimate; else the given one.")
      .def_property_readonly("kind", &observer_word);
  bind_estimate(obs, [](const PyObserver& o) -> const PyPath& { return o.p; });
}

void bind_plant(py::module_& m) {
  py::class_<PyPlant>(m, "Plant", "The simulated arm of a config (SUNDIALS IDA or the configured integrator), at "
                                  "the initial state; for driving RealTimePath against the library's plant.")
      .def(py::init([](const py::object& c) { return new PyPlant(as_config(c)); }), py::arg("config"))
      .def("set_state", &PyPlant::set_state, py::arg("t"), py::arg("theta"), py::arg("theta_d"),
           py::arg("w") = py::none(), py::arg("v") = py::none())
      .def("set_inputs", &PyPlant::set_inputs, py::arg("tau"), py::arg("F_b"), py::arg("disturbance") = true,
           "Inputs held until the next call; disturbance=True adds the config's input disturbance (disturbance.*).")
      .def("advance", [](PyPlant& p, double dt) {
             py::gil_scoped_release release;
             p.plant.advance(dt);
           }, py::arg("dt"))
      .def_property_readonly("time", [](const PyPlant& p) { return p.plant.time(); })
      .def_property_readonly("theta", [](const PyPlant& p) { return p.plant.theta(); })
      .def_property_readonly("theta_d", [](const PyPlant& p) { return p.plant.theta_d(); })
      .def_property_readonly("w", [](const PyPlant& p) { return Vec(p.plant.w()); })
      .def_property_readonly("w_t", [](const PyPlant& p) { return Vec(p.plant.w_t()); })
      .def_property_readonly("w_tip", [](const PyPlant& p) { return p.plant.w_tip(); })
      .def_property_readonly("w_tip_d", [](const PyPlant& p) { return p.plant.w_tip_d(); })
      .def("energy", [](const PyPlant& p) { return p.plant.energy(); })
      .def_property_readonly("state", [](const PyPlant& p) { return Vec(p.plant.state()); },
                             "The whole state [theta, w (N), theta_d, w_t (N)].")
      .def_property_readonly("steps", [](const PyPlant& p) { return p.plant.stats().steps; },
                             "Integrator steps taken so far (sub-steps of the exponential stepper).");
  m.def("linear_arm", [](const py::object& c) {
          const SimulationConfig cfg = as_config(c);
          const LinearArm lin = linearize_at_rest(Model(arm_parameters(cfg)), make_operator(cfg));
          py::dict d;
          d["A"] = lin.A;
          d["B"] = lin.B;
          d["C"] = lin.C;
          return d;
        }, py::arg("config"),
        "The arm of a config linearised at rest (beam/linear_arm.hpp): x' = A x + B u, y = C x with "
        "x = [theta, w (N), theta_d, w_t (N)], u = [tau, F_b], y = [theta, theta_d, w(l), w_t(l), w'''(l)].");
}


}  // namespace

PYBIND11_MODULE(flexarm, m) {
  m.doc() = "flexarm: simulation and control of a single-link flexible arm (docs/python.md)";
  m.attr("__version__") = FLEXARM_VERSION;
  static py::exception<ConfigError> exc(m, "ConfigError", PyExc_ValueError);  // a ValueError with .key/.line/.column
  g_config_error = exc.ptr();
  py::register_exception_translator(&translate);
  bind_config(m);
  bind_runs(m);
  bind_blocks(m);
  bind_single_blocks(m);
  bind_plant(m);
}
