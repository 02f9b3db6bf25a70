#!/usr/bin/env bash
# ctest plot_scripts_smoke: the plot scripts run headless on small runs and sweeps and write
# non-empty PNG files (every figure layout of tools/plot_run.py and tools/plot_sweep.py), and
# flexarm-sim stats agrees with numpy on a small Monte-Carlo sweep.
#   plot_smoke.sh FLEXARM_SIM SOURCE_DIR [PYTHON]
set -euo pipefail
sim=$1
src=$2
py=${3:-/usr/bin/python3}
dir=$(mktemp -d /tmp/flexarm_plot_smoke.XXXXXX)
trap 'rm -rf "$dir"' EXIT
cd "$dir"

# a small, fast version of the nominal scenario (continuous MPOC + PDE observer)
sed -e 's/nodes: 20/nodes: 8/' -e 's/t_end: 5.0/t_end: 0.04/' "$src/configs/paper/nominal.yaml" > nominal.yaml
sed -e 's/nodes: 20/nodes: 8/' -e 's/t_end: 5.0/t_end: 0.04/' "$src/configs/paper/pds.yaml" > pds.yaml
"$sim" run nominal.yaml -o mpoc.csv --profile mpoc_profile.csv --set simulation.profile_every=2 > /dev/null
"$sim" run pds.yaml -o pds.csv > /dev/null

check_png() {
  local f=$1
  [ -s "$f" ] || { echo "plot_smoke: $f missing or empty" >&2; exit 1; }
  # PNG signature: \x89 P N G
  [ "$(head -c 4 "$f" | od -An -tx1 | tr -d ' \n')" = "89504e47" ] || { echo "plot_smoke: $f is not a PNG" >&2; exit 1; }
}

for fig in overview 3 4 5 7; do
  "$py" "$src/tools/plot_run.py" mpoc.csv --figure "$fig" --profile mpoc_profile.csv -o "fig_$fig.png"
  check_png "fig_$fig.png"
done
"$py" "$src/tools/plot_run.py" mpoc.csv --figure 9 --compare pds.csv -o fig_9.png
check_png fig_9.png
"$py" "$src/tools/plot_run.py" mpoc.csv --figure all --profile mpoc_profile.csv -o all/nominal
for f in 3 4 5; do check_png "all/nominal_fig$f.png"; done

# the sweep figures, on tiny versions of the paper's sweep specs
for spec in table4 figure6 figure8; do
  {
    echo "base: $dir/nominal.yaml"
    echo "set:"
    echo "  simulation.t_end: 0.01"
    sed -n '/^grid:/,$p' "$src/configs/paper/$spec.yaml"
  } > "$spec.yaml"
done
# Figure 8's base is uncertainty.yaml (adaptation on): keep that part of the scenario
sed -i 's/^set:/set:\n  controller.mpoc.adaptation.enabled: true/' figure8.yaml
for spec in table4 figure6 figure8; do
  "$sim" sweep "$spec.yaml" -d "sweep_$spec" --jobs 2 > /dev/null 2>&1 || { echo "plot_smoke: sweep $spec failed" >&2; cat "sweep_$spec/cases.log" >&2 || true; exit 1; }
  "$py" "$src/tools/plot_sweep.py" "$spec" "sweep_$spec" -o "$spec.png" $([ "$spec" = table4 ] && echo --text table4.md)
  check_png "$spec.png"
  if [ "$spec" = table4 ]; then grep -q "| MIM tau \[N m\] | paper | 547.33" table4.md || { echo "plot_smoke: table4.md lacks the paper row" >&2; exit 1; }; fi
done

# a Monte-Carlo sweep (grid.sample): histogram and scatter figures, and `flexarm-sim stats`
# against numpy's percentiles (type 7 is numpy's default "linear") and mean / std(ddof=1)
{
  echo "base: $dir/nominal.yaml"
  echo "set:"
  echo "  simulation.t_end: 0.01"
  echo "  metrics.t_from: 0.0"
  echo "  metrics.t_to: 0.01"
  echo "grid:"
  echo "  sample:"
  echo "    count: 6"
  echo "    seed: 3"
  echo "    plant.EI: {dist: uniform, min: 3600, max: 5400}"
  echo "    plant.tip_mass: {dist: normal, mean: 2.0, sd: 0.2}"
} > mc.yaml
"$sim" sweep mc.yaml -d sweep_mc --jobs 2 > /dev/null 2>&1 || { echo "plot_smoke: sweep mc failed" >&2; exit 1; }
"$sim" stats sweep_mc -o mc_stats.csv > /dev/null
"$py" "$src/tools/plot_sweep.py" hist sweep_mc -o mc_hist.png --metric atem_e1 --metric mim_tau --log
check_png mc_hist.png
"$py" "$src/tools/plot_sweep.py" scatter sweep_mc -o mc_scatter.png --metric mim_tau
check_png mc_scatter.png
"$py" - sweep_mc/summary.csv mc_stats.csv <<'PY'
import csv, sys
import numpy as np
rows = list(csv.DictReader(open(sys.argv[1])))
stats = {r["metric"]: r for r in csv.DictReader(open(sys.argv[2]))}
for m in ("atem_e1", "atem_theta", "mim_tau", "mim_F_b"):
    x = np.array([float(r[m]) for r in rows if r["status"] == "ok"])
    want = {"mean": x.mean(), "sd": x.std(ddof=1), "q05": np.percentile(x, 5), "q50": np.percentile(x, 50),
            "q95": np.percentile(x, 95), "min": x.min(), "max": x.max()}
    for k, v in want.items():
        got = float(stats[m][k])
        if not abs(got - v) <= 1e-12 * max(1.0, abs(v)):
            sys.exit(f"plot_smoke: stats {m} {k}: flexarm-sim {got!r}, numpy {v!r}")
    if int(stats[m]["n"]) != len(x) or int(stats[m]["failed"]) != 0:
        sys.exit(f"plot_smoke: stats {m}: n {stats[m]['n']} failed {stats[m]['failed']}, expected {len(x)} and 0")
PY

# a bad input is an error naming the problem, not a traceback
if "$py" "$src/tools/plot_sweep.py" table4 sweep_figure8 -o bad.png 2> err.txt; then
  echo "plot_smoke: table4 on a 5-case sweep should fail" >&2; exit 1
fi
grep -q "needs the 8 cases" err.txt || { echo "plot_smoke: unexpected message: $(cat err.txt)" >&2; exit 1; }
[ ! -e bad.png ] || { echo "plot_smoke: bad.png written on error" >&2; exit 1; }
echo "plot_smoke: all figures written"
