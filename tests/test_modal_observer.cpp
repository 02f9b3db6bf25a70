// The modal (reduced-order) observer of Remark 7 against the plant it estimates, and against
// the full PDE observer run in the same loop.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include "analytic.hpp"
#include "flexarm/loop/plant_sensing.hpp"
#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/pds.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/observer/modal_observer.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"
#include "test_support.hpp"

using namespace flexarm;

namespace {

// The faulty initial estimate of Section 5 (beam/shapes.hpp).
Eigen::VectorXd tip_shape(const SpatialOperator<double>& op, double w_tip) { return tip_load_shape(op, w_tip); }

struct Series {
  std::vector<double> z_tip, z_l2, w_hat_l2;
  std::vector<double> floor_l2;  // |w - P_m w|_L2: best any m-mode estimate can do (modal only)
  std::vector<Eigen::VectorXd> w_hat;  // only when keep_profiles
};

struct LoopRun {
  std::vector<double> t, w_l2;
  Series pde;
  std::vector<Series> modal;
  double w_tip_hat0_modal_min = 0, w_tip_hat0_modal_max = 0;
};

// The PDS loop of tests/test_observer.cpp (Chebyshev N = 20, continuous PDS, started on the
// reference theta0 = 0.62, exact sensor). A PdeObserver and one ModalObserver per entry of
// `modes` run side by side on the same measurements, all started at the faulty tip-load
// profile w_hat(l) = w_tip_hat0 (projected onto the modes), at rest.
// plant_w0: optional initial deflection of the plant (at rest; default undeformed), and then
// the observers start at the truth (projected onto the modes) instead of the faulty profile.
LoopRun run_pds(const std::vector<int>& modes, const ObserverSettings& os, double T, double duration, double w_tip_hat0,
            bool keep_profiles = false, const Eigen::VectorXd* plant_w0 = nullptr) {
  test_support::PdsRig rig(plant_w0);
  const Model& model = rig.model;
  const auto& op = rig.op;
  Plant& plant = rig.plant;
  const Eigen::VectorXd w0 = plant_w0 ? *plant_w0 : tip_shape(op, w_tip_hat0), v0 = Eigen::VectorXd::Zero(op.dofs());
  PdeObserver<double> pde(model, op);
  pde.configure(os, T);
  pde.reset(w0, v0);
  std::vector<std::unique_ptr<ModalObserver<double>>> obs, proj;
  LoopRun run;
  run.w_tip_hat0_modal_min = 1e9;
  run.w_tip_hat0_modal_max = -1e9;
  for (int m : modes) {
    obs.push_back(std::make_unique<ModalObserver<double>>(model, op));
    obs.back()->configure(os, m, T);
    obs.back()->reset(w0, v0);
    proj.push_back(std::make_unique<ModalObserver<double>>(model, op));
    proj.back()->configure(os, m, T);  // only its reset(): the mass-weighted projection P_m
    run.w_tip_hat0_modal_min = std::min(run.w_tip_hat0_modal_min, obs.back()->w_tip_hat());
    run.w_tip_hat0_modal_max = std::max(run.w_tip_hat0_modal_max, obs.back()->w_tip_hat());
  }
  run.modal.resize(modes.size());
  auto record = [&](Series& s, const Eigen::VectorXd& w_hat) {
    s.z_tip.push_back(plant.w_tip() - w_hat(op.dofs() - 1));
    s.z_l2.push_back(l2_norm(op, plant.w() - w_hat));
    s.w_hat_l2.push_back(l2_norm(op, w_hat));
    if (keep_profiles) s.w_hat.push_back(w_hat);
  };
  const long K = std::lround(duration / T);
  for (long k = 0; k <= K; ++k) {
    run.t.push_back(plant.time());
    run.w_l2.push_back(l2_norm(op, plant.w()));
    record(run.pde, pde.w_hat());
    for (std::size_t i = 0; i < obs.size(); ++i) {
      record(run.modal[i], obs[i]->w_hat());
      proj[i]->reset(plant.w(), plant.w_t());
      run.modal[i].floor_l2.push_back(l2_norm(op, plant.w() - proj[i]->w_hat()));
    }
    if (k == K) break;
    const ArmInputs<double> u = plant.current_inputs();
    const Measurement m = ExactSensor::measure(plant);
    EXPECT_EQ(pde.step(m, u.tau, u.F_b), ObserverStatus::Ok);
    for (auto& o : obs) EXPECT_EQ(o->step(m, u.tau, u.F_b), ObserverStatus::Ok);
    plant.advance(T);
  }
  return run;
}

double max_on(const std::vector<double>& t, const std::vector<double>& x, double t0, double t1) {
  double r = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] <= t1) r = std::max(r, std::abs(x[i]));
  return r;
}

