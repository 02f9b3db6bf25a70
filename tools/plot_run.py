#!/usr/bin/python3
"""Plot flexarm-sim run CSVs in the panel layouts of the paper's Figures 3, 4, 5, 7 and 9.

usage:
  tools/plot_run.py RUN.csv -o OUT.png [--profile PROFILE.csv]            overview (default)
  tools/plot_run.py RUN.csv --figure 3 -o fig3.png [--length 1.0]         tracking
  tools/plot_run.py RUN.csv --figure 4 --profile PROFILE.csv -o fig4.png  deflection, estimate
  tools/plot_run.py RUN.csv --figure 5 -o fig5.png                        inputs
  tools/plot_run.py RUN.csv --figure 7 --profile PROFILE.csv -o fig7.png  noise + disturbance
  tools/plot_run.py MPOC.csv --figure 9 --compare PDS.csv -o fig9.png     MPOC against PDS
  tools/plot_run.py RUN.csv --figure all --profile P.csv -o DIR/nominal   fig3/4/5 as DIR/nominal_fig3.png ...

Headless (Agg backend). The deflection surface w(xi, t) (Figures 4c, 7e) comes from the
`--profile` output of `flexarm-sim run`. Endpoint positions (Figure 3c, 3d) are those of the
deflected tip in the inertial frame: x = l cos(theta) - w(l) sin(theta),
y = l sin(theta) + w(l) cos(theta) (the hub at the origin).
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path, required=()):
    try:
        with open(path) as f:
            header = f.readline().strip().split(",")
    except OSError as e:
        sys.exit(f"plot_run.py: {path}: {e.strerror}")
    data = np.genfromtxt(path, delimiter=",", skip_header=1, ndmin=2)
    if data.size == 0:
        sys.exit(f"plot_run.py: {path}: no data rows")
    d = {name: data[:, i] for i, name in enumerate(header)}
    for key in required:
        if key not in d:
            sys.exit(f"plot_run.py: {path}: missing column '{key}'")
    return d


def profile_grid(path):
    """(t, xi, W[xi, t]) from a profile CSV (columns t, xi, w)."""
    p = read_csv(path, ("t", "xi", "w"))
    ts = np.unique(p["t"])
    xs = np.unique(p["xi"])
    W = np.full((len(xs), len(ts)), np.nan)
    W[np.searchsorted(xs, p["xi"]), np.searchsorted(ts, p["t"])] = p["w"]
    return ts, xs, W


def surface(fig, spec, path, title):
    ts, xs, W = profile_grid(path)
    ax = fig.add_subplot(spec, projection="3d")
    T, X = np.meshgrid(ts, xs)
    ax.plot_surface(T, X, W, cmap="viridis", linewidth=0, antialiased=False, rstride=1,
                    cstride=max(1, len(ts) // 400))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("xi [m]")
    ax.set_zlabel("w [m]")
    ax.set_title(title, fontsize=9)
    return ax


def finish(axes):
    for x in axes:
        x.set_xlabel("t [s]")
        x.grid(True, alpha=0.3)


def figure_overview(d, a):
    n = 5 if a.profile else 4
    fig, ax = plt.subplots(n, 1, figsize=(8, 2.2 * n))
    t = d["t"]
    ax[0].plot(t, d["theta"], label="theta")
    ax[0].plot(t, d["theta_r"], "--", label="theta_r")
    ax[0].set_ylabel("angle [rad]")
    ax[0].legend(loc="upper right")
    err = np.abs(d["theta"] - d["theta_r"])
    # the log axis from the run's own error level: an exact start (error 0 at t = 0) would
    # otherwise stretch it down to the 1e-16 offset
    pos = err[err > 0]
    floor = max(0.5 * pos.min(), 1e-9 * pos.max()) if pos.size else 1e-16
    ax[1].semilogy(t, np.maximum(err, floor))
    ax[1].set_ylim(bottom=floor)
    ax[1].set_ylabel("|theta - theta_r|")
    ax[2].plot(t, d["w_tip"])
    ax[2].set_ylabel("w(l) [m]")
    ax[3].plot(t, d["tau"], label="tau [N m]")
    ax[3].plot(t, d["F_b"], label="F_b [N]")
    ax[3].set_ylabel("inputs")
    ax[3].legend(loc="upper right")
    finish(ax[:4])
    # the scenario's name (--title, or the run CSV's name); callers passing their own namespace
    # (examples/python/nominal_plot.py) may have neither
    title = getattr(a, "title", None) or (os.path.splitext(os.path.basename(a.run))[0] if getattr(a, "run", None) else None)
    if title:
        fig.suptitle(title)
    if a.profile:
        ts, xs, W = profile_grid(a.profile)
        m = ax[4].pcolormesh(ts, xs, W, shading="auto", cmap="RdBu_r")
        fig.colorbar(m, ax=ax[4], label="w [m]")
        ax[4].set_xlabel("t [s]")
        ax[4].set_ylabel("xi [m]")
    return fig


def figure3(d, a):
    t, th, w = d["t"], d["theta"], d["w_tip"]
    l = a.length
    thr_d = np.gradient(d["theta_r"], t)  # the reference's rate (the CSV has theta_r only)
    fig, ax = plt.subplots(2, 2, figsize=(10, 6))
    ax = ax.ravel()
    ax[0].plot(t, th, label="theta")
    ax[0].plot(t, d["theta_r"], "--", label="theta_r")
    ax[0].set_ylabel("(a) joint angle [rad]")
    ax[1].plot(t, d["theta_d"], label="theta_d")
    ax[1].plot(t, thr_d, "--", label="d theta_r / dt")
    ax[1].set_ylabel("(b) joint velocity [rad/s]")
    ax[2].plot(t, l * np.cos(th) - w * np.sin(th), label="x(l)")
    ax[2].plot(t, l * np.cos(d["theta_r"]), "--", label="rigid, theta_r")
    ax[2].set_ylabel("(c) endpoint x [m]")
    ax[3].plot(t, l * np.sin(th) + w * np.cos(th), label="y(l)")
    ax[3].plot(t, l * np.sin(d["theta_r"]), "--", label="rigid, theta_r")
    ax[3].set_ylabel("(d) endpoint y [m]")
    for x in ax:
        x.legend(loc="upper right", fontsize=8)
    finish(ax)
    return fig


def figure4(d, a):
    need(d, a.run, ("w_tip_hat", "u_ob"))
    t = d["t"]
    fig = plt.figure(figsize=(10, 8))
    g = fig.add_gridspec(2, 2)
    a0 = fig.add_subplot(g[0, 0])
    a0.plot(t, d["w_tip"], label="w(l)")
    a0.plot(t, d["w_tip_hat"], "--", label="w_hat(l)")
    a0.set_ylabel("(a) endpoint deflection [m]")
    a0.legend(loc="upper right", fontsize=8)
    a1 = fig.add_subplot(g[0, 1])
    a1.plot(t, d["u_ob"])
    a1.set_ylabel("(b) observer input u_ob [N]")
    finish([a0, a1])
    if a.profile:
        surface(fig, g[1, :], a.profile, "(c) deflection w(xi, t)")
    return fig


def figure5(d, a):
    t = d["t"]
    fig, ax = plt.subplots(2, 1, figsize=(8, 5))
    ax[0].plot(t, d["tau"])
    ax[0].set_ylabel("(a) tau [N m]")
    ax[1].plot(t, d["F_b"])
    ax[1].set_ylabel("(b) F_b [N]")
    finish(ax)
    return fig


def figure7(d, a):
    t = d["t"]
    fig = plt.figure(figsize=(10, 10))
    g = fig.add_gridspec(3, 2)
    ax = [fig.add_subplot(g[0, 0]), fig.add_subplot(g[0, 1]), fig.add_subplot(g[1, 0]), fig.add_subplot(g[1, 1])]
    ax[0].plot(t, d["theta"], label="theta")
    ax[0].plot(t, d["theta_r"], "--", label="theta_r")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[0].set_ylabel("(a) joint angle [rad]")
    ax[1].plot(t, d["theta_d"], label="theta_d")
    ax[1].plot(t, np.gradient(d["theta_r"], t), "--", label="d theta_r / dt")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[1].set_ylabel("(b) joint velocity [rad/s]")
    ax[2].plot(t, d["tau"], lw=0.6)
    ax[2].set_ylabel("(c) tau [N m]")
    ax[3].plot(t, d["F_b"], lw=0.6)
    ax[3].set_ylabel("(d) F_b [N]")
    finish(ax)
    if a.profile:
        surface(fig, g[2, :], a.profile, "(e) deflection w(xi, t)")
    return fig


def figure9(d, a):
    if not a.compare:
        sys.exit("plot_run.py: --figure 9 needs --compare PDS.csv")
    p = read_csv(a.compare, ("t", "theta", "theta_r", "w_tip", "tau", "F_b"))
    fig, ax = plt.subplots(2, 2, figsize=(10, 6))
    ax = ax.ravel()
    for run, label, style in ((d, a.label, "-"), (p, a.compare_label, "--")):
        t = run["t"]
        ax[0].semilogy(t, np.abs(run["theta"] - run["theta_r"]) + 1e-16, style, label=label)
        ax[1].semilogy(t, np.abs(run["w_tip"]) + 1e-16, style, label=label)
        ax[2].plot(t, run["tau"], style, label=label, lw=0.8)
        ax[3].plot(t, run["F_b"], style, label=label, lw=0.8)
    ax[0].set_ylabel("(a) |theta - theta_r| [rad]")
    ax[1].set_ylabel("(b) |w(l)| [m]")
    ax[2].set_ylabel("(c) tau [N m]")
    ax[3].set_ylabel("(d) F_b [N]")
    for x in ax:
        x.legend(loc="upper right", fontsize=8)
    finish(ax)
    return fig


def need(d, path, keys):
    for k in keys:
        if k not in d:
            sys.exit(f"plot_run.py: {path}: missing column '{k}' (a run with an observer?)")


FIGURES = {"overview": figure_overview, "3": figure3, "4": figure4, "5": figure5, "7": figure7, "9": figure9}


def save(fig, path, dpi):
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    print(f"plot_run.py: wrote {path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="run CSV (flexarm-sim run -o)")
    ap.add_argument("-o", "--output", required=True, help="PNG file (with --figure all: a prefix)")
    ap.add_argument("--profile", help="profile CSV (flexarm-sim run --profile)")
    ap.add_argument("--figure", default="overview", choices=sorted(FIGURES) + ["all"])
    ap.add_argument("--compare", help="second run for --figure 9 (PDS)")
    ap.add_argument("--label", default="MPOC")
    ap.add_argument("--compare-label", default="PDS")
    ap.add_argument("--dpi", type=int, default=110, help="resolution of the PNG (default 110)")
    ap.add_argument("--title", help="overview title (default: the run CSV's name, e.g. the scenario)")
    ap.add_argument("--length", type=float, default=1.0, help="beam length l [m] for Figure 3 (default 1)")
    a = ap.parse_args()
    d = read_csv(a.run, ("t", "theta", "theta_d", "theta_r", "w_tip", "tau", "F_b"))
    if a.figure == "all":
        os.makedirs(os.path.dirname(a.output) or ".", exist_ok=True)
        for f in ("3", "4", "5"):
            save(FIGURES[f](d, a), f"{a.output}_fig{f}.png", a.dpi)
    else:
        save(FIGURES[a.figure](d, a), a.output, a.dpi)


if __name__ == "__main__":
    main()
