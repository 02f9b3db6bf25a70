#!/usr/bin/python3
"""Plot flexarm-sim sweep results: Table 4 as a figure, Figures 6 and 8 of the paper, and
histograms / scatter plots of Monte-Carlo sweeps.

usage:
  tools/plot_sweep.py table4  SWEEP_DIR -o table4.png     configs/paper/table4.yaml's sweep
  tools/plot_sweep.py figure6 SWEEP_DIR -o fig6.png       configs/paper/figure6.yaml (c_delta)
  tools/plot_sweep.py figure8 SWEEP_DIR -o fig8.png       configs/paper/figure8.yaml (uncertainty %)
  tools/plot_sweep.py hist    SWEEP -o hist.png --metric atem_w_tip [--metric ...] [--log]
  tools/plot_sweep.py scatter SWEEP -o sc.png --metric atem_w_tip [--key plant.EI ...] [--log]

hist: one histogram per metric over the ok cases, with the mean and the 5/50/95 % quantiles
(type 7, as `flexarm-sim stats`) marked. scatter: the metric against each drawn / swept key
(default: every swept column of the summary), one panel per key; failed cases are counted in the
title. With --log the metric axis is logarithmic (hist: log-spaced bins).

SWEEP_DIR is a `flexarm-sim sweep -d` output directory (its summary.csv, and for figure8 the
per-case CSVs) or, for table4 and figure6, a summary CSV file itself. Headless (Agg).

Table 4: our ATEM / MIM beside the paper's published values (the numbers printed in the
paper's Table 4, copied below), one panel per metric, lambda columns and c_f columns apart.
The ATEM panels are logarithmic: ours and the paper's differ by orders of magnitude
(docs/paper-reproduction.md says why).
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# The paper's Table 4: columns lambda = 3, 4, 5, 6 (c_f = 0.05), then c_f = 0.03 .. 0.06 (lambda = 5).
PAPER_TABLE4 = {
    "atem_e1": [0.0674, 0.0457, 0.0312, 0.021, 0.0275, 0.0292, 0.0312, 0.0675],
    "atem_w_tip_hat": [0.0092, 0.0062, 0.0043, 0.0029, 0.0073, 0.0058, 0.0043, 0.0030],
    "mim_tau": [547.33, 547.08, 546.92, 546.95, 546.31, 547.23, 546.92, 545.07],
    "mim_F_b": [86.22, 86.17, 86.15, 86.16, 86.18, 86.18, 86.15, 86.08],
}
TABLE4_LABELS = {
    "atem_e1": ("ATEM e1 (joint angle)", True),
    "atem_w_tip_hat": ("ATEM w_hat(l) [m]", True),
    "mim_tau": ("MIM tau [N m]", False),
    "mim_F_b": ("MIM F_b [N]", False),
}


def read_summary(path):
    if os.path.isdir(path):
        path = os.path.join(path, "summary.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"plot_sweep.py: {path}: {e.strerror}")
    if not rows:
        sys.exit(f"plot_sweep.py: {path}: no cases")
    return path, rows


def column(rows, path, key):
    if key not in rows[0]:
        sys.exit(f"plot_sweep.py: {path}: missing column '{key}' (columns: {', '.join(rows[0])})")
    return np.array([float(r[key]) if r[key] not in ("", "nan") else np.nan for r in rows])


def table4(a):
    path, rows = read_summary(a.sweep)
    if len(rows) != 8:
        sys.exit(f"plot_sweep.py: {path}: Table 4 needs the 8 cases of configs/paper/table4.yaml (got {len(rows)})")
    lam = column(rows, path, "controller.mpoc.lambda_theta")
    cf = column(rows, path, "controller.mpoc.c_f")
    if a.text:
        write_table4_text(a.text, rows, path)
    fig, ax = plt.subplots(2, 4, figsize=(14, 6))
    for j, (key, (label, log)) in enumerate(TABLE4_LABELS.items()):
        ours = column(rows, path, key)
        paper = np.array(PAPER_TABLE4[key])
        for i, (x, sl, xlabel) in enumerate(((lam, slice(0, 4), "lambda_theta = lambda_omega (c_f = 0.05)"),
                                             (cf, slice(4, 8), "c_f (lambda = 5)"))):
            axis = ax[i, j]
            axis.plot(x[sl], ours[sl], "o-", label="flexarm")
            axis.plot(x[sl], paper[sl], "s--", label="paper")
            if log:
                axis.set_yscale("log")
            axis.set_title(label, fontsize=9)
            axis.set_xlabel(xlabel, fontsize=8)
            axis.grid(True, alpha=0.3)
            axis.legend(fontsize=7)
    return fig


def write_table4_text(out, rows, path):
    """Table 4 in full as Markdown: one row per metric, paper and flexarm beside each other."""
    lam = column(rows, path, "controller.mpoc.lambda_theta")
    cf = column(rows, path, "controller.mpoc.c_f")
    head = [f"lambda {x:g}" for x in lam[:4]] + [f"c_f {x:g}" for x in cf[4:]]
    lines = ["| measure | source | " + " | ".join(head) + " |", "|---|---|" + "---|" * 8]
    for key, (label, _) in TABLE4_LABELS.items():
        ours = column(rows, path, key)
        lines.append(f"| {label} | paper | " + " | ".join(f"{v:g}" for v in PAPER_TABLE4[key]) + " |")
        lines.append(f"| | flexarm | " + " | ".join(f"{v:.3g}" for v in ours) + " |")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"plot_sweep.py: wrote {out}")


def figure6(a):
    path, rows = read_summary(a.sweep)
    x = column(rows, path, a.x or "controller.mpoc.c_delta1")
    tc = column(rows, path, "t_c")
    mim = column(rows, path, "mim_tau_tc")
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(x, tc * 1e3, "o-")
    ax[0].set_ylabel("(a) convergence time t_c [ms]")
    ax[1].plot(x, mim, "o-")
    ax[1].set_ylabel("(b) max |tau| on (0, t_c) [N m]")
    for axis in ax:
        axis.set_xlabel("c_delta")
        axis.grid(True, alpha=0.3)
    return fig


def read_run(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def figure8(a):
    if not os.path.isdir(a.sweep):
        sys.exit("plot_sweep.py: figure8 needs the sweep directory (it reads the per-case CSVs)")
    path, rows = read_summary(a.sweep)
    key = a.x or "uncertainty.percent"
    column(rows, path, key)
    fig, ax = plt.subplots(2, 1, figsize=(9, 7))
    for r in rows:
        if r.get("status") != "ok":
            continue
        run = os.path.join(a.sweep, r["name"] + ".csv")
        if not os.path.exists(run):
            sys.exit(f"plot_sweep.py: {run}: missing (the case CSV of {r['name']})")
        d = read_run(run)
        label = f"{r[key]} %" if key == "uncertainty.percent" else f"{key} = {r[key]}"
        ax[0].semilogy(d["t"], np.abs(d["theta"] - d["theta_r"]) + 1e-16, label=label, lw=0.8)
        ax[1].plot(d["t"], d["w_tip"], label=label, lw=0.8)
    ax[0].set_ylabel("(a) |theta - theta_r| [rad]")
    ax[1].set_ylabel("(b) w(l) [m]")
    for axis in ax:
        axis.set_xlabel("t [s]")
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=8, loc="upper right")
    return fig


def metric_columns(rows):
    """The swept-key columns of a summary: between name and the first metric (atem_e1)."""
    cols = list(rows[0])
    if "name" not in cols or "atem_e1" not in cols:
        sys.exit("plot_sweep.py: not a sweep summary (needs the columns name and atem_e1)")
    return cols[cols.index("name") + 1:cols.index("atem_e1")]


def ok_rows(rows):
    return [r for r in rows if r.get("status") == "ok"]


def quantile7(x, p):
    """Hyndman-Fan type 7 (numpy's default linear), written out so that the figure does not
    depend on the numpy version's default."""
    x = np.sort(x)
    h = (len(x) - 1) * p
    lo = int(np.floor(h))
    return x[-1] if lo + 1 >= len(x) else x[lo] + (h - lo) * (x[lo + 1] - x[lo])


def hist(a):
    path, rows = read_summary(a.sweep)
    metrics = a.metric or ["atem_w_tip"]
    good = ok_rows(rows)
    if not good:
        sys.exit(f"plot_sweep.py: {path}: no ok case to plot")
    fig, ax = plt.subplots(1, len(metrics), figsize=(5 * len(metrics), 4), squeeze=False)
    for axis, m in zip(ax[0], metrics):
        x = column(good, path, m)
        x = x[np.isfinite(x)]
        if len(x) == 0:
            sys.exit(f"plot_sweep.py: {path}: {m}: no finite value")
        if a.log and np.all(x > 0) and x.max() > x.min():
            bins = np.logspace(np.log10(x.min()), np.log10(x.max()), 21)
            axis.set_xscale("log")
        else:
            bins = 20
        axis.hist(x, bins=bins, color="C0", alpha=0.8)
        for p, style in ((0.05, ":"), (0.5, "--"), (0.95, ":")):
            axis.axvline(quantile7(x, p), color="k", ls=style, lw=1, label=f"q{int(round(p * 100)):02d}")
        axis.axvline(x.mean(), color="C3", lw=1, label="mean")
        axis.set_xlabel(m)
        axis.set_ylabel("cases")
        axis.set_title(f"{m}: {len(x)} ok cases, {len(rows) - len(good)} failed", fontsize=9)
        axis.legend(fontsize=7)
        axis.grid(True, alpha=0.3)
    return fig


def scatter(a):
    path, rows = read_summary(a.sweep)
    m = (a.metric or ["atem_w_tip"])[0]
    keys = a.key or metric_columns(rows)
    if not keys:
        sys.exit(f"plot_sweep.py: {path}: no swept key to plot against (give --key)")
    good = ok_rows(rows)
    y = column(good, path, m)
    fig, ax = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.8), squeeze=False)
    for axis, k in zip(ax[0], keys):
        try:
            x = column(good, path, k)
        except ValueError:
            sys.exit(f"plot_sweep.py: {path}: column '{k}' is not numeric (a choice of strings?)")
        axis.plot(x, y, "o", ms=3, alpha=0.7)
        if a.log:
            axis.set_yscale("log")
        axis.set_xlabel(k)
        axis.set_ylabel(m)
        axis.grid(True, alpha=0.3)
    fig.suptitle(f"{m} against the drawn keys: {len(good)} ok cases, {len(rows) - len(good)} failed", fontsize=10)
    return fig