double rms_on(const std::vector<double>& t, const std::vector<double>& x, double t0, double t1) {
  double s = 0;
  long n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] <= t1) {
      s += x[i] * x[i];
      ++n;
    }
  return n ? std::sqrt(s / n) : 0.0;
}

}  // namespace

TEST(ModalObserver, ClampedModesAreMassOrthonormalAndMatchTheContinuum) {
  // Chebyshev N = 20, the plant's own operator. The shapes are normalised so that
  // phi^T diag(mu) phi = 1 (= rho A int phi^2 + M phi(l)^2, Remark 9 with the tip mass).
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  ASSERT_EQ(op.dofs(), 20);
  ModalObserver<double> obs(model, op);
  const int n = op.dofs();
  const Eigen::MatrixXd& Phi = obs.all_mode_shapes();
  const Eigen::MatrixXd G = Phi.transpose() * obs.beam().node_masses().asDiagonal() * Phi;
  std::printf("modal: max |Im lambda|/|lambda| over the %d clamped eigenvalues = %.2e\n", n, obs.max_imag_ratio());
  // S is not symmetric for Chebyshev (the lumped quadrature is not exact for the products of
  // the degree-(N+2) shapes), so the discrete shapes are mass-orthogonal only up to a
  // spectrally small error that grows with the mode number (docs/observer-modal.md).
  std::printf("modal: mass-orthogonality of the first m modes, max |Phi^T diag(mu) Phi - I|:\n");
  std::vector<double> orth(n + 1, 0.0);
  for (int m = 1; m <= n; ++m) {
    orth[m] = (G.topLeftCorner(m, m) - Eigen::MatrixXd::Identity(m, m)).cwiseAbs().maxCoeff();
    std::printf("  m = %2d: %.2e  (omega_m = %.6e rad/s)\n", m, orth[m], obs.all_omega()(m - 1));
  }
  EXPECT_LT(orth[3], 1e-10);  // measured 1.5e-11
  EXPECT_LT(orth[4], 2e-7);   // measured 6.4e-8: the 4th mode misses 1e-8
  EXPECT_GT(orth[8], 1e-3);   // measured 1.5e-2: not orthogonal, hence the exact Galerkin matrices
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(G);
  const double cond = svd.singularValues()(0) / svd.singularValues()(n - 1);
  std::printf("  cond(Phi^T diag(mu) Phi) for all %d modes = %.3f\n", n, cond);
  EXPECT_LT(cond, 2.5);  // measured 1.25: the complete basis is well conditioned
  EXPECT_LT(obs.max_imag_ratio(), 1e-12);
  // frequencies against the continuum clamped beam with tip mass (independent of the code)
  const auto exact = truth::clamped_tip_mass_frequencies(model.rho_A(), model.EI(), model.length(), model.tip_mass(), 6);
  for (int i = 0; i < 6; ++i) {
    const double rel = std::abs(obs.all_omega()(i) - exact[i]) / exact[i];
    std::printf("  omega_%d = %.9e rad/s, continuum %.9e, rel. error %.1e\n", i + 1, obs.all_omega()(i), exact[i], rel);
    EXPECT_LT(rel, 1e-9);  // measured <= 1.4e-10
  }
  // the shapes are eigenvectors: EI S phi = omega^2 diag(mu) phi
  for (int i = 0; i < 8; ++i) {
    const Eigen::VectorXd res = model.EI() * op.stiffness * Phi.col(i) -
                                obs.all_omega()(i) * obs.all_omega()(i) * obs.beam().node_masses().cwiseProduct(Phi.col(i));
    EXPECT_LT(res.norm() / (obs.all_omega()(i) * obs.all_omega()(i)), 1e-9) << "mode " << i + 1;
  }
  // the Galerkin matrices used by the observer: Ke = EI Phi^T S Phi = Mm Omega^2
  obs.configure(ObserverSettings{}, 8, 1e-3);
  const Eigen::MatrixXd MmOm2 = obs.modal_mass() * obs.omega().cwiseAbs2().asDiagonal();
  const double ke_err = (obs.modal_stiffness() - MmOm2).cwiseAbs().maxCoeff() / MmOm2.cwiseAbs().maxCoeff();
  std::printf("  m = 8: max |EI Phi^T S Phi - Mm Omega^2| / max |Mm Omega^2| = %.2e\n", ke_err);
  EXPECT_LT(ke_err, 1e-10);
  // finite differences: S is symmetric, the shapes are mass-orthonormal to rounding
  const SpatialOperator<double> fd = FiniteDifferenceOperator<double>(cfg.plant.length, 32);
  ModalObserver<double> ofd(model, fd);
  const Eigen::MatrixXd Gfd = ofd.all_mode_shapes().transpose() * ofd.beam().node_masses().asDiagonal() * ofd.all_mode_shapes();
  const double orth_fd = (Gfd - Eigen::MatrixXd::Identity(32, 32)).cwiseAbs().maxCoeff();
  std::printf("  fd N = 32, all 32 modes: max |Phi^T diag(mu) Phi - I| = %.2e\n", orth_fd);
  EXPECT_LT(orth_fd, 1e-11);
}

