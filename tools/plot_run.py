#!/usr/bin/python3
"""Plot a flexarm-sim run CSV: joint angle and reference, tracking error, tip deflection, inputs.

usage: tools/plot_run.py RUN.csv -o OUT.png [--profile PROFILE.csv]

Headless (Agg backend). With --profile the deflection surface w(xi, t) is drawn as a
colour map in an extra panel.
"""
import argparse
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--profile")
    a = ap.parse_args()
    d = read_csv(a.run)
    for key in ("t", "theta", "theta_r", "w_tip", "tau", "F_b"):
        if key not in d:
            sys.exit(f"plot_run.py: {a.run}: missing column '{key}'")
    n = 5 if a.profile else 4
    fig, ax = plt.subplots(n, 1, figsize=(8, 2.2 * n), sharex=False)
    t = d["t"]
    ax[0].plot(t, d["theta"], label="theta")
    ax[0].plot(t, d["theta_r"], "--", label="theta_r")
    ax[0].set_ylabel("angle [rad]")
    ax[0].legend(loc="upper right")
    ax[1].semilogy(t, np.abs(d["theta"] - d["theta_r"]) + 1e-16)
    ax[1].set_ylabel("|theta - theta_r|")
    ax[2].plot(t, d["w_tip"])
    ax[2].set_ylabel("w(l) [m]")
    ax[3].plot(t, d["tau"], label="tau [N m]")
    ax[3].plot(t, d["F_b"], label="F_b [N]")
    ax[3].set_ylabel("inputs")
    ax[3].legend(loc="upper right")
    for x in ax[:4]:
        x.set_xlabel("t [s]")
        x.grid(True, alpha=0.3)
    if a.profile:
        p = read_csv(a.profile)
        ts = np.unique(p["t"])
        xs = np.unique(p["xi"])
        W = np.full((len(xs), len(ts)), np.nan)
        ti = np.searchsorted(ts, p["t"])
        xi = np.searchsorted(xs, p["xi"])
        W[xi, ti] = p["w"]
        m = ax[4].pcolormesh(ts, xs, W, shading="auto", cmap="RdBu_r")
        fig.colorbar(m, ax=ax[4], label="w [m]")
        ax[4].set_xlabel("t [s]")
        ax[4].set_ylabel("xi [m]")
    fig.tight_layout()
    fig.savefig(a.output, dpi=110)
    print(f"plot_run.py: wrote {a.output}")


if __name__ == "__main__":
    main()