def compare(a):
    """Several sweeps over the same cases (e.g. one per controller): the case's tracking error
    against its whole-beam deflection, every finished case (ok and failed), the spec's target box
    from --bound (atem_theta and max_w_beam by default, docs/sweeps.md)."""
    mx, my = (a.metric or ["atem_theta", "max_w_beam"])[:2] if a.metric and len(a.metric) >= 2 else ("atem_theta", "max_w_beam")
    bx, by = (a.bound or [1e-4, 2e-4])[:2]
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for k, (sweep, label) in enumerate(zip([a.sweep] + (a.also or []), a.label or [])):
        path, rows = read_summary(sweep)
        done = [r for r in rows if r.get("status") in ("ok", "failed")]
        x, y = column(done, path, mx), column(done, path, my)
        keep = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
        inside = int(np.sum((x <= bx) & (y <= by) & keep))
        ax.plot(x[keep], y[keep], "o", ms=2.5, alpha=0.6, color=f"C{k}",
                label=f"{label}: {inside} of {len(rows)} inside, {len(rows) - len(done)} did not finish")
    ax.axvline(bx, color="k", lw=1, ls="--")
    ax.axhline(by, color="k", lw=1, ls="--")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"{mx} (mean |theta - theta_r| on the metrics window) [rad]")
    ax.set_ylabel(f"{my} (max over xi and t of |w|) [m]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"{len(rows)} arms, one point per arm and controller; dashed: the targets", fontsize=9)
    return fig


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kind", choices=["table4", "figure6", "figure8", "hist", "scatter", "compare"])
    ap.add_argument("sweep", help="sweep output directory (or summary CSV for table4 / figure6)")
    ap.add_argument("--also", action="append", help="compare: further sweep directories (same cases)")
    ap.add_argument("--label", action="append", help="compare: one legend label per sweep, in order")
    ap.add_argument("--bound", action="append", type=float, help="compare: the x and y targets (default 1e-4, 2e-4)")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--dpi", type=int, default=110, help="resolution of the PNG (default 110)")
    ap.add_argument("--text", help="table4: also write Table 4 (paper beside flexarm) as Markdown to this file")
    ap.add_argument("--x", help="swept key for the x axis / the legend (figure6, figure8)")
    ap.add_argument("--metric", action="append", help="hist, scatter: metric column (repeatable for hist; default atem_w_tip)")
    ap.add_argument("--key", action="append", help="scatter: drawn / swept key for the x axis (repeatable; default all)")
    ap.add_argument("--log", action="store_true", help="hist, scatter: logarithmic metric axis")
    a = ap.parse_args()
    if a.kind == "compare" and len(a.label or []) != 1 + len(a.also or []):
        sys.exit("plot_sweep.py: compare: give one --label per sweep (the first and each --also)")
    fig = {"table4": table4, "figure6": figure6, "figure8": figure8, "hist": hist, "scatter": scatter,
           "compare": compare}[a.kind](a)
    fig.tight_layout()
    fig.savefig(a.output, dpi=a.dpi)
    print(f"plot_sweep.py: wrote {a.output}")


if __name__ == "__main__":
    main()