TEST(ModalObserver, TipConvergesAndProfileErrorShrinksWithTheModes) {
  // Section 5 scenario: plant undeformed on the reference, estimate at w_hat(l) = 0.10 m.
  const std::vector<int> modes = {2, 4, 8};
  ObserverSettings os;
  const LoopRun r = run_pds(modes, os, 1e-3, 5.0, 0.10);
  std::printf("modal: initial projected tip estimate w_hat(l) in [%.5f, %.5f] m (m = 2..8)\n", r.w_tip_hat0_modal_min,
              r.w_tip_hat0_modal_max);
  const double w_scale = max_on(r.t, r.w_l2, 1.0, 5.0);
  struct Stats {
    double t_tip = 0, t_prof = 0, int01 = 0, ztip = 0, zmax = 0, zrms = 0;
  };
  auto report = [&](const char* name, const Series& s) {
    Stats st;
    const double z0 = s.z_l2.front();
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      if (std::abs(s.z_tip[i]) >= 1e-3) st.t_tip = r.t[i];
      if (s.z_l2[i] >= 0.01 * z0) st.t_prof = r.t[i];
      if (r.t[i] < 1.0) st.int01 += 1e-3 * s.z_l2[i];
    }
    st.ztip = max_on(r.t, s.z_tip, 1.0, 5.0);
    st.zmax = max_on(r.t, s.z_l2, 1.0, 5.0);
    st.zrms = rms_on(r.t, s.z_l2, 1.0, 5.0);
    std::printf("  %-9s |z(l)|<1e-3 m after %.3f s, z_l2<1%% z_l2(0) after %.3f s, int_0^1 z_l2 = %.3e m s; "
                "on [1, 5] s: max |z(l)| = %.3e m, max z_l2 = %.3e m, rms z_l2 = %.3e m\n",
                name, st.t_tip, st.t_prof, st.int01, st.ztip, st.zmax, st.zrms);
    return st;
  };
  std::printf("modal vs PDE observer (PDS loop, T = 1 ms, 5 s; max |w|_L2 on [1, 5] s = %.3e m):\n", w_scale);
  const Stats pde = report("PDE", r.pde);
  std::vector<Stats> mod;
  for (std::size_t i = 0; i < modes.size(); ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "modal m=%d", modes[i]);
    mod.push_back(report(name, r.modal[i]));
  }
  EXPECT_GT(r.pde.z_l2.front(), 0.01);
  EXPECT_LE(pde.t_tip, 1.0);
  for (std::size_t i = 0; i < modes.size(); ++i) {
    EXPECT_LE(mod[i].t_tip, 1.0) << "m = " << modes[i];  // tip within 1% of 0.10 m by 1 s, stays to 5 s
    EXPECT_LT(mod[i].ztip, 1e-3) << "m = " << modes[i];
    std::printf("  m = %d vs PDE: max z_l2 ratio %.3f, rms ratio %.3f, transient int ratio %.3f\n", modes[i],
                mod[i].zmax / pde.zmax, mod[i].zrms / pde.zrms, mod[i].int01 / pde.int01);
  }
  // more modes, better profile (after convergence, where the truncation shows)
  EXPECT_LT(mod[2].zmax, mod[0].zmax);
  EXPECT_LT(mod[2].zrms, mod[0].zrms);
  EXPECT_LE(mod[1].zrms, mod[0].zrms);
  // against the PDE observer, ~2x over the measured ratios (docs/observer-modal.md)
  EXPECT_LT(mod[0].zmax, 3.0 * pde.zmax);  // m = 2: measured 1.49
  EXPECT_LT(mod[1].zmax, 2.0 * pde.zmax);  // m = 4: measured 1.01
  EXPECT_LT(mod[2].zmax, 2.0 * pde.zmax);  // m = 8: measured 1.00
  EXPECT_LT(mod[2].zmax, 2e-3 * w_scale);  // measured 1e-3: the sampling floor of both observers
}

