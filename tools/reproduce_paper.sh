#!/usr/bin/env bash
# Reproduce every table and figure of the paper's Section 5 (docs/paper-reproduction.md):
#   tools/reproduce_paper.sh [-j JOBS] [-b BUILD_DIR] [-r] [OUTDIR]   (make paper)
# -r: resume the sweeps of an interrupted run (flexarm-sim sweep --resume; it does not notice a
#     changed base config or `set` block, docs/sweeps.md, so without -r every case is rerun).
# Writes into OUTDIR (default out/paper):
#   nominal.csv, nominal_profile.csv, nominal_fig3.png, _fig4.png, _fig5.png    Figures 3-5
#   table4/ (sweep), table4.png, table4.txt (ours beside the paper's)             Table 4
#   figure6/ (sweep), figure6.png                                                 Figure 6
#   noise.csv, noise_profile.csv, figure7.png                                     Figure 7
#   figure8/ (sweep), figure8.png                                                 Figure 8
#   pds.csv, figure9.png                                                          Figure 9
#   timings.txt (wall time of each step)
# About 25 minutes with -j 2 on a 2-core machine.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=2
build=$here/build
resume=()
while getopts "j:b:r" opt; do
  case $opt in
    j) jobs=$OPTARG ;;
    b) build=$OPTARG ;;
    r) resume=(--resume) ;;
    *) echo "usage: $0 [-j JOBS] [-b BUILD_DIR] [-r] [OUTDIR]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
out=${1:-$here/out/paper}
sim=$build/flexarm-sim
py=${PYTHON:-/usr/bin/python3}
[ -x "$sim" ] || { echo "reproduce_paper: $sim not found (run make build first)" >&2; exit 1; }
mkdir -p "$out"
cfg=$here/configs/paper
: > "$out/timings.txt"

step() {  # step NAME COMMAND...: run, time, log
  local name=$1; shift
  echo "==> $name: $*"
  local t0 t1
  t0=$(date +%s%N)
  "$@"
  t1=$(date +%s%N)
  local ms=$(( (t1 - t0) / 1000000 ))
  printf '%-12s %6d.%01d s\n' "$name" $((ms / 1000)) $(( (ms % 1000) / 100 )) | tee -a "$out/timings.txt"
}

step nominal "$sim" run "$cfg/nominal.yaml" -o "$out/nominal.csv" --profile "$out/nominal_profile.csv" --summary "$out/nominal_summary.csv"
step fig3-5 "$py" "$here/tools/plot_run.py" "$out/nominal.csv" --figure all --profile "$out/nominal_profile.csv" -o "$out/nominal"
step table4 "$sim" sweep "$cfg/table4.yaml" -d "$out/table4" --jobs "$jobs" "${resume[@]}"
step table4-plot "$py" "$here/tools/plot_sweep.py" table4 "$out/table4" -o "$out/table4.png" --text "$out/table4.txt"
step figure6 "$sim" sweep "$cfg/figure6.yaml" -d "$out/figure6" --jobs "$jobs" "${resume[@]}"
step fig6-plot "$py" "$here/tools/plot_sweep.py" figure6 "$out/figure6" -o "$out/figure6.png"
step noise "$sim" run "$cfg/noise.yaml" -o "$out/noise.csv" --profile "$out/noise_profile.csv" --summary "$out/noise_summary.csv"
step fig7-plot "$py" "$here/tools/plot_run.py" "$out/noise.csv" --figure 7 --profile "$out/noise_profile.csv" -o "$out/figure7.png"
step figure8 "$sim" sweep "$cfg/figure8.yaml" -d "$out/figure8" --jobs "$jobs" "${resume[@]}"
step fig8-plot "$py" "$here/tools/plot_sweep.py" figure8 "$out/figure8" -o "$out/figure8.png"
step pds "$sim" run "$cfg/pds.yaml" -o "$out/pds.csv" --summary "$out/pds_summary.csv"
step fig9-plot "$py" "$here/tools/plot_run.py" "$out/nominal.csv" --figure 9 --compare "$out/pds.csv" -o "$out/figure9.png"
echo "==> reproduce_paper: all tables and figures in $out (timings.txt)"
