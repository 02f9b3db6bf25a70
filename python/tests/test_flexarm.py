"""Tests of the flexarm Python module (docs/python.md), run by ctest `python_bindings` (label unit).

The truth each test compares against is independent of the module: the CLI's CSV files
(flexarm-sim, a separate program that writes %.17g numbers, so the comparison is bit for bit),
the loader's own messages, a second way of driving the same loop, sequential runs.
Environment (set by ctest): PYTHONPATH=<build>/python, FLEXARM_SIM, FLEXARM_SOURCE_DIR.
"""
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import flexarm

SIM = os.environ.get("FLEXARM_SIM", "build/flexarm-sim")
SRC = os.environ.get("FLEXARM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def cfg_path(name):
    return os.path.join(SRC, "configs", name)


def cli(*args):
    r = subprocess.run([SIM, *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


def read_csv(path):
    """The CLI's CSV as {column: array} (numbers are %.17g: they read back bit-identically)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, {name: data[:, j] for j, name in enumerate(header)}


def assert_same(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (what, a.shape, b.shape)
    diff = np.flatnonzero(~((a == b) | (np.isnan(a) & np.isnan(b))))
    assert diff.size == 0, f"{what}: first difference at row {diff[0]}: {a[diff[0]]!r} != {b[diff[0]]!r}"


# ---- run() against the CLI ------------------------------------------------------------------

@pytest.mark.parametrize("config", ["paper/nominal.yaml", "sampled/nominal_1khz.yaml"])
def test_run_equals_cli_csv_bit_for_bit(tmp_path, config):
    t_end = "0.05"
    out, prof, summ = tmp_path / "run.csv", tmp_path / "profile.csv", tmp_path / "summary.csv"
    cli("run", cfg_path(config), "-o", str(out), "--profile", str(prof), "--summary", str(summ),
        "--set", f"simulation.t_end={t_end}")
    header, ref = read_csv(out)
    assert header == list(flexarm.RUN_COLUMNS)

    c = flexarm.load_config(cfg_path(config), overrides={"simulation.t_end": t_end})
    r = flexarm.run(c, profile=True)
    assert len(r["t"]) == len(ref["t"]) > 10
    for name in header:
        assert r[name].dtype == np.float64
        assert_same(r[name], ref[name], name)
    # a column that must move: the test would pass trivially on an all-zero run
    assert np.max(np.abs(r["tau"])) > 0 and np.max(np.abs(r["w_tip"])) > 0

    pheader, pref = read_csv(prof)
    assert sorted(r["profile"].keys()) == sorted(pheader)
    for name in pheader:
        assert_same(r["profile"][name], pref[name], "profile " + name)

    sheader, sref = read_csv(summ)
    for name in sheader:
        assert_same([r["metrics"][name]], sref[name], "metric " + name)


def test_modes_equal_cli(tmp_path):
    out = tmp_path / "modes.csv"
    cli("modes", cfg_path("paper/nominal.yaml"), "--count", "4", "-o", str(out))
    header, ref = read_csv(out)
    m = flexarm.modes(cfg_path("paper/nominal.yaml"), count=4)
    for name in header:
        assert_same(m[name], ref[name], name)
    assert np.all(np.diff(m["clamped_rad_s"]) > 0)


LQG = {"controller.type": "lqg", "controller.lqg.modes": 5, "observer.type": "none", "discretization.nodes": 8,
       "reference.type": "constant", "sampling.period": 2e-3}


def test_analyze_equals_cli(tmp_path):
    out = tmp_path / "analyze.csv"
    sets = [a for k, v in LQG.items() for a in ("--set", f"{k}={v}")]
    cli("analyze", cfg_path("default.yaml"), "-o", str(out), *sets)
    header, ref = read_csv(out)
    a = flexarm.analyze(flexarm.load_config(cfg_path("default.yaml"), overrides=LQG))
    for name in ["T", "spectral_radius", "disk_margin", "disk_gain_low", "disk_gain_high", "disk_phase_deg",
                 "delay_margin_s"]:
        assert_same([a[name]], ref[name], name)
    for k in range(min(6, len(a["modes"]["freq_hz"]))):
        assert_same([a["modes"]["freq_hz"][k]], ref[f"mode{k + 1}_hz"], f"mode{k + 1}_hz")
    assert_same([a["ranges"]["plant.EI"][0]], ref["EI_low"], "EI_low")
    assert a["spectral_radius"] < 1
    assert np.isnan(a["loaded_spectral_radius"])  # an LQG has no loaded regime


def test_analyze_reports_the_loaded_regime_of_the_implicit_mpoc(tmp_path):
    # docs/mpoc-implicit.md, "Linear analysis": both layer gains at layer_gain_max; on the undamped
    # arm its worst mode is the 229-Hz alias of the 771-Hz free-hub mode 4
    path = cfg_path("sampled/smooth_1khz.yaml")
    out = tmp_path / "analyze.csv"
    cli("analyze", path, "-o", str(out))
    header, ref = read_csv(out)
    a = flexarm.analyze(flexarm.load_config(path))
    assert_same([a["loaded_spectral_radius"]], ref["loaded_spectral_radius"], "loaded_spectral_radius")
    assert a["loaded_spectral_radius"] > 1
    assert 225 < a["loaded_worst_hz"] < 233
    # unstable at rest on its undamped arm: no margin exists (NaN, as the CLI's CSV); the arm's
    # damping is exactly zero, the loaded regime's worst mode is the alias of arm mode 4
    assert a["spectral_radius"] > 1 and not a["margins_defined"]
    for name in ["multiloop_disk_margin", "disk_margin", "delay_margin_s"]:
        assert np.isnan(a[name]) and np.isnan(ref[name][0]), name
    assert np.all(np.isnan(a["ranges"]["plant.EI"]))
    assert a["kelvin_voigt"] == 0 and np.all(a["arm_modes"]["damping"] == 0)
    assert a["loaded_arm_mode"] == 4
    assert_same([a["loaded_arm_damping"]], ref["loaded_arm_damping"], "loaded_arm_damping")


# ---- configurations and errors ---------------------------------------------------------------

def test_bad_key_in_file_names_key_line_and_column(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("plant:\n  EI: 4500\n  EII: 3\n")
    with pytest.raises(ValueError) as e:
        flexarm.load_config(str(p))
    assert isinstance(e.value, flexarm.ConfigError)
    msg = str(e.value)
    assert f"{p}:3:3" in msg and "plant.EII" in msg and "plant.EI" in msg, msg  # with the suggestion
    assert (e.value.line, e.value.column) == (3, 3)
    # the CLI says the same
    r = subprocess.run([SIM, "validate", str(p)], capture_output=True, text=True)
    assert r.returncode == 2 and msg in r.stderr


def test_bad_value_and_bad_override_name_the_key(tmp_path):
    with pytest.raises(flexarm.ConfigError, match="plant.EI") as e:
        flexarm.load_config({"plant": {"EI": "abc"}})
    assert e.value.key == "plant.EI"
    with pytest.raises(ValueError, match="plant.EI"):
        flexarm.load_config({"plant.EI": -1.0})
    with pytest.raises(ValueError, match="controller.type"):
        flexarm.load_config(cfg_path("default.yaml"), overrides={"controller.type": "fuzzy"})
    with pytest.raises(ValueError, match="unknown key 'plant.Ei'"):
        flexarm.load_config(cfg_path("default.yaml"), overrides=["plant.Ei=3"])
    with pytest.raises(TypeError, match="plant.EI"):
        flexarm.load_config({"plant": {"EI": object()}})
    with pytest.raises(ValueError, match="cannot open"):
        flexarm.load_config(str(tmp_path / "missing.yaml"))


def test_config_dict_round_trip_and_overrides():
    c = flexarm.load_config(cfg_path("paper/nominal.yaml"))
    assert c["plant.EI"] == 4500 and c["controller.type"] == "mpoc" and c["observer.type"] == "pde"
    assert flexarm.load_config(c.to_dict()) == c
    assert "EI: 4500" in c.yaml() and flexarm.load_config(c) == c
    d = flexarm.load_config(c, overrides={"plant.EI": 5000.5, "controller.mpoc.lambda_theta": 7})
    assert d["plant.EI"] == 5000.5 and d["controller.mpoc.lambda_theta"] == 7 and c["plant.EI"] == 4500
    assert d != c
    # nested and dotted dict keys are the same thing
    assert flexarm.load_config({"plant.EI": 5000.5}) == flexarm.load_config({"plant": {"EI": 5000.5}})
    mixed = flexarm.load_config({"controller.mpoc.lambda_theta": 7, "controller": {"mpoc": {"lambda_omega": 6}}})
    assert (mixed["controller.mpoc.lambda_theta"], mixed["controller.mpoc.lambda_omega"]) == (7, 6)
    # numpy scalars: integers stay integers (discretization.nodes must be one)
    e = flexarm.load_config({"discretization.nodes": np.int64(8), "plant.EI": np.float64(5000.25)})
    assert e["discretization.nodes"] == 8 and e["plant.EI"] == 5000.25
    with pytest.raises(KeyError):
        c["plant.nope"]
    assert set(flexarm.config_keys()) >= {"plant.EI", "controller.type", "simulation.t_end"}


# ---- the real-time path from Python ----------------------------------------------------------

# the scenario of tests/test_one_loop.cpp: saturation, rate limits, a delayed noisy sensor,
# internal models that differ from the plant
ONE_LOOP = """
plant: {hub_inertia: 1.0, kelvin_voigt: 1.0e-4}
discretization: {method: chebyshev, nodes: 10}
controller: {type: mpoc, internal_model: own, mpoc: {adaptation: {enabled: true}}}
internal_model: {kelvin_voigt: 2.0e-4}
observer: {type: pde, internal_model: paper}
sensors: {type: noisy, w3: strain_gauge, delay: 1}
actuators: {tau_max: 40, F_max: 30, tau_rate_max: 2000, F_rate_max: 4000}
loop: {mode: sampled}
sampling: {period: 1.0e-3}
simulation: {t_end: 0.15}
disturbance: {input_ratio: 0.02}
"""


def embed(c):
    """A user's loop: RealTimePath.step driving the library's Plant, as tests/test_one_loop.cpp."""
    path, plant = flexarm.RealTimePath(c), flexarm.Plant(c)
    theta0, thd0 = c["initial.theta"], c["initial.theta_d"]
    T = c.sampling_period
    steps = round(c.t_end / T)
    tau, F, sat, w_hat = [], [], 0, []
    for k in range(steps + 1):
        t = plant.time
        o = path.step(t, plant.theta, plant.theta_d, plant.w, plant.w_t, path.reference(t))
        tau.append(o.u.tau)
        F.append(o.u.F_b)
        sat |= o.u.saturated
        w_hat.append(path.w_tip_hat)
        plant.set_inputs(o.u.tau, o.u.F_b)  # with the config's input disturbance
        if k == 0:
            plant.set_state(0.0, theta0, thd0)  # consistent accelerations with the first command
        if k < steps:
            plant.advance(T)
    return np.array(tau), np.array(F), sat


def test_realtime_path_from_python_matches_the_simulation_sample_by_sample(tmp_path):
    p = tmp_path / "one_loop.yaml"
    p.write_text(ONE_LOOP)
    c = flexarm.load_config(str(p))
    sim = flexarm.run(c)
    tau, F, sat = embed(c)
    assert len(tau) == len(sim["tau"]) == 151
    assert_same(tau, sim["tau"], "tau")
    assert_same(F, sim["F_b"], "F_b")
    assert np.max(np.abs(tau)) > 1.0  # the loop did something
    assert sat & 12 and sat == int(np.bitwise_or.reduce(sim["saturated"].astype(int)))  # the rate limits acted


def test_observer_on_logged_data_reproduces_the_simulations_estimate():
    """The observer alone, fed a run's logged measurements and inputs (what a user does with
    data from a real arm): its tip estimate equals the run's w_tip_hat column sample by sample."""
    c = flexarm.load_config({"plant.hub_inertia": 1.0, "discretization.nodes": 10, "controller.type": "mpoc",
                             "observer.type": "pde", "loop.mode": "sampled", "simulation.t_end": 0.1})
    log = flexarm.run(c)
    path = flexarm.RealTimePath(c)
    est = []
    for k in range(len(log["t"])):
        est.append(path.w_tip_hat)  # the record at t_k holds the estimate before the step at t_k
        m = flexarm.Measurement()
        m.theta, m.theta_d, m.w_tip, m.w_tip_d, m.w3_tip = (log[n][k] for n in ("theta", "theta_d", "w_tip", "w_tip_d",
                                                                                "w3_tip"))
        assert path.advance_observer(m, log["tau"][k], log["F_b"][k]) == 0
    assert_same(est, log["w_tip_hat"], "w_tip_hat")
    assert est[0] == c["initial.w_tip_hat"] and abs(est[-1]) < 0.5 * abs(est[0])  # the estimate moved


def logged_measurement(log, k):
    m = flexarm.Measurement()
    m.theta, m.theta_d, m.w_tip, m.w_tip_d, m.w3_tip = (log[n][k] for n in ("theta", "theta_d", "w_tip", "w_tip_d",
                                                                            "w3_tip"))
    return m


@pytest.mark.parametrize("controller,observer,extra", [("mpoc", "pde", {}),
                                                       ("pds", "modal", {"controller.pds.continuous": False}),
                                                       ("lqg", "none", {"controller.lqg.modes": 6})])
def test_controller_and_observer_blocks_alone_reproduce_the_loop(controller, observer, extra):
    """flexarm.Controller and flexarm.Observer driven separately (the user's own wiring, here
    fed a run's logged measurements) give the simulation's commands bit for bit; the controller
    reads the estimate it is given."""
    c = flexarm.load_config({"plant.hub_inertia": 1.0, "discretization.nodes": 10, "controller.type": controller,
                             "observer.type": observer, "loop.mode": "sampled", "simulation.t_end": 0.1, **extra})
    log = flexarm.run(c)
    ctrl, obs = flexarm.Controller(c), flexarm.Observer(c)
    assert (ctrl.kind, obs.kind, ctrl.dofs, obs.dofs) == (controller, observer, 10, 10)
    tau, F = [], []
    for k in range(len(log["t"])):
        m = logged_measurement(log, k)
        u = ctrl.step(log["t"][k], m, obs.w_hat, obs.v_hat, u_ob=obs.injection(m))
        assert u.fault == 0 and u.saturated == 0
        tau.append(u.tau)
        F.append(u.F_b)
        if observer != "none":
            assert obs.step(m, log["tau"][k], log["F_b"][k]) == 0
    assert_same(tau, log["tau"], "tau")
    assert_same(F, log["F_b"], "F_b")
    assert np.max(np.abs(log["tau"])) > 1e-3  # the loop did something
    if controller == "mpoc":  # the law uses the estimate it is given: two fresh controllers, two estimates
        k = len(log["t"]) - 1
        m, zero = logged_measurement(log, k), np.zeros(ctrl.dofs)
        assert np.max(np.abs(obs.w_hat)) > 0
        a = flexarm.Controller(c).step(log["t"][k], m, obs.w_hat, obs.v_hat)
        b = flexarm.Controller(c).step(log["t"][k], m, zero, zero)
        assert a.tau != b.tau
    with pytest.raises(ValueError, match="expected 10 values"):
        ctrl.step(0.0, logged_measurement(log, 0), np.zeros(9), np.zeros(10))


def test_realtime_path_split_calls_equal_step():
    c = flexarm.load_config({"controller.type": "pds", "discretization.nodes": 8, "simulation.t_end": 0.02})
    a, b = flexarm.RealTimePath(c), flexarm.RealTimePath(c)
    rng = np.random.default_rng(1)
    for k in range(20):
        w, v = 1e-3 * rng.standard_normal(a.dofs), 1e-2 * rng.standard_normal(a.dofs)
        th, thd, t = 0.01 * k, 0.1, k * c.sampling_period
        o = a.step(t, th, thd, w, v)
        m = b.measure(th, thd, w, v)
        u = b.command(t, m)
        st = b.advance_observer(m, u.tau, u.F_b)
        assert (o.u.tau, o.u.F_b, o.observer) == (u.tau, u.F_b, st)
        assert np.array_equal(a.w_hat, b.w_hat)
    with pytest.raises(ValueError, match="expected 8 values"):
        a.step(0.0, 0.0, 0.0, np.zeros(7), np.zeros(8))
    a.reset()
    assert np.array_equal(a.w_hat, flexarm.RealTimePath(c).w_hat)


# ---- threads -------------------------------------------------------------------------------

def test_two_threads_equal_sequential_runs():
    c1 = flexarm.load_config(cfg_path("sampled/nominal_1khz.yaml"), overrides={"simulation.t_end": 0.15})
    c2 = flexarm.load_config(cfg_path("paper/pds.yaml"), overrides={"simulation.t_end": 0.15})
    seq = [flexarm.run(c1), flexarm.run(c2)]
    par = [None, None]

    def work(i, c):
        par[i] = flexarm.run(c)

    threads = [threading.Thread(target=work, args=(i, c)) for i, c in enumerate([c1, c2])]
    for th in threads:
        th.start()
    # the GIL is released during a run: this thread keeps running Python while both run
    ticks = [time.perf_counter()]
    while any(th.is_alive() for th in threads):
        ticks.append(time.perf_counter())
    for th in threads:
        th.join()
    duration = ticks[-1] - ticks[0]
    assert len(ticks) > 100 and np.max(np.diff(ticks)) < 0.5 * duration, (len(ticks), np.max(np.diff(ticks)), duration)
    for s, p in zip(seq, par):
        for name in flexarm.RUN_COLUMNS:
            assert_same(p[name], s[name], name)
        assert p["metrics"] == pytest.approx(s["metrics"], nan_ok=True, rel=0, abs=0)
    assert not np.array_equal(seq[0]["tau"][:10], seq[1]["tau"][:10])  # two different cases


def test_run_errors_are_python_exceptions():
    with pytest.raises(TypeError):
        flexarm.run(42)
    c = flexarm.load_config({"simulation.t_end": 0.01})
    r = flexarm.run(c)
    assert r["t"][-1] == pytest.approx(0.01) and "profile" not in r


# ---- identify --------------------------------------------------------------------------------

@pytest.mark.skipif(not hasattr(flexarm, "identify"), reason="built without flexarm_identify (Ceres)")
def test_identify_recovers_the_recorded_EI_as_the_cli_does(tmp_path):
    data, fitted = tmp_path / "record.csv", tmp_path / "fitted.yaml"
    cli("run", cfg_path("identify/record.yaml"), "-o", str(data), "--set", "simulation.t_end=0.2")
    # fit.yaml with only EI wrong (+4.4 %; +30 % alone detunes the modes into a local minimum,
    # docs/identification.md) and fitted; the other parameters the recording's
    fit = {"simulation.t_end": 0.2, "identify.fit": "EI", "plant.EI": 4700, "plant.rho_A": 2.34,
           "plant.tip_mass": 2.0, "plant.hub_inertia": 0.01}
    sets = [a for k, v in fit.items() for a in ("--set", f"{k}={v}")]
    cli("identify", cfg_path("identify/fit.yaml"), "--data", str(data), "-o", str(fitted), *sets)
    c = flexarm.load_config(cfg_path("identify/fit.yaml"), overrides=fit)
    r = flexarm.identify(c, str(data))
    ei = r["parameters"]["EI"]["value"]
    assert ei == pytest.approx(4500, rel=1e-5)  # the recording's EI (configs/identify/record.yaml)
    assert r["fitted"]["plant.EI"] == ei and r["parameters"]["EI"]["initial"] == 4700
    assert flexarm.load_config(str(fitted))["plant.EI"] == ei  # what the CLI wrote, bit for bit
    with pytest.raises(ValueError, match="identify.fit"):
        flexarm.load_config(c, overrides={"identify.fit": "EI,bogus"})


def test_exponential_plant_on_the_linear_arm_is_the_exact_zoh_discretisation():
    """integrator.type exponential, gravity off, no stiffening, motion of 1e-9: the plant is the
    linear arm, and its samples equal the exact zero-order-hold discretisation of the arm
    linearised at rest, computed here independently by scipy from beam/linear_arm.hpp's A and B
    (the plant builds its own A from its accelerations): cont2discrete, and scipy's expm of the
    balanced augmented matrix [[A, B], [0, 0]] T. The arm is stiff and non-normal (||A|| 6e12,
    spectral radius 2.2e6 1/s): two independent exact methods agree to 1e-10 .. 1e-8 of the
    state, not to 1e-12 (docs/fast-plant.md), so that is the bound here."""
    from scipy.linalg import expm, matrix_balance
    from scipy.signal import cont2discrete

    # undamped, and with Kelvin-Voigt damping; the random start excites every mode, whose stiff
    # ones (velocities 1e5 x the slow ones) the damped arm loses within the first sample, so the
    # difference, relative to the state at that sample, is larger there (measured 1.7e-10, 5.1e-8)
    for kv, bound in ((0.0, 2e-9), (2.2e-5, 2e-7)):
        c = flexarm.load_config({"plant": {"gravity": 0.0, "kelvin_voigt": kv}, "controller": {"type": "none"},
                                 "observer": {"type": "none"}, "integrator": {"type": "exponential"},
                                 "sampling": {"period": 1.0e-3}})
        lin = flexarm.linear_arm(c)
        A, B = lin["A"], lin["B"]
        s, n = A.shape[0], (A.shape[0] - 2) // 2
        T = 1.0e-3
        Ad, Bd, _, _, _ = cont2discrete((A, B, np.eye(s), np.zeros((s, 2))), T, method="zoh")
        Z = np.zeros((s + 2, s + 2))
        Z[:s, :s], Z[:s, s:] = A * T, B * T
        Zb, (d, _) = matrix_balance(Z, permute=False, separate=True)
        eZ = (d[:, None] * expm(Zb)) / d[None, :]
        Ab, Bb = eZ[:s, :s], eZ[:s, s:]
        rng = np.random.default_rng(7)
        amp = 1e-9  # the nonlinear terms are quadratic: 1e-9 of the linear ones
        w0, v0 = amp * rng.standard_normal(n), amp * rng.standard_normal(n)  # every mode, the stiff ones too
        plant = flexarm.Plant(c)
        plant.set_state(0.0, amp, -amp, w0, v0)
        x = plant.state.copy()
        xb = x.copy()
        worst = worst_b = 0.0
        for k in range(50):
            u = amp * np.array([np.sin(0.3 * k), np.cos(0.7 * k)])
            plant.set_inputs(u[0], u[1], disturbance=False)
            plant.advance(T)
            x = Ad @ x + Bd @ u
            xb = Ab @ xb + Bb @ u
            scale = np.max(np.abs(xb))
            worst = max(worst, np.max(np.abs(plant.state - x)) / scale)
            worst_b = max(worst_b, np.max(np.abs(plant.state - xb)) / scale)
        print(f"kelvin_voigt {kv}: relative difference to cont2discrete {worst:.3e}, to balanced expm {worst_b:.3e}")
        assert worst_b < bound, f"kelvin_voigt {kv}: relative difference {worst_b:.3e}"
        assert worst < 10 * bound, f"kelvin_voigt {kv}: relative difference {worst:.3e}"
        # and the discretisation does depend on the step: one sample is not the identity
        assert np.max(np.abs(Ad - np.eye(s))) > 1e-3