TEST(ModalObserver, HigherModeContentNeedsMoreModes) {
  // The Section 5 run has small, smooth deflections (a quasi-static first-mode shape) where
  // even 2 modes reach the floor set by sampling. Here the truncation is isolated: the plant
  // starts deformed in its own clamped modes 1, 3 and 5 (1 mm L2 each, at rest) in the same PDS
  // loop, every observer starts at the truth (projected onto its modes), and T = 10 us so that
  // the sample-and-hold error of the measurements and inputs (first order in omega T; omega_5 =
  // 7.9e3 rad/s) stays below the truncation error. An m-mode estimate cannot be better than the
  // part of the deflection outside its modes, ~|w - P_m w|_L2 (mass-weighted projection P_m).
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  const ModalObserver<double> shapes(model, op);
  const Eigen::MatrixXd& Phi = shapes.all_mode_shapes();
  const int n = op.dofs();
  Eigen::VectorXd w0 = Eigen::VectorXd::Zero(n);
  for (int i : {0, 2, 4}) w0 += 1e-3 / l2_norm(op, Phi.col(i)) * Phi.col(i);
  const std::vector<int> modes = {2, 4, 8};
  const double t1 = 0.05, T = 1e-5;
  const LoopRun r = run_pds(modes, ObserverSettings{}, T, t1, 0.0, false, &w0);
  const double pde = rms_on(r.t, r.pde.z_l2, 0.0, t1);
  std::printf("modal, plant started in modes 1+3+5 (T = %.0e s, %.2f s, rms |w|_L2 = %.3e m), rms on [0, %.2f] s:\n", T,
              t1, rms_on(r.t, r.w_l2, 0.0, t1), t1);
  std::printf("  PDE observer: z_l2 %.3e m\n", pde);
  std::vector<double> e, fl;
  for (std::size_t i = 0; i < modes.size(); ++i) {
    e.push_back(rms_on(r.t, r.modal[i].z_l2, 0.0, t1));
    fl.push_back(rms_on(r.t, r.modal[i].floor_l2, 0.0, t1));
    std::printf("  modal m = %d: z_l2 %.3e m (%.2f x PDE), truncation floor |w - P_m w|_L2 %.3e m (z/floor %.2f)\n",
                modes[i], e.back(), e.back() / pde, fl.back(), e.back() / fl.back());
  }
  // measured: m = 2, 4 at 1.15x, 1.13x their floors and 12x, 9x the PDE observer; m = 8 as the PDE observer
  EXPECT_LT(e[1], 0.9 * e[0]);   // measured 0.74
  EXPECT_LT(e[2], 0.25 * e[1]);  // measured 0.11
  EXPECT_LT(e[2], 1.5 * pde);    // measured 1.00
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(e[i], 0.8 * fl[i]) << "m = " << modes[i];
    EXPECT_LT(e[i], 2.0 * fl[i]) << "m = " << modes[i];
  }
}

