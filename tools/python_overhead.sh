#!/bin/bash
# Wall and CPU time of `flexarm-sim run` against `flexarm.run` on one scenario, interleaved
# (docs/python.md, "Measurements"). Both include process start; the CLI writes its CSV, the
# Python call builds the numpy arrays.
#   tools/python_overhead.sh [BUILD_DIR] [CONFIG] [REPEATS]
set -euo pipefail
build=${1:-build}
config=${2:-configs/paper/nominal.yaml}
repeats=${3:-3}
py=${PYTHON:-/usr/bin/python3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "what,repeat,wall_s,user_s,sys_s"
for k in $(seq 1 "$repeats"); do
  /usr/bin/time -f "cli,$k,%e,%U,%S" -o "$tmp/t" "$build/flexarm-sim" run "$config" -o "$tmp/run.csv" >/dev/null
  cat "$tmp/t"
  PYTHONPATH="$build/python" /usr/bin/time -f "python,$k,%e,%U,%S" -o "$tmp/t" "$py" -c \
    "import sys, flexarm; r = flexarm.run(flexarm.load_config(sys.argv[1])); assert len(r['t']) > 1" "$config"
  cat "$tmp/t"
done
