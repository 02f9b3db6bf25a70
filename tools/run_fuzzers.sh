#!/usr/bin/env bash
# Run every libFuzzer target for a bounded time (docs/hardening.md).
#
#   tools/run_fuzzers.sh [SECONDS_PER_TARGET] [TARGET...]     (default 60 s, all targets)
#
# Configures and builds build-fuzz/ with clang++ (-DFLEXARM_FUZZ=ON; the library is built with
# -fsanitize=address,undefined,fuzzer-no-link), then runs each target with -max_total_time on a
# working corpus build-fuzz/corpus/<target>/ seeded from the checked-in fuzz/corpus/<target>/.
# Crashes go to build-fuzz/artifacts/<target>/; the logs to build-fuzz/logs/<target>.log. The
# last lines print, per target, the executions, the coverage and whether it found a crash.
# Exit status: 0 if no target crashed, 1 otherwise. Needs clang and libclang-rt-14-dev (Debian;
# `make fuzz-deps`).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET="${1:-60}"
shift || true
BUILD="${FUZZ_BUILD_DIR:-build-fuzz}"
CXX_FUZZ="${CXX_FUZZ:-clang++}"
JOBS="${JOBS:-2}"
ALL=(fuzz_config fuzz_input_table fuzz_identify_data fuzz_rt_step fuzz_arm_packet)
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=("${ALL[@]}")

cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$CXX_FUZZ" \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer" \
  -DFLEXARM_FUZZ=ON -DFLEXARM_BUILD_TESTS=OFF -DFLEXARM_BUILD_APPS=OFF -DFLEXARM_BUILD_BENCH=OFF >/dev/null
cmake --build "$BUILD" --target "${TARGETS[@]}" -j"$JOBS"

mkdir -p "$BUILD/logs"
status=0
summary=()
for t in "${TARGETS[@]}"; do
  mkdir -p "$BUILD/corpus/$t" "$BUILD/artifacts/$t"
  cp -n fuzz/corpus/"$t"/* "$BUILD/corpus/$t/" 2>/dev/null || true
  echo "==> $t for ${SECONDS_PER_TARGET} s (log $BUILD/logs/$t.log)"
  set +e
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}" \
    "$BUILD/fuzz/$t" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
    -artifact_prefix="$BUILD/artifacts/$t/" -print_final_stats=1 "$BUILD/corpus/$t" >"$BUILD/logs/$t.log" 2>&1
  rc=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$BUILD/logs/$t.log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$BUILD/logs/$t.log" | tail -1 | grep -o '[0-9]*' || echo "?")
  ft=$(grep -o 'ft: [0-9]*' "$BUILD/logs/$t.log" | tail -1 | grep -o '[0-9]*' || echo "?")
  units=$(ls "$BUILD/corpus/$t" | wc -l)
  if [ $rc -ne 0 ]; then
    status=1
    verdict="CRASH (exit $rc; artifacts in $BUILD/artifacts/$t/)"
  else
    verdict="no crash"
  fi
  summary+=("$t: ${SECONDS_PER_TARGET} s, $runs executions, cov $cov, ft $ft, corpus $units inputs: $verdict")
done
echo
printf '%s\n' "${summary[@]}"
exit $status
