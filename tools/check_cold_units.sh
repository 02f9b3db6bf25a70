#!/bin/bash
# ctest cold_units_no_eigen (docs/architecture.md, "Build cost"). The units that Release compiles
# at -O1 (flexarm_io_objects, flexarm-sim; CMakeLists.txt) must not define a weak (COMDAT) copy
# of an Eigen template: the linker keeps the first copy it meets, and an -O1 copy of a kernel the
# -O3 code also instantiates (a product, a solver) could be the one the real-time path and the
# plant call. Results would not change (no -ffast-math), their speed would.
#   check_cold_units.sh NM PATH...   (a PATH is an object file or a folder searched for *.o)
set -euo pipefail
nm_tool=$1; shift
objects=()
for p in "$@"; do
  if [ -d "$p" ]; then while IFS= read -r o; do objects+=("$o"); done < <(find "$p" -name '*.o' | sort)
  elif [ -f "$p" ]; then objects+=("$p")
  else echo "check_cold_units: $p does not exist (build the targets first)"; exit 1; fi
done
[ ${#objects[@]} -gt 0 ] || { echo "check_cold_units: no object files in $*"; exit 1; }
bad=0
for o in "${objects[@]}"; do
  # weak (W, V) and unique (u) definitions, demangled
  hits=$("$nm_tool" -C --defined-only "$o" | awk '$2 ~ /^[WVu]$/' | grep -F 'Eigen::' || true)
  if [ -n "$hits" ]; then
    echo "check_cold_units: $o (an -O1 unit) defines $(echo "$hits" | wc -l) weak Eigen symbol(s), e.g.:"
    echo "$hits" | head -5 | cut -c1-200
    bad=1
  fi
done
[ $bad -eq 0 ] || { echo "move that code into an -O3 library, or out of the -O1 unit"; exit 1; }
echo "check_cold_units: ${#objects[@]} -O1 object file(s), no weak Eigen symbols"