TEST(ModalObserver, AllModesReproduceThePdeObserver) {
  // m = N: the basis is complete, the Galerkin system is the nodal one in other coordinates,
  // and the same generalised-alpha scheme gives the same estimate up to rounding.
  for (bool model_thdd : {true, false}) {
    ObserverSettings os;
    os.thdd_from_model = model_thdd;
    const LoopRun r = run_pds({20}, os, 1e-3, 1.0, 0.10, true);
    double dmax = 0, wmax = 0, dtip = 0;
    for (std::size_t k = 0; k < r.t.size(); ++k) {
      dmax = std::max(dmax, std::abs(r.modal[0].z_l2[k] - r.pde.z_l2[k]));
      wmax = std::max(wmax, r.pde.w_hat_l2[k]);
      dtip = std::max(dtip, std::abs(r.modal[0].z_tip[k] - r.pde.z_tip[k]));
    }
    double dprof = 0;
    for (std::size_t k = 0; k < r.t.size(); ++k) dprof = std::max(dprof, (r.modal[0].w_hat[k] - r.pde.w_hat[k]).cwiseAbs().maxCoeff());
    std::printf("modal m = N = 20 vs PDE observer (%s thdd, 1 s from the faulty start): max nodal |dw_hat| = %.2e m, "
                "max |dw_hat(l)| = %.2e m, max |dz_l2| = %.2e m (max |w_hat|_L2 = %.3e m)\n",
                model_thdd ? "model" : "measured", dprof, dtip, dmax, wmax);
    EXPECT_LT(dprof, 1e-9 * wmax);
  }
}

