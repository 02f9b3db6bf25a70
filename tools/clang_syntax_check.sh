#!/usr/bin/env bash
# Compile every .cpp of src/, apps/ and fuzz/ with clang++ -fsyntax-only and the project's
# warnings as errors (docs/hardening.md, "Second compiler"). The default build uses g++, which
# accepts a few things C++17 forbids (a lambda capturing a structured binding); this keeps the
# sources valid for clang, which `make fuzz` needs. ctest `clang_syntax_check` (label unit).
#
#   tools/clang_syntax_check.sh [-j N] [--cxx CLANG++] [--isystem DIR]... [--cache DIR] [SOURCE_DIR] [-- FLAG...]
#
#   -j N           files compiled in parallel (default 2)
#   --cxx PATH     the clang++ to use (default: clang++, else clang++-14, on PATH)
#   --isystem DIR  third-party include directory (default /usr/include/eigen3; repeatable)
#   --cache DIR    remember clean files (keyed on compiler, command and the content of every
#                  header read) and skip them while unchanged; default off; ctest uses
#                  BUILD/clang_syntax_check_cache
#   SOURCE_DIR     the project root (default: this script's ..)
#   -- FLAG...     the warning flags (default: -Wall -Wextra -Wpedantic -Wshadow, the
#                  FLEXARM_WARNINGS of CMakeLists.txt, which passes its own list); -Werror is added
#
# Exit status: 0 all clean; 1 some file has an error or warning (its diagnostics are printed);
# 77 clang++ is not installed (ctest SKIP_RETURN_CODE; Debian package `clang`, `make deps`).
set -euo pipefail

jobs=2
cxx=""
cache=""
isystem=()
src_dir=""
flags=()
while [ $# -gt 0 ]; do
  case "$1" in
    -j) jobs="$2"; shift 2 ;;
    -j*) jobs="${1#-j}"; shift ;;
    --cxx) cxx="$2"; shift 2 ;;
    --isystem) isystem+=("$2"); shift 2 ;;
    --cache) cache="$2"; shift 2 ;;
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

if [ -n "$cache" ]; then cache="$(mkdir -p "$cache" && cd "$cache" && pwd)"; fi
cd "$src_dir"
mapfile -t files < <(find src apps fuzz -name '*.cpp' | LC_ALL=C sort)
if [ ${#files[@]} -eq 0 ]; then
  echo "clang_syntax_check: no .cpp files under $src_dir/{src,apps,fuzz}" >&2
  exit 1
fi

# The include directories and definitions of the CMake targets: include/ (public), src/ (the
# library's private headers, e.g. src/io/config/schema.hpp) and flexarm-sim's FLEXARM_VERSION.
# SUNDIALS, yaml-cpp, Ceres, glog and CLI11 are in /usr/include.
pp=("$cxx" -std=c++17 -DNDEBUG -Iinclude -Isrc -DFLEXARM_VERSION='"syntax-check"')
for d in "${isystem[@]}"; do pp+=(-isystem "$d"); done
cmd=("${pp[@]}" -fsyntax-only "${flags[@]}" -Werror)

logs="$(mktemp -d)"
trap 'rm -rf "$logs"' EXIT
export CSC_LOGS="$logs" CSC_CACHE="$cache"
printf '%s\0' "${cmd[@]}" >"$logs/cmd"
printf '%s\0' "${pp[@]}" >"$logs/pp"
{ command -v "$cxx"; "$cxx" --version; } >"$logs/version"

# One file: its diagnostics go to $CSC_LOGS/NAME.log, a failure to NAME.fail. With a cache
# directory, a file whose compiler, command and every file read (clang -M: the .cpp and all its
# headers, by path and content) are those of an earlier clean check is not compiled again
# (NAME.cached); only clean results are cached, so a failing file is always compiled and shown.
check_one() {
  local f="$1" log key="" deps
  local -a cmd pp
  log="$CSC_LOGS/$(printf '%s' "$f" | tr / _)"
  mapfile -d '' -t cmd <"$CSC_LOGS/cmd"
  mapfile -d '' -t pp <"$CSC_LOGS/pp"
  if [ -n "$CSC_CACHE" ] && deps="$("${pp[@]}" -M -MT target "$f" 2>/dev/null)"; then
    key="$( { cat "$CSC_LOGS/cmd" "$CSC_LOGS/version"
              printf '%s\n' $deps | grep -v -e '^target:$' -e '^\\$' | LC_ALL=C sort -u | xargs -d '\n' sha256sum
            } | sha256sum | cut -c1-64)"
    echo "$key" >"$log.key"
    if [ -e "$CSC_CACHE/$key" ]; then
      touch "$log.cached"
      return 0
    fi
  fi
  if "${cmd[@]}" "$f" >"$log.log" 2>&1; then
    if [ -n "$key" ]; then : >"$CSC_CACHE/$key"; fi
  else
    touch "$log.fail"
  fi
}
export -f check_one

start=$SECONDS
printf '%s\n' "${files[@]}" | xargs -P "$jobs" -I{} bash -c 'check_one "$1"' check_one {}

failed=0
cached=0
for f in "${files[@]}"; do
  log="$logs/$(printf '%s' "$f" | tr / _)"
  [ ! -e "$log.cached" ] || cached=$((cached + 1))
  if [ -e "$log.fail" ] || { [ ! -e "$log.log" ] && [ ! -e "$log.cached" ]; }; then
    failed=$((failed + 1))
    echo "---- $f: FAILED"
    cat "$log.log" 2>/dev/null || echo "(not checked)"
  fi
done
# keep only the entries of this run's files
if [ -n "$cache" ]; then
  cat "$logs"/*.key 2>/dev/null | LC_ALL=C sort -u >"$logs/keys"
  for entry in "$cache"/*; do
    [ -e "$entry" ] || continue
    grep -qxF "$(basename "$entry")" "$logs/keys" || rm -f "$entry"
  done
fi
elapsed=$((SECONDS - start))
version="$("$cxx" --version | head -1)"
if [ $failed -gt 0 ]; then
  echo "clang_syntax_check: FAILED: $failed of ${#files[@]} files have errors or warnings ($version, ${flags[*]} -Werror, ${elapsed} s)"
  echo "command: ${cmd[*]} FILE.cpp"
  exit 1
fi
echo "clang_syntax_check: ${#files[@]} files clean, $cached of them unchanged since a clean check (cache ${cache:-off}) ($version, ${flags[*]} -Werror, ${elapsed} s)"
