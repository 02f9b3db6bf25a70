#!/usr/bin/env python3
"""MPOC sampling study: ATEM / MIM of the MPOC boundary controller against the sample period T
and the boundary layers zeta1, zeta2 (docs/mpoc-sampling.md).

Usage (run with the system python, numpy only):
    /usr/bin/python3 tools/mpoc_sampling_study.py quick            # small subset, observer none
    /usr/bin/python3 tools/mpoc_sampling_study.py full             # the whole study of the doc
    /usr/bin/python3 tools/mpoc_sampling_study.py full --phases ref,screen --jobs 2
    /usr/bin/python3 tools/mpoc_sampling_study.py full --tables-only   # reprint from saved metrics

Options: --sim PATH (default /tmp/study/flexarm-sim), --workdir DIR (default /tmp/study/runs),
--jobs N (parallel simulations, default 1), --reuse (skip runs whose metrics file exists),
--keep-csv (do not delete the full-rate CSV after computing the metrics).

Every run is `flexarm-sim run <workdir>/base.yaml -o <csv> --set key=value ...` wrapped in
`timeout 400` per simulated second; the exact command of each run is stored in <workdir>/<name>.json and printed
with --print-commands. A run that times out or exits non-zero is reported as diverged
(with the last simulated time written, if any, and the error message).
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import shlex
import subprocess
import sys
import time

import numpy as np

TIMEOUT = 400
BASE_YAML = "controller:\n  type: mpoc\nsimulation:\n  t_end: 1.0\n"
DET_M = 0.01  # det(M) of the reduced model at small deflection (~I_h), docs/model-interpretation.md R7
C_DELTA1 = 0.95  # default controller.mpoc.c_delta1

COLS = ["t", "theta", "theta_r", "w_tip", "w_tip_hat", "tau", "F_b", "e1", "e2", "delta1",
        "controller_fault", "saturated"]

T_GRID = [1e-3, 3e-4, 1e-4, 3e-5, 1e-5]
ZETA_GRID = [0.05, 0.5, 2.0]


def fmt_T(T):
    return "%g" % T


def run_name(p):
    keys = sorted(p.items())
    s = "_".join("%s=%s" % (k.split(".")[-1], v) for k, v in keys)
    return s.replace("/", "-")


def make_params(mode="sampled", T=1e-3, observer="pde", z1=0.05, z2=0.05, reg="saturation",
                t_end=1.0, extra=None):
    p = {"loop.mode": mode, "observer.type": observer, "controller.mpoc.zeta1": z1,
         "controller.mpoc.zeta2": z2, "controller.mpoc.regularization": reg,
         "simulation.t_end": t_end, "sampling.period": T}
    if extra:
        p.update(extra)
    return p


def interval_for(t_end):
    return (3.0, 5.0) if t_end >= 5.0 else (0.5, 1.0)


def compute_metrics(csv, t_end):
    with open(csv) as f:
        header = f.readline().strip().split(",")
    idx = [header.index(c) for c in COLS]
    nc = len(header) - 1
    with open(csv) as f:  # a stopped or failed run may end in a partial line: keep complete lines only
        lines = [ln for ln in f.readlines()[1:] if ln.count(",") == nc and ln.endswith("\n")]
    d = np.loadtxt(lines, delimiter=",", usecols=idx, ndmin=2)
    c = {name: d[:, i] for i, name in enumerate(COLS)}
    a, b = interval_for(t_end)
    m = (c["t"] >= a - 1e-12) & (c["t"] <= b + 1e-12)
    out = {"rows": int(d.shape[0]), "t_last": float(c["t"][-1]), "interval": [a, b]}
    out["finite"] = bool(np.all(np.isfinite(d[:, [COLS.index(k) for k in
                                                   ("theta", "w_tip", "tau", "F_b", "e1")]])))
    out["faults"] = int(np.sum(c["controller_fault"] != 0))
    out["saturated"] = int(np.sum(c["saturated"] != 0))
    out["max_abs_track_all"] = float(np.nanmax(np.abs(c["theta"] - c["theta_r"])))
    out["max_abs_wtip_all"] = float(np.nanmax(np.abs(c["w_tip"])))
    # first time the true tip deflection leaves |w(l)| < 0.05 m (the bounded runs stay below 2 mm)
    big = np.nonzero(~(np.abs(c["w_tip"]) < 0.05))[0]
    out["t_blowup"] = float(c["t"][big[0]]) if big.size else None
    # decimated record (about 1 ms) for later inspection
    k = max(1, int(round(1e-3 / max(np.median(np.diff(c["t"])), 1e-12)))) if c["t"].size > 1 else 1
    np.savez_compressed(csv[:-4] + ".npz", **{n: v[::k] for n, v in c.items()})
    if not np.any(m):
        return out
    mean = lambda x: float(np.mean(np.abs(x[m])))
    mx = lambda x: float(np.max(np.abs(x[m])))
    out["atem_e1"] = mean(c["e1"])
    what = c["w_tip_hat"][m]
    out["atem_what"] = float(np.mean(np.abs(what))) if np.all(np.isfinite(what)) else float("nan")
    out["atem_wtip"] = mean(c["w_tip"])
    out["mim_tau"] = mx(c["tau"])
    out["mim_F"] = mx(c["F_b"])
    out["mean_abs_tau"] = mean(c["tau"])
    out["track"] = mean(c["theta"] - c["theta_r"])
    out["atem_e2"] = mean(c["e2"])
    # switching-term amplitude of row 1 in torque units: c_delta1^2 |v1| det(M),
    # with |v1| = delta1^2 / (c_delta1^2 |e1|)  ->  delta1^2 det(M) / |e1|
    e1 = np.abs(c["e1"][m])
    d1 = c["delta1"][m]
    ok = e1 > 1e-12
    sw = np.where(ok, d1 ** 2 * DET_M / np.where(ok, e1, 1.0), np.nan)
    out["sw_mean"] = float(np.nanmean(sw)) if np.any(ok) else float("nan")
    out["sw_max"] = float(np.nanmax(sw)) if np.any(ok) else float("nan")
    # fraction of samples with sign changes of e1 (chattering indicator)
    s = np.sign(c["e1"][m])
    out["e1_sign_flip_frac"] = float(np.mean(s[1:] != s[:-1])) if s.size > 1 else float("nan")
    return out


def run_one(p, sim, workdir, reuse, keep_csv):
    name = run_name(p)
    meta = os.path.join(workdir, name + ".json")
    if reuse and os.path.exists(meta):
        with open(meta) as f:
            return json.load(f)
    csv = os.path.join(workdir, name + ".csv")
    T = p["sampling.period"]
    pp = dict(p)
    pp.setdefault("simulation.output_every", 1)  # full rate: MIM over every sample
    # 400 s per simulated second, scaled up below T = 1e-5 (cost ~ 1/T)
    tmo = int(TIMEOUT * max(1.0, p["simulation.t_end"]) * max(1.0, 1e-5 / T))
    cmd = ["timeout", str(tmo), sim, "run", os.path.join(workdir, "base.yaml"), "-o", csv]
    for k, v in pp.items():
        cmd += ["--set", "%s=%s" % (k, v)]
    t0 = time.time()
    # early stop: a run whose true tip deflection passes W_STOP is unbounded beyond doubt (bounded runs
    # stay below 0.1 m); divergent runs are the slowest, so stop them (status 'UNBOUNDED, stopped')
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    stopped = None
    tmp = csv + ".tmp"
    iw = None
    while proc.poll() is None:
        time.sleep(2.0)
        if W_STOP and os.path.exists(tmp):
            try:
                with open(tmp, "rb") as f:
                    if iw is None:
                        hdr = f.readline().decode().strip().split(",")
                        iw = hdr.index("w_tip") if "w_tip" in hdr else None
                    f.seek(max(0, os.path.getsize(tmp) - 4096))
                    lines = f.read().decode(errors="ignore").strip().split("\n")
                last = lines[-2].split(",") if len(lines) > 1 else []  # last complete line
                if iw is not None and len(last) > iw and abs(float(last[iw])) > W_STOP:
                    stopped = float(last[0])
                    proc.terminate()
            except (ValueError, OSError, IndexError):
                pass
    out, err = proc.communicate()
    wall = time.time() - t0
    r = subprocess.CompletedProcess(cmd, proc.returncode, out, err)
    res = {"name": name, "params": p, "cmd": " ".join(shlex.quote(x) for x in cmd),
           "rc": r.returncode, "wall": wall, "stderr": (r.stdout + r.stderr).strip()[-600:]}
    if r.returncode == 124:
        res["status"] = "diverged (timeout %d s)" % tmo
    elif r.returncode != 0:
        res["status"] = "diverged (exit %d)" % r.returncode
    else:
        res["status"] = "ok"
    if stopped is not None:
        res["stopped_at"] = stopped
        res["rc"] = 0  # stopped by the study, not by the simulator
    if not os.path.exists(csv) and os.path.exists(csv + ".tmp"):
        os.replace(csv + ".tmp", csv)  # a failed run leaves its partial output as <csv>.tmp
    if os.path.exists(csv) and os.path.getsize(csv) > 0:
        try:
            res["metrics"] = compute_metrics(csv, p["simulation.t_end"])
        except Exception as ex:  # partial/empty csv
            res["metrics_error"] = repr(ex)
        if not keep_csv:
            os.remove(csv)
    with open(meta, "w") as f:
        json.dump(res, f, indent=1)
    print("[%6.1fs] %-10s %s" % (wall, classify(res)[:10], name), flush=True)
    return res


def run_all(plist, args):
    res = {}
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        futs = {ex.submit(run_one, p, args.sim, args.workdir, args.reuse or args.tables_only,
                          args.keep_csv): run_name(p) for p in plist}
        for f in cf.as_completed(futs):
            res[futs[f]] = f.result()
    return res


def load_or_run(plist, args):
    if args.tables_only:
        out = {}
        for p in plist:
            fn = os.path.join(args.workdir, run_name(p) + ".json")
            if os.path.exists(fn):
                with open(fn) as f:
                    out[run_name(p)] = json.load(f)
        return out
    return run_all(plist, args)


# [m]: a run counts as bounded if the true tip deflection stays below W_BOUND: 0.05 m with exact-state
# feedback (the bounded runs stay below 2 mm), 0.3 m with the PDE observer (w_hat(l) starts at 0.10 m
# and the loop drives the true tip towards the estimate first)
W_BOUND = {"none": 0.05, "pde": 0.3}


def blowup_time(r, wb):
    """First time |w(l)| >= wb, from the 1-ms decimated record (the json keeps only the 0.05 m one)."""
    fn = os.path.join(ARGS_WORKDIR[0], r["name"] + ".npz")
    if os.path.exists(fn):
        d = np.load(fn)
        big = np.nonzero(~(np.abs(d["w_tip"]) < wb))[0]
        return float(d["t"][big[0]]) if big.size else None
    return r.get("metrics", {}).get("t_blowup") if wb == 0.05 else None


ARGS_WORKDIR = ["/tmp/study/runs"]
W_STOP = 1.0  # [m], early stop of clearly divergent runs (0: off)


def classify(r):
    """Status from the exit code and the recorded trajectory (recomputed at print time)."""
    if r.get("stopped_at") is not None:
        return "UNBOUNDED (|w(l)| > %g m at t=%.3g s, run stopped)" % (W_STOP, r["stopped_at"])
    if r["rc"] == 124:
        return "diverged (timeout)"
    if r["rc"] != 0:
        return "diverged (exit %d)" % r["rc"]
    m = r.get("metrics", {})
    if not m:
        return "no output"
    if not m.get("finite", True):
        return "non-finite"
    wb = W_BOUND.get(r["params"]["observer.type"], 0.05)
    if m.get("max_abs_wtip_all", 0) >= wb or m.get("max_abs_track_all", 0) > 3.0:
        tb = blowup_time(r, wb)
        return "UNBOUNDED (max|w(l)| %.2g m%s)" % (m["max_abs_wtip_all"],
                                                   ", >%.2g m from t=%.3g s" % (wb, tb) if tb is not None else "")
    return "ok"


def g(v, f="%.4g"):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f % v


def row(r, label):
    if r is None:
        return "| %s | not run |" % label + " |" * 8
    m = r.get("metrics", {})
    st = classify(r)
    if st.startswith("diverged"):
        tl = m.get("t_last")
        st = st + (" at t=%.3g s" % tl if tl is not None else "")
        if "atem_e1" not in m:
            return "| %s | %s | | | | | | | | %.0f |" % (label, st, r["wall"])
    return "| %s | %s | %s | %s | %s | %s | %s | %s | %s | %.0f |" % (
        label, st, g(m.get("atem_e1")), g(m.get("atem_what")), g(m.get("atem_wtip")),
        g(m.get("mim_tau")), g(m.get("mim_F")), g(m.get("track")),
        g(m.get("sw_mean")) + " / " + g(m.get("mean_abs_tau")), r["wall"])


HDR = ("| %s | status | ATEM e1 | ATEM w_hat(l) | ATEM w(l) | MIM tau | MIM F_b | mean|th-th_r| "
       "| sw / mean|tau| | wall s |\n|---|---|---|---|---|---|---|---|---|---|")


def table(title, items, res, label_hdr="setting"):
    print("\n### " + title + "\n")
    print(HDR % label_hdr)
    for label, p in items:
        print(row(res.get(run_name(p)), label))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("level", choices=["quick", "full"])
    ap.add_argument("--phases", default="ref,ref_zeta,screen,finer,extra,extra_pde,long",
                    help="comma list, run in this order: ref, ref_zeta, screen (= screen_none,screen_pde), finer, extra, extra_pde, long")
    ap.add_argument("--sim", default="/tmp/study/flexarm-sim")
    ap.add_argument("--workdir", default="/tmp/study/runs")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--keep-csv", action="store_true")
    ap.add_argument("--tables-only", action="store_true")
    ap.add_argument("--print-commands", action="store_true")
    ap.add_argument("--order", default="", help="';'-separated substrings of run names to run first")
    args = ap.parse_args()
    ARGS_WORKDIR[0] = args.workdir
    os.makedirs(args.workdir, exist_ok=True)
    with open(os.path.join(args.workdir, "base.yaml"), "w") as f:
        f.write(BASE_YAML)
    phases = args.phases.split(",")
    allres = {}

    if args.level == "quick":
        items = [("T=%s zeta=%g" % (fmt_T(T), z), make_params(T=T, observer="none", z1=z, z2=z))
                 for T in (1e-5, 1e-4, 1e-3) for z in (0.05, 2.0)]
        res = load_or_run([p for _, p in items], args)
        table("quick: sampled, observer none, 1 s, metrics on [0.5, 1]", items, res)
        return

    def ph_ref():
        items = [("continuous, observer %s" % o, make_params(mode="continuous", observer=o, t_end=5.0))
                 for o in ("pde", "none")]
        return [("1. continuous reference (5 s, [3, 5]; outputs at 1 ms)", items)]

    def ph_ref_zeta():
        items = [("continuous, observer pde, zeta1=%g zeta2=%g" % (z1, z2),
                  make_params(mode="continuous", observer="pde", z1=z1, z2=z2, t_end=5.0))
                 for z1, z2 in ((0.05, 0.05), (0.5, 0.5), (2.0, 2.0))]
        return [("1b. continuous, observer pde: zeta (5 s, [3, 5])", items)]

    def ph_screen(obs):
        # smallest T first (cost probe), then upwards; tables list T downwards
        items = [("T=%s zeta=%g" % (fmt_T(T), z), make_params(T=T, observer=obs, z1=z, z2=z))
                 for T in sorted(T_GRID) for z in ZETA_GRID]
        if obs in SCREEN_SKIP:
            items = [it for it in items if it[1]["sampling.period"] not in SCREEN_SKIP[obs]]
        return [("2. screening, sampled, observer %s, 1 s, [0.5, 1], saturation" % obs, items)]

    def ph_finer():
        items = [("T=%s %s zeta=%g" % (fmt_T(T), o, z), make_params(T=T, observer=o, z1=z, z2=z))
                 for T, o, z in FINER]
        return [("2b. extra periods near the limit, sampled, 1 s, [0.5, 1], saturation", items)]

    def ph_extra():
        items = [("T=%s %s %s z1=%g z2=%g" % (fmt_T(T), o, reg, z1, z2),
                  make_params(T=T, observer=o, z1=z1, z2=z2, reg=reg)) for T, o, reg, z1, z2 in EXTRA]
        return [("3. regularisation / separate layers, sampled, 1 s, [0.5, 1]", items)]

    def ph_extra_pde():
        items = [("T=%s pde %s z1=%g z2=%g" % (fmt_T(T), reg, z1, z2),
                  make_params(T=T, observer="pde", z1=z1, z2=z2, reg=reg)) for T, reg, z1, z2 in EXTRA_PDE]
        return [("3b. tanh with the PDE observer, sampled, 1 s, [0.5, 1]", items)]

    def ph_long():
        items = [(lab, make_params(T=T, observer=o, z1=z1, z2=z2, reg=reg, t_end=5.0))
                 for lab, T, o, z1, z2, reg in LONG]
        return [("4. 5-s runs, sampled, metrics on [3, 5]", items)]

    funcs = {"ref": ph_ref, "ref_zeta": ph_ref_zeta, "screen_none": lambda: ph_screen("none"), "screen_pde": lambda: ph_screen("pde"),
             "finer": ph_finer, "extra": ph_extra, "extra_pde": ph_extra_pde, "long": ph_long}
    tables = []
    for ph in phases:
        for name in (("screen_none", "screen_pde") if ph == "screen" else (ph,)):
            tables += funcs[name]()
    # one queue for all requested runs (submission order = priority), then the tables
    plist = [p for _, items in tables for _, p in items]
    if args.order:
        pri = [run_name(p) for p in plist]
        plist.sort(key=lambda p: 0 if any(o in run_name(p) for o in args.order.split(";")) else 1)
    allres.update(load_or_run(plist, args))
    for title, items in tables:
        if title.startswith("2."):  # screening tables: T downwards (the runs went smallest T first)
            items = sorted(items, key=lambda it: (-it[1]["sampling.period"], it[1]["controller.mpoc.zeta1"]))
        table(title, items, allres)

    if args.print_commands:
        print("\n### commands\n")
        for r in allres.values():
            print(r["cmd"])
    total = sum(r["wall"] for r in allres.values())
    print("\ntotal simulation wall time (sum over runs shown): %.0f s" % total)
    for r in allres.values():
        if r["rc"] != 0 or r.get("metrics", {}).get("faults", 0):
            print("\n%s: %s, controller faults %s\n  %s" % (r["name"], classify(r), r.get("metrics", {}).get("faults"),
                                                           r["stderr"].replace("\n", "\n  ")))


# settings chosen from the screening (see docs/mpoc-sampling.md)
# PDE observer: 3e-5 and 3e-4 skipped (exact-state feedback is unbounded for every zeta at T >= 2e-5 and
# the PDE-observer loop is unbounded already at 1e-5 and 5e-6); 1e-4 and 1e-3 kept as spot checks
SCREEN_SKIP = {"pde": (3e-5, 3e-4)}
FINER = [(5e-6, "pde", 0.05), (5e-6, "none", 0.05), (2e-5, "none", 0.05),
         (5e-6, "none", 0.5), (5e-6, "none", 2.0), (2.5e-6, "none", 0.05), (2.5e-6, "pde", 0.05)]
EXTRA = ([(1e-5, "none", "saturation", z1, z2) for z1, z2 in ((0.05, 0.5), (0.5, 0.05), (0.05, 2.0), (2.0, 0.05))]
         + [(1e-5, "none", "tanh", z, z) for z in (0.05, 0.5)]
         + [(3e-5, "none", "saturation", z1, z2) for z1, z2 in ((0.05, 2.0), (2.0, 0.05))]
         + [(3e-5, "none", "tanh", 0.5, 0.5)]
         + [(5e-6, "pde", "saturation", z1, z2) for z1, z2 in ((0.5, 0.05), (2.0, 0.05), (0.05, 2.0))])
# every sampled PDE-observer setting diverged within 0.2 s in the 1-s runs, so the 5-s runs use
# exact-state feedback (observer none) at the bounded periods 
# (a 5-s run at T = 2.5e-6 was started and stopped: ~13 s wall per 0.1 s simulated on the shared machine)
# tanh was the best layer with exact state at T = 1e-5, so it was also tried with the PDE observer
EXTRA_PDE = [(1e-5, "tanh", 0.05, 0.05), (5e-6, "tanh", 0.05, 0.05)]
LONG = [("T=5e-06 none zeta1=zeta2=0.05", 5e-6, "none", 0.05, 0.05, "saturation"),
        ("T=1e-05 none zeta1=zeta2=0.05", 1e-5, "none", 0.05, 0.05, "saturation")]

if __name__ == "__main__":
    main()