TEST(ModalObserver, FixedSizeMatchesDynamicSize) {
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  const ChebyshevOperator<double, 20> op20(cfg.plant.length);
  ModalObserver<double> a(model, op);
  ModalObserver<double, 20> b(model, op20);
  a.configure(ObserverSettings{}, 4, 1e-3);
  b.configure(ObserverSettings{}, 4, 1e-3);
  const Eigen::VectorXd w0 = tip_shape(op, 0.05);
  a.reset(w0, 0 * w0);
  b.reset(Eigen::Matrix<double, 20, 1>(w0), Eigen::Matrix<double, 20, 1>::Zero());
  Measurement m;
  m.theta = 0.3;
  m.theta_d = 0.5;
  for (int k = 0; k < 500; ++k) {
    m.theta += 1e-3 * m.theta_d;
    m.w_tip = 0.01 * std::sin(0.01 * k);
    ASSERT_EQ(a.step(m, 1.0, -0.5), ObserverStatus::Ok);
    ASSERT_EQ(b.step(m, 1.0, -0.5), ObserverStatus::Ok);
  }
  EXPECT_LT((a.w_hat() - b.w_hat()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ModalObserver, SubstepsAreStepsOfTheShorterPeriod) {
  // substeps = 2 at T is, with the measurement held, two steps of one observer configured at T/2.
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  ObserverSettings two;
  two.substeps = 2;
  ModalObserver<double> a(model, op), b(model, op);
  a.configure(two, 6, 1e-3);
  b.configure(ObserverSettings{}, 6, 5e-4);
  const Eigen::VectorXd w0 = tip_shape(op, 0.05);
  a.reset(w0, 0 * w0);
  b.reset(w0, 0 * w0);
  Measurement m;
  m.theta = 0.3;
  m.theta_d = 0.5;
  double d = 0;
  for (int k = 0; k < 1000; ++k) {
    m.theta += 1e-3 * m.theta_d;
    m.w_tip = 0.01 * std::sin(0.02 * k);
    m.w_tip_d = 0.2 * std::cos(0.02 * k);
    ASSERT_EQ(a.step(m, 1.0, -0.5), ObserverStatus::Ok);
    ASSERT_EQ(b.step(m, 1.0, -0.5), ObserverStatus::Ok);
    ASSERT_EQ(b.step(m, 1.0, -0.5), ObserverStatus::Ok);
    d = std::max(d, (a.w_hat() - b.w_hat()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(d, 1e-12);
}

TEST(ModalObserver, ValidatesSettingsAndRejectsNonFiniteMeasurements) {
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  ModalObserver<double> obs(model, op);
  for (int bad : {0, -1, 21}) {
    try {
      obs.configure(ObserverSettings{}, bad, 1e-3);
      ADD_FAILURE() << "modes = " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("observer.modes"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(obs.configure(ObserverSettings{-1.0}, 4, 1e-3), std::invalid_argument);
  EXPECT_THROW(obs.configure(ObserverSettings{}, 4, 0.0), std::invalid_argument);
  ObserverSettings paper;
  paper.paper_injection = true;
  EXPECT_THROW(obs.configure(paper, 4, 1e-3), std::invalid_argument);
  Measurement m;
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::RejectedMeasurement);  // not configured
  obs.configure(ObserverSettings{}, 4, 1e-3);
  const Eigen::VectorXd w0 = tip_shape(op, 0.01);
  obs.reset(w0, Eigen::VectorXd::Zero(op.dofs()));
  const Eigen::VectorXd w_start = obs.w_hat();
  // the tip-load shape is smooth: 4 modes reproduce it to ~1e-4 relative
  EXPECT_LT((w_start - w0).cwiseAbs().maxCoeff(), 1e-3 * 0.01);
  m.theta = 0.1;
  m.w_tip = std::nan("");
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::RejectedMeasurement);
  EXPECT_EQ((obs.w_hat() - w_start).norm(), 0.0);
  m.w_tip = 0.0;
  EXPECT_EQ(obs.step(m, std::numeric_limits<double>::infinity(), 0.0), ObserverStatus::RejectedMeasurement);
  EXPECT_EQ(obs.step(m, 0.0, std::nan("")), ObserverStatus::RejectedMeasurement);
  EXPECT_EQ((obs.w_hat() - w_start).norm(), 0.0);
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::Ok);
  EXPECT_TRUE(obs.w_hat().allFinite());
  EXPECT_NE((obs.w_hat() - w_start).norm(), 0.0);
  ObserverSettings measured;
  measured.thdd_from_model = false;  // needs theta_dd in the measurement
  obs.configure(measured, 4, 1e-3);
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::RejectedMeasurement);
  m.theta_dd = 0.0;
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::Ok);
  static_assert(noexcept(obs.step(m, 0.0, 0.0)), "step() must be noexcept");
  static_assert(noexcept(obs.reset(w0, w0)), "reset() must be noexcept");
}

TEST(ModalObserver, StepCostIndicative) {
  // Wall-clock cost of step(), best of 5 x 10000 steps (indicative only: machine and load dependent,
  // nothing is asserted). Chebyshev N = 20, model thdd, substeps 1.
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  const ChebyshevOperator<double, 20> op20(cfg.plant.length);
  Measurement m;
  m.theta_d = 0.8;
  m.w_tip = 0.001;
  auto time_steps = [&](auto& obs) {  // best of 5 runs of 10000 steps, after a warm-up run
    const int K = 10000;
    double best = 1e30;
    for (int rep = 0; rep < 6; ++rep) {
      Measurement mm = m;
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < K; ++k) {
        mm.theta = 0.3 + 1e-3 * k * mm.theta_d;
        (void)obs.step(mm, 2.0, -1.0);
      }
      const auto t1 = std::chrono::steady_clock::now();
      if (rep > 0) best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count() / K);
    }
    return best;
  };
  const Eigen::VectorXd w0 = tip_shape(op, 0.01), v0 = Eigen::VectorXd::Zero(op.dofs());
  PdeObserver<double> pde(model, op);
  pde.configure(ObserverSettings{}, 1e-3);
  pde.reset(w0, v0);
  PdeObserver<double, 20> pde20(model, op20);
  pde20.configure(ObserverSettings{}, 1e-3);
  pde20.reset(Eigen::Matrix<double, 20, 1>(w0), Eigen::Matrix<double, 20, 1>(v0));
  std::printf("step cost (us/step, 10000 steps, indicative): PDE dynamic %.3f, PDE fixed<20> %.3f\n", time_steps(pde),
              time_steps(pde20));
  for (int modes : {1, 2, 4, 8, 20}) {
    ModalObserver<double> a(model, op);
    a.configure(ObserverSettings{}, modes, 1e-3);
    a.reset(w0, v0);
    ModalObserver<double, 20> b(model, op20);
    b.configure(ObserverSettings{}, modes, 1e-3);
    b.reset(Eigen::Matrix<double, 20, 1>(w0), Eigen::Matrix<double, 20, 1>(v0));
    std::printf("  modal m = %2d: dynamic %.3f, fixed<20> %.3f\n", modes, time_steps(a), time_steps(b));
  }
}
