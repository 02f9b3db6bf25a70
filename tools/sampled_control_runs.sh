#!/bin/bash
# The runs of docs/sampled-control.md, one at a time.
#   tools/sampled_control_runs.sh OUTDIR [SIM]      (SIM defaults to build/flexarm-sim)
# Then: /usr/bin/python3 tools/sampled_control_metrics.py OUTDIR/*.csv
# Each run's wall time is in OUTDIR/NAME.log ("simulated ... in ... s wall time"); a run that
# fails (IDA error) or exceeds its timeout (a diverging run slows the integrator down) leaves no
# CSV, its exit status is in OUTDIR/status.txt (124 = timeout).
set -u
out=${1:?OUTDIR}; sim=${2:-build/flexarm-sim}
mkdir -p "$out"
run() {  # NAME TIMEOUT CONFIG ARGS...
  local name=$1 to=$2 cfg=$3; shift 3
  [ -f "$out/$name.csv" ] && return
  timeout "$to" "$sim" run "$cfg" -o "$out/$name.csv" --summary "$out/$name.summary.csv" "$@" > "$out/$name.log" 2>&1
  echo "$name exit $?" >> "$out/status.txt"
}
# implicit MPOC: 20 s at 1 ms, 5 s at 0.5 ms, 1 s at 0.1 ms (CPU time)
for sc in smooth nominal; do run ${sc}_1khz_implicit 1200 configs/sampled/${sc}_1khz.yaml; done
for sc in smooth nominal; do run ${sc}_2khz_implicit 900 configs/sampled/${sc}_2khz.yaml --set simulation.t_end=5; done
for sc in smooth nominal; do run ${sc}_10khz_implicit 900 configs/sampled/${sc}_10khz.yaml --set simulation.t_end=1; done
# the continuous laws read the plant's exact outputs (no additive noise, no quantisation);
# the nominal ones are configs/paper/nominal.yaml and configs/paper/pds.yaml
run smooth_cont_pds 600 configs/sampled/smooth_1khz.yaml --set controller.type=pds --set controller.pds.continuous=true \
    --set sensors.noise.enabled=false --set sensors.quantisation.theta=0 --set simulation.t_end=5
run smooth_cont_mpoc 1200 configs/sampled/smooth_1khz.yaml --set loop.mode=continuous --set controller.mpoc.discretization=auto \
    --set sensors.noise.enabled=false --set sensors.quantisation.theta=0 --set simulation.t_end=5
# the literal Table 2 MPOC and the sampled PDS (with the configs' actuator limits they chatter
# between the limits instead of diverging) and the LQG: 5 s each
for sc in smooth nominal; do
  for p in 1khz 2khz 10khz; do
    cfg=configs/sampled/${sc}_${p}.yaml
    run ${sc}_${p}_explicit 300 "$cfg" --set controller.mpoc.discretization=explicit --set simulation.t_end=5
    run ${sc}_${p}_pds 300 "$cfg" --set controller.type=pds --set controller.pds.continuous=false --set simulation.t_end=5
    run ${sc}_${p}_lqg 300 "$cfg" --set controller.type=lqg --set simulation.t_end=5
  done
done
echo alldone >> "$out/status.txt"
