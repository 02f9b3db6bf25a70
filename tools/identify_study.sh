#!/bin/sh
# Random-start study of `flexarm-sim identify` (docs/identification.md, "Targets"): records a run
# of RECORD.yaml, optionally adds noise, fits with FIT.yaml from 20 random starts (the truth
# times U(1 - 0.3, 1 + 0.3) per parameter, identify.starts 21: start 1 is the truth itself) and
# counts the random starts whose every estimate is within TOL (relative) of the truth.
# Usage: [STARTS=21] [JOBS=2] tools/identify_study.sh RECORD.yaml FIT.yaml OUTDIR NOISE_LEVEL TOL [--set key=value ...]
#   the --set arguments go to both the record and the fit (e.g. another arm's plant.*).
set -eu
record=$1; fit=$2; out=$3; level=$4; tol=$5; shift 5
sim=${FLEXARM_SIM:-build/flexarm-sim}
mkdir -p "$out"
"$sim" run "$record" -o "$out/run.csv" "$@" > /dev/null
data="$out/run.csv"
if [ "$level" != 0 ]; then
  awk -F, -v level="$level" -v seed=1 -f "$(dirname "$0")/add_noise.awk" "$data" "$data" > "$out/noisy.csv"
  data="$out/noisy.csv"
fi
# the truth: plant.* of the record config (with the --set overrides), as the fit's start 1
truth=$("$sim" validate "$record" "$@" 2>/dev/null | awk '/^plant:/{p=1;next} /^[^ ]/{p=0} p&&/^  (EI|rho_A|tip_mass|hub_inertia|kelvin_voigt):/{sub(":","",$1); printf " --set plant.%s=%s", $1, $2}')
start=$(date +%s)
# shellcheck disable=SC2086
"$sim" identify "$fit" --data "$data" -o "$out/fitted.yaml" "$@" $truth --set identify.starts="${STARTS:-21}" --set identify.start_spread=0.3 \
  --jobs "${JOBS:-2}" > "$out/report.txt" 2>&1 || true
end=$(date +%s)
# start lines: "  start k: cost C, N iterations...: EI s -> e rho_A s -> e ..."; truth from $truth
echo "$truth" | tr ' ' '\n' | sed -n 's/^plant\.\(.*\)=\(.*\)$/\1 \2/p' > "$out/truth.txt"
awk -v tol="$tol" 'NR == FNR { t[$1] = $2; next }
  /^  start [0-9]+:/ && $2 != "1:" { n++; ok = 1
    for (i = 1; i <= NF; ++i) if ($i in t && $(i + 2) == "->") { e = $(i + 3); if ((e / t[$i] - 1) ^ 2 > tol ^ 2) ok = 0 }
    good += ok }
  END { printf "%d of %d random starts with every estimate within %g (relative) of the truth\n", good, n, tol }' "$out/truth.txt" "$out/report.txt" | tee "$out/count.txt"
grep -E "^(plant\.|starts:|WARNING|iterations:)" "$out/report.txt" | tee -a "$out/count.txt"
echo "wall time $((end - start)) s for ${STARTS:-21} fits (${JOBS:-2} jobs)" | tee -a "$out/count.txt"
