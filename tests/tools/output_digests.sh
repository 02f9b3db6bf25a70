#!/bin/bash
# Stored-value test of the shipped configurations (ctest output_digests; docs/architecture.md):
# every single-run config in configs/ (default, paper, examples, sampled, sampled/damped, identify/record) runs
# for 0.05 s; the SHA-256 of its CSV, profile and summary must equal the digests recorded in
# tests/data/output_digests.txt. Refactors must keep the outputs byte-identical; a change that is
# meant to change outputs records new digests with --write and says why in its commit.
#   output_digests.sh FLEXARM_SIM SOURCE_DIR [--write]
set -euo pipefail
sim=$1; src=$2; mode=${3:-check}
stored=$src/tests/data/output_digests.txt
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
configs=$(cd "$src" && ls configs/default.yaml configs/paper/{nominal,pds,noise,uncertainty}.yaml configs/examples/*.yaml \
          configs/sampled/*.yaml configs/sampled/damped/*.yaml configs/identify/record.yaml)
for c in $configs; do
  name=${c//\//_}
  "$sim" run "$src/$c" --set simulation.t_end=0.05 -o "$work/$name.csv" --profile "$work/$name.prof.csv" \
    --summary "$work/$name.sum.csv" > "$work/$name.log" 2>&1 || { echo "output_digests: $c failed:"; cat "$work/$name.log"; exit 1; }
  for k in csv prof.csv sum.csv; do
    echo "$(sha256sum < "$work/$name.$k" | cut -c1-64)  $c ${k%.csv}" >> "$work/digests.txt"
  done
done
if [ "$mode" = "--write" ]; then cp "$work/digests.txt" "$stored"; echo "wrote $stored"; exit 0; fi
if diff -u "$stored" "$work/digests.txt"; then
  echo "output_digests: $(wc -l < "$stored") outputs of $(echo $configs | wc -w) configs byte-identical to the stored digests"
else
  echo "output_digests: outputs differ from tests/data/output_digests.txt (lines above)"; exit 1
fi
