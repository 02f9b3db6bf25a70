#!/usr/bin/env python3
"""Search and check sampled-MPOC designs with `flexarm-sim analyze` (issue 28; docs/mpoc-implicit.md).

  check  CONFIG [--set k=v ...]   the design at rest, in the loaded regime with its margins (both
                                  reach floors raised so that both layer gains sit at
                                  layer_gain_max), and at the 16 corners of +-20 % over
                                  uncertainty.arm.{tip_mass,EI,rho_A,hub_inertia}
  search CONFIG [--set k=v ...] [--n 200] [--seed 1] [--es 60]
                                  a log-uniform random screen over the implicit law's and the PDE
                                  observer's keys, then a (1+1)-ES from the best; score: min(multiloop
                                  disk margin, 0.5 delay / 500 us) if the loop and its loaded regime are
                                  stable (with --loaded: scored in the loaded regime itself)

Stdlib only; at most --jobs (default 2) analyze processes at once, run under nice.
"""
import argparse, csv, itertools, json, math, os, random, re, subprocess, tempfile
from concurrent.futures import ThreadPoolExecutor

BIN = os.environ.get("FLEXARM_SIM", "./build/flexarm-sim")
ARM = ["tip_mass", "EI", "rho_A", "hub_inertia"]
M = "controller.mpoc."
# key: (low, high, probability of 0); reach_min1/2 are drawn as layer gains g = T reach_min / zeta
SPACE = {M + "layer_gain_max": (0.02, 0.6, 0), M + "lambda_theta": (1, 10, 0), M + "lambda_omega": (0.3, 30, 0),
         M + "equivalent_bandwidth": (2, 150, 0), M + "drift_bandwidth": (0.3, 30, 0.25),
         "observer.kp": (1, 2500, 0.2), "observer.kd": (1, 200, 0.2), "g1": (0.003, 0.6, 0), "g2": (0.005, 0.4, 0)}


def analyze(cfg, sets):
    fd, out = tempfile.mkstemp(suffix=".csv")
    os.close(fd)
    cmd = ["nice", BIN, "analyze", cfg, "-o", out] + [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    p = subprocess.run(cmd, capture_output=True, text=True)
    r = {}
    try:
        for row in csv.DictReader(open(out)):
            for k, v in row.items():
                try:
                    r[k] = float(v)
                except (TypeError, ValueError):
                    pass
    finally:
        os.unlink(out)
    m = re.search(r"largest \|z\| of a mode\s+\S+ at (\S+) Hz", p.stdout)
    r["worst_hz"] = float(m.group(1)) if m else float("nan")
    if p.returncode:
        r["error"] = (p.stdout + p.stderr).strip().splitlines()[-1]
    return r


def fmt(r):
    g = lambda k: r.get(k, float("nan"))
    if not g("spectral_radius") < 1:
        return "UNSTABLE rho %.5f at %.1f Hz%s" % (g("spectral_radius"), g("worst_hz"), "  " + r.get("error", ""))
    return "rho %.5f | loaded rho %.5f | multiloop %.3f at %.1f Hz | delay %.0f us | EI x%.2f..%.2f" % (
        g("spectral_radius"), g("loaded_spectral_radius"), g("multiloop_disk_margin"), g("multiloop_disk_freq_hz"),
        1e6 * g("delay_margin_s"), g("EI_low"), g("EI_high"))


def loaded(sets):  # floors far above 2 g_max zeta / T: both rows at layer_gain_max, as analyze's loaded line
    return {**sets, M + "reach_min1": 1e4, M + "reach_min2": 1e4}


def score(r):
    rho, lr = r.get("spectral_radius", 9), r.get("loaded_spectral_radius", r.get("spectral_radius", 9))
    if not rho < 1:
        return -min(rho - 1, 1) - 1
    s = min(r.get("multiloop_disk_margin", 0), 0.5 * r.get("delay_margin_s", 0) / 500e-6)
    return s - 1 - min(lr - 1, 1) if not lr < 1 else s


def draw(rng, T):
    d = {}
    for k, (lo, hi, p0) in SPACE.items():
        d[k] = 0 if rng.random() < p0 else round(math.exp(rng.uniform(math.log(lo), math.log(hi))), 4)
    d[M + "reach_min1"] = round(d.pop("g1") * 0.031 / T, 4)  # with zeta1 = zeta2 = 0.031 (design D)
    d[M + "reach_min2"] = round(d.pop("g2") * 0.031 / T, 4)
    return d


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=["check", "search"])
    ap.add_argument("config")
    ap.add_argument("--set", action="append", default=[], help="key=value, fixed for every design")
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--es", type=int, default=60)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--period", type=float, default=1e-3, help="sampling.period of CONFIG (for the floors)")
    ap.add_argument("--loaded", action="store_true", help="search: score the loaded regime (floors raised)")
    a = ap.parse_args()
    fixed = dict(s.split("=", 1) for s in a.set)
    pool = ThreadPoolExecutor(a.jobs)
    if a.mode == "check":
        corners = [dict(zip(ARM, f)) for f in itertools.product([0.8, 1.2], repeat=4)]
        jobs = [fixed, loaded(fixed)] + [{**fixed, **{"uncertainty.arm." + k: v for k, v in c.items()}} for c in corners]
        jobs += [loaded(j) for j in jobs[2:]]
        res = list(pool.map(lambda s: analyze(a.config, s), jobs))
        print("nominal        ", fmt(res[0]))
        print("loaded regime  ", fmt(res[1]))
        for name, rs in (("corners", res[2:18]), ("corners loaded", res[18:])):
            for c, r in zip(corners, rs):
                print("  %-14s %s  %s" % (name, " ".join("%s %.1f" % kv for kv in c.items()), fmt(r)))
            st = [r for r in rs if r.get("spectral_radius", 9) < 1]
            print("worst %-14s unstable %d/16; stable ones: max rho %s, min multiloop %s, min delay %s us" % (
                name, 16 - len(st), max((r["spectral_radius"] for r in st), default="-"),
                min((r.get("multiloop_disk_margin", 0) for r in st), default="-"),
                min((round(1e6 * r.get("delay_margin_s", 0)) for r in st), default="-")))
        return
    rng = random.Random(a.seed)
    ev = lambda d: analyze(a.config, loaded({**fixed, **d}) if a.loaded else {**fixed, **d})
    designs = [draw(rng, a.period) for _ in range(a.n)]
    res = list(pool.map(ev, designs))
    ranked = sorted(zip(designs, res), key=lambda x: -score(x[1]))
    for d, r in ranked[:10]:
        print("%.3f %s %s" % (score(r), fmt(r), json.dumps(d)))
    best, rb = ranked[0]
    sb = score(rb)
    for i in range(a.es):  # (1+1)-ES on the logs of 1-3 keys
        cand = dict(best)
        for k in rng.sample(sorted(best), rng.randint(1, 3)):
            cand[k] = rng.choice([0.5, 1, 5, 0]) if best[k] == 0 else round(best[k] * math.exp(rng.gauss(0, 0.4)), 5)
        r = ev(cand)
        if score(r) > sb:
            best, rb, sb = cand, r, score(r)
            print("es %d: %.3f %s %s" % (i, sb, fmt(rb), json.dumps(best)), flush=True)
    print("BEST %.4f %s" % (sb, " ".join("--set %s=%s" % kv for kv in best.items())))


if __name__ == "__main__":
    main()
