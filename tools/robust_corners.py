#!/usr/bin/python3
"""Linear robustness of a sampled loop over a box of arms (issue 28; docs/lqg.md).

Runs `flexarm-sim analyze CONFIG -o` on the nominal arm and on the 16 corners of the
+-P % box over uncertainty.arm.{tip_mass, EI, rho_A, hub_inertia} (a factor on the simulated
arm only: the controller stays designed on the nominal arm; docs/config.md), prints one line
per arm and the worst values.

    tools/robust_corners.py configs/realistic/lqg_smooth_1khz.yaml --bin /work/snap/flexarm-sim \
        --jobs 2 --set controller.lqg.r_F=1e-5

Columns: rho = closed-loop spectral radius (> 1: unstable, margins undefined), the multiloop
disk margin and its frequency, the extra input delay tolerated, and the arm mode nearest the
closed loop's largest-|z| mode. Stdlib only. Exit 0 when every analysis ran, 1 otherwise.
"""
import argparse
import csv
import itertools
import math
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

PARAMS = ("tip_mass", "EI", "rho_A", "hub_inertia")
SHORT = ("M", "EI", "rhoA", "Ih")


def arms(percent):
    """(label, factors) for the nominal arm and the 2^4 corners of the box."""
    out = [("nominal", (1.0,) * 4)]
    p = percent / 100.0
    for signs in itertools.product((-1, 1), repeat=4):
        label = " ".join(f"{s}{'+' if g > 0 else '-'}" for s, g in zip(SHORT, signs))
        out.append((label, tuple(1.0 + g * p for g in signs)))
    return out


def analyze(binary, config, sets, factors, tmpdir, index):
    """One `analyze -o` run; returns its CSV row as a dict of strings (or None and the error)."""
    path = os.path.join(tmpdir, f"arm{index}.csv")
    cmd = [binary, "analyze", config, "-o", path]
    for kv in sets:
        cmd += ["--set", kv]
    for name, f in zip(PARAMS, factors):
        if f != 1.0:
            cmd += ["--set", f"uncertainty.arm.{name}={f:g}"]
    proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0 or not os.path.exists(path):
        return None, proc.stderr.strip().splitlines()[-1:] or [f"exit {proc.returncode}"]
    with open(path, newline="") as fh:
        return next(csv.DictReader(fh)), None


def num(row, key):
    try:
        return float(row.get(key, "nan"))
    except (TypeError, ValueError):
        return math.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config")
    ap.add_argument("--bin", default="./build/flexarm-sim", help="flexarm-sim binary (default ./build/flexarm-sim)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="passed on to analyze (repeatable)")
    ap.add_argument("--percent", type=float, default=20.0, help="half-width of the box in %% (default 20)")
    ap.add_argument("--jobs", type=int, default=1, help="analyses run in parallel (default 1)")
    ap.add_argument("--csv", help="also write every arm's factors and analyze row to this CSV")
    a = ap.parse_args()

    todo = arms(a.percent)
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(max(1, a.jobs)) as pool:
        futures = [pool.submit(analyze, a.bin, a.config, a.set, f, tmp, i) for i, (_, f) in enumerate(todo)]
        results = [fu.result() for fu in futures]

    print(f"{'arm':<22} {'rho':>12} {'multiloop':>9} {'at Hz':>8} {'delay us':>9}  worst mode near")
    failed, rows = False, []
    for (label, factors), (row, err) in zip(todo, results):
        if row is None:
            failed = True
            print(f"{label:<22} analyze failed: {' '.join(err)}")
            continue
        rho, dm, fr, dl = (num(row, k) for k in ("spectral_radius", "multiloop_disk_margin",
                                                  "multiloop_disk_freq_hz", "delay_margin_s"))
        near = f"arm mode {row.get('worst_mode_arm_mode', '?')} ({num(row, 'worst_mode_arm_hz'):.1f} Hz)"
        print(f"{label:<22} {rho:12.9f} {dm:9.4f} {fr:8.2f} {dl * 1e6:9.1f}  {near}")
        rows.append((label, factors, row, rho, dm, fr, dl))

    if rows:
        corners = rows[1:] if rows[0][0] == "nominal" else rows
        stable = [r for r in rows if r[3] < 1]
        unstable = [r[0] for r in rows if not r[3] < 1]
        worst_rho = max(rows, key=lambda r: r[3])
        print(f"worst spectral radius  {worst_rho[3]:.9f}  ({worst_rho[0]})")
        if stable:  # an unstable arm has no margins: the worst margins are over the stable arms
            worst_dm = min(stable, key=lambda r: r[4])
            worst_dl = min(stable, key=lambda r: r[6])
            print(f"worst multiloop margin {worst_dm[4]:.4f} at {worst_dm[5]:.2f} Hz  ({worst_dm[0]}; stable arms)")
            print(f"worst extra delay      {worst_dl[6] * 1e6:.1f} us  ({worst_dl[0]}; stable arms)")
        print(f"unstable arms          {len(unstable)} of {len(rows)}" + (f": {'; '.join(unstable)}" if unstable else ""))
        print(f"corners stable         {sum(r[3] < 1 for r in corners)} of {len(corners)}")
    if a.csv and rows:
        keys = list(rows[0][2].keys())
        with open(a.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["arm", *(f"factor_{p}" for p in PARAMS), *keys])
            for label, factors, row, *_ in rows:
                w.writerow([label, *factors, *(row.get(k, "") for k in keys)])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
