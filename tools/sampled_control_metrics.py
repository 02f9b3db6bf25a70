#!/usr/bin/env python3
"""The metrics of docs/sampled-control.md from run CSVs of flexarm-sim (columns of run_csv_header).

  /usr/bin/python3 tools/sampled_control_metrics.py RUN.csv [RUN2.csv ...] [--gravity-torque G]

Per CSV, on the samples present (the metrics interval is [3, 5] s as Table 4):
  mean|th-th_r| [3,5], mean|e1| [3,5], mean|w(l)| [3,5], max|w(l)| after 0.5 s,
  max_xi|w| on [3,5] (column w_beam_max) and its xi, max|tau| [3,5] and after 0.5 s,
  max|tau - tau_g| after 0.5 s with tau_g = (m/2) g l cos(theta): the hub's static share of gravity
  when F_b carries the tip's weight M g cos(theta), as the sampled controllers' gravity feed-forward
  does (docs/lqg.md, docs/sampled-control.md); pass --gravity-torque 31.1 ((m/2 + M) g l) for an
  arm whose hub alone holds the payload,
  max|F_b| [3,5] and over the whole run, t_end reached.
"""
import argparse
import math
import numpy as np


def load(path):
    with open(path) as f:
        head = f.readline().strip().split(",")
    d = np.genfromtxt(path, delimiter=",", skip_header=1)
    if d.ndim == 1:
        d = d[None, :]
    return {k: d[:, i] for i, k in enumerate(head)}


def metrics(c, tau_g_coef):
    t = c["t"]
    a = (t >= 3 - 1e-9) & (t <= 5 + 1e-9)
    late = t >= 0.5
    out = {}
    out["t_end"] = t[-1]
    def mean(x, m):
        return float(np.mean(np.abs(x[m]))) if m.any() else math.nan
    def mx(x, m):
        return float(np.max(np.abs(x[m]))) if m.any() else math.nan
    out["mean_th"] = mean(c["theta"] - c["theta_r"], a)
    out["mean_e1"] = mean(c["e1"], a)
    out["mean_wl"] = mean(c["w_tip"], a)
    out["max_wl_late"] = mx(c["w_tip"], late)
    out["max_wbeam"] = mx(c["w_beam_max"], a) if "w_beam_max" in c else math.nan
    if "w_beam_max" in c and a.any():
        i = np.argmax(np.where(a, c["w_beam_max"], -1))
        out["xi_wbeam"] = float(c["xi_beam_max"][i])
    else:
        out["xi_wbeam"] = math.nan
    out["max_tau"] = mx(c["tau"], a)
    out["max_tau_late"] = mx(c["tau"], late)
    out["max_tau_grav_late"] = mx(c["tau"] - tau_g_coef * np.cos(c["theta"]), late)
    out["max_F"] = mx(c["F_b"], a)
    out["max_F_all"] = mx(c["F_b"], t >= 0)
    out["max_F_late"] = mx(c["F_b"], late)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--gravity-torque", type=float, default=2.34 / 2 * 9.81 * 1.0,
                    help="the hub's static gravity torque at theta = 0 [N m]; default (m/2) g l = 11.48 "
                         "(Table 3, F_b carrying M g); (m/2 + M) g l = 31.1 when the hub holds the payload")
    a = ap.parse_args()
    keys = ["t_end", "mean_th", "mean_e1", "mean_wl", "max_wl_late", "max_wbeam", "xi_wbeam", "max_tau", "max_tau_late",
            "max_tau_grav_late", "max_F", "max_F_all", "max_F_late"]
    print("csv," + ",".join(keys))
    for p in a.csv:
        m = metrics(load(p), a.gravity_torque)
        print(p + "," + ",".join("%.4g" % m[k] for k in keys))


if __name__ == "__main__":
    main()
