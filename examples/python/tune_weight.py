#!/usr/bin/python3
"""Tune one controller weight with scipy.optimize against a run metric (docs/python.md).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/tune_weight.py [--t-end 2] [--short]

The scenario is configs/sampled/smooth_1khz.yaml with the discrete LQG (controller.type lqg,
docs/lqg.md) at T = 1 ms. The tuned weight is controller.lqg.r_tau, the penalty on the hub
torque rate, searched on a log scale by scipy.optimize.minimize_scalar (bounded). The metric
is a trade-off between tracking and effort over the run, both from flexarm.run's metrics:

    J(r_tau) = atem_theta / 1e-4 rad + mim_tau / 10 N m

(mean |theta - theta_r| against 0.1 mrad, peak |tau| against 10 N m, over the whole run:
metrics.t_from = 0, metrics.t_to = t_end; the scales are the example's choice). --short: a short horizon and few evaluations (what the test suite runs).
"""
import argparse
import math
import os

import scipy.optimize

import flexarm

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
KEY = "controller.lqg.r_tau"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=os.path.join(ROOT, "configs", "sampled", "smooth_1khz.yaml"))
    ap.add_argument("--t-end", type=float, default=2.0, help="simulated time per evaluation [s]")
    ap.add_argument("--short", action="store_true", help="t_end 0.2 s, at most 6 evaluations")
    a = ap.parse_args()
    t_end, maxiter = (0.2, 6) if a.short else (a.t_end, 25)

    base = flexarm.load_config(a.config, overrides={"controller.type": "lqg", "simulation.t_end": t_end,
                                                       "metrics.t_from": 0.0, "metrics.t_to": t_end})
    history = []

    def cost(log10_r):
        cfg = flexarm.load_config(base, overrides={KEY: 10.0 ** log10_r})
        m = flexarm.run(cfg)["metrics"]
        j = m["atem_theta"] / 1e-4 + m["mim_tau"] / 10.0
        if not math.isfinite(j):
            j = 1e12  # a diverged run is the worst case
        history.append((log10_r, j, m["atem_theta"], m["mim_tau"]))
        print(f"  {KEY} = {10.0 ** log10_r:.4g}: J = {j:.6g} (atem_theta {m['atem_theta']:.4g} rad, "
              f"mim_tau {m['mim_tau']:.4g} N m)", flush=True)
        return j

    start = math.log10(base[KEY])
    print(f"tuning {KEY} (start {base[KEY]:g}) on {a.config}, t_end {t_end} s")
    j0 = cost(start)
    res = scipy.optimize.minimize_scalar(cost, bounds=(start - 2, start + 2), method="bounded",
                                         options={"maxiter": maxiter, "xatol": 0.05})
    best = min(history, key=lambda h: h[1])
    print(f"best {KEY} = {10.0 ** best[0]:.4g}: J = {best[1]:.6g} (start J = {j0:.6g}); "
          f"{res.nfev} evaluations, {res.message}")


if __name__ == "__main__":
    main()
