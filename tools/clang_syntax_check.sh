#!/usr/bin/env bash
# Compile every .cpp of src/, apps/ and fuzz/ with clang++ -fsyntax-only and the project's
# warnings as errors (docs/hardening.md, "Second compiler"). The default build uses g++, which
# accepts a few things C++17 forbids (a lambda capturing a structured binding); this keeps the
# sources valid for clang, which `make fuzz` needs. ctest `clang_syntax_check` (label unit).
#
#   tools/clang_syntax_check.sh [-j N] [--cxx CLANG++] [--isystem DIR]... [SOURCE_DIR] [-- FLAG...]
#
#   -j N           files compiled in parallel (default 2)
#   --cxx PATH     the clang++ to use (default: clang++, else clang++-14, on PATH)
#   --isystem DIR  third-party include directory (default /usr/include/eigen3; repeatable)
#   SOURCE_DIR     the project root (default: this script's ..)
#   -- FLAG...     the warning flags (default: -Wall -Wextra -Wpedantic -Wshadow, the
#                  FLEXARM_WARNINGS of CMakeLists.txt, which passes its own list); -Werror is added
#
# Exit status: 0 all clean; 1 some file has an error or warning (its diagnostics are printed);
# 77 clang++ is not installed (ctest SKIP_RETURN_CODE; Debian package `clang`, `make deps`).
set -euo pipefail

jobs=2
cxx=""
isystem=()
src_dir=""
flags=()
while [ $# -gt 0 ]; do
  case "$1" in
    -j) jobs="$2"; shift 2 ;;
    -j*) jobs="${1#-j}"; shift ;;
    --cxx) cxx="$2"; shift 2 ;;
    --isystem) isystem+=("$2"); shift 2 ;;
    --) shift; flags=("$@"); break ;;
    -*) echo "clang_syntax_check: unknown option $1" >&2; exit 2 ;;
    *) src_dir="$1"; shift ;;
  esac
done
[ -n "$src_dir" ] || src_dir="$(cd "$(dirname "$0")/.." && pwd)"
[ ${#isystem[@]} -gt 0 ] || isystem=(/usr/include/eigen3)
[ ${#flags[@]} -gt 0 ] || flags=(-Wall -Wextra -Wpedantic -Wshadow)

if [ -z "$cxx" ]; then
  cxx="$(command -v clang++ || command -v clang++-14 || true)"
fi
if [ -z "$cxx" ] || ! command -v "$cxx" >/dev/null 2>&1; then
  echo "clang_syntax_check: SKIPPED: clang++ is not installed (${cxx:-no clang++ or clang++-14 on PATH};" \
    "Debian package 'clang', run 'make deps')"
  exit 77
fi

cd "$src_dir"
mapfile -t files < <(find src apps fuzz -name '*.cpp' | LC_ALL=C sort)
if [ ${#files[@]} -eq 0 ]; then
  echo "clang_syntax_check: no .cpp files under $src_dir/{src,apps,fuzz}" >&2
  exit 1
fi

# The include directories and definitions of the CMake targets: include/ (public), src/ (the
# library's private headers, e.g. src/config/schema.hpp), fuzz/ (fuzz_common.hpp), and
# flexarm-sim's FLEXARM_VERSION. SUNDIALS, yaml-cpp, Ceres, glog and CLI11 are in /usr/include.
cmd=("$cxx" -std=c++17 -fsyntax-only -DNDEBUG "${flags[@]}" -Werror
     -Iinclude -Isrc -Ifuzz -DFLEXARM_VERSION='"syntax-check"')
for d in "${isystem[@]}"; do cmd+=(-isystem "$d"); done

logs="$(mktemp -d)"
trap 'rm -rf "$logs"' EXIT
start=$SECONDS
# one process per file; a file's diagnostics go to its own log, its exit status to a .fail marker
printf '%s\n' "${files[@]}" | xargs -P "$jobs" -I{} sh -c \
  'log="$1/$(echo "$2" | tr / _)"; shift 2; "$@" >"$log.log" 2>&1 || touch "$log.fail"' \
  sh "$logs" {} "${cmd[@]}" {}

failed=0
for f in "${files[@]}"; do
  log="$logs/$(echo "$f" | tr / _)"
  if [ -e "$log.fail" ]; then
    failed=$((failed + 1))
    echo "---- $f: FAILED"
    cat "$log.log"
  fi
done
elapsed=$((SECONDS - start))
version="$("$cxx" --version | head -1)"
if [ $failed -gt 0 ]; then
  echo "clang_syntax_check: FAILED: $failed of ${#files[@]} files have errors or warnings ($version, ${flags[*]} -Werror, ${elapsed} s)"
  echo "command: ${cmd[*]} FILE.cpp"
  exit 1
fi
echo "clang_syntax_check: ${#files[@]} files clean ($version, ${flags[*]} -Werror, ${elapsed} s)"
