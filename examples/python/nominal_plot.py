#!/usr/bin/python3
"""Run the paper's nominal scenario from Python and plot it (docs/python.md).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/nominal_plot.py [-o out/py_nominal.png] [--t-end 5]

flexarm.run returns the run as numpy arrays named like flexarm-sim's CSV columns, so the figure
functions of tools/plot_run.py (which take such a dict) draw it directly: the overview and the
paper's Figures 3 and 5. The metrics are the ones `flexarm-sim run` prints.
"""
import argparse
import os
import sys
import types

import matplotlib

matplotlib.use("Agg")

import flexarm  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import plot_run  # noqa: E402  (tools/plot_run.py)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=os.path.join(ROOT, "configs", "paper", "nominal.yaml"))
    ap.add_argument("--t-end", type=float, help="override simulation.t_end [s]")
    ap.add_argument("-o", "--output", default="out/py_nominal.png", help="overview PNG (also _fig3.png, _fig5.png)")
    a = ap.parse_args()

    overrides = {} if a.t_end is None else {"simulation.t_end": a.t_end}
    cfg = flexarm.load_config(a.config, overrides=overrides)
    r = flexarm.run(cfg)
    m = r["metrics"]
    print(f"{cfg}: {len(r['t'])} samples in {r['wall_s']:.2f} s wall time")
    print(f"ATEM e1 {m['atem_e1']:.4g}, ATEM theta-theta_r {m['atem_theta']:.4g} rad, "
          f"MIM tau {m['mim_tau']:.5g} N m, MIM F_b {m['mim_F_b']:.5g} N")

    os.makedirs(os.path.dirname(os.path.abspath(a.output)), exist_ok=True)
    stem = os.path.splitext(a.output)[0]
    opts = types.SimpleNamespace(profile=None, length=cfg["plant.length"])
    plot_run.save(plot_run.figure_overview(r, opts), a.output, 110)
    plot_run.save(plot_run.figure3(r, opts), stem + "_fig3.png", 110)
    plot_run.save(plot_run.figure5(r, opts), stem + "_fig5.png", 110)
    for p in (a.output, stem + "_fig3.png", stem + "_fig5.png"):
        if not os.path.getsize(p) > 0:
            sys.exit(f"nominal_plot.py: {p} is empty")


if __name__ == "__main__":
    main()
