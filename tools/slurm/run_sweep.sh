#!/usr/bin/env bash
# Submit a flexarm-sim sweep to Slurm: a job array with one shard per task (--shard K/N) and a
# merge job that runs when every task has succeeded (--dependency=afterok). docs/sweeps.md,
# "Slurm"; tested on a one-node cluster by tools/slurm/test_slurm.sh (make test-slurm).
#
#   tools/slurm/run_sweep.sh [options] SPEC.yaml OUTDIR
#
#   -n, --shards N      number of shards = array tasks (default 4)
#   -j, --jobs J        threads per task (flexarm-sim sweep --jobs; also --cpus-per-task; default 1)
#   --tasks LIST        submit only these array indices, e.g. 2,3 (a resubmission; default 1-N)
#   --resume            tasks skip the cases already finished in OUTDIR (flexarm-sim sweep --resume)
#   --sim PATH          flexarm-sim binary (default: flexarm-sim on PATH, else build/flexarm-sim)
#   --stats             the merge job also writes OUTDIR/stats.csv (flexarm-sim merge --stats)
#   --time T            --time of the array tasks (default 01:00:00)
#   --sbatch-arg ARG    extra sbatch argument for both jobs (repeatable), e.g. --sbatch-arg=--partition=debug
#
# Prints "array job ID (tasks LIST), merge job ID" and, last, the two ids on one line
# ("ID_ARRAY ID_MERGE") for scripts. Task K logs to OUTDIR/slurm/shard_K_of_N.out, the merge to
# OUTDIR/slurm/merge.out. The merged summary is OUTDIR/summary.csv.
#
# A task exits 0 when its shard summary was written, even if some cases failed (exit 3 of the
# sweep): a failed case (e.g. an unstable arm of a Monte-Carlo study) is a result, recorded in
# the summary's status column. A task that did not finish (cancelled, timed out, crashed, bad
# spec) fails, the merge job then never starts (afterok), and `run_sweep.sh --resume --tasks K`
# resubmits shard K keeping its finished cases.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit "${1:-1}"; }

shards=4 jobs=1 tasks="" resume="" sim="" stats="" time_limit="01:00:00"
extra=()
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    -n|--shards) shards=$2; shift 2 ;;
    -j|--jobs) jobs=$2; shift 2 ;;
    --tasks) tasks=$2; shift 2 ;;
    --resume) resume=--resume; shift ;;
    --sim) sim=$2; shift 2 ;;
    --stats) stats=1; shift ;;
    --time) time_limit=$2; shift 2 ;;
    --sbatch-arg) extra+=("$2"); shift 2 ;;
    --sbatch-arg=*) extra+=("${1#--sbatch-arg=}"); shift ;;
    -h|--help) usage 0 ;;
    -*) echo "run_sweep.sh: unknown option $1" >&2; usage ;;
    *) args+=("$1"); shift ;;
  esac
done
[ ${#args[@]} -eq 2 ] || { echo "run_sweep.sh: expected SPEC.yaml OUTDIR" >&2; usage; }
spec=${args[0]} outdir=${args[1]}
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || { echo "run_sweep.sh: --shards must be a positive integer" >&2; exit 1; }
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "run_sweep.sh: --jobs must be a positive integer" >&2; exit 1; }
[ -n "$tasks" ] || tasks="1-$shards"
[[ "$tasks" =~ ^[0-9,-]+$ ]] || { echo "run_sweep.sh: --tasks must be a list like 1-4 or 2,3" >&2; exit 1; }
[ -f "$spec" ] || { echo "run_sweep.sh: $spec: no such spec file" >&2; exit 1; }
command -v sbatch >/dev/null || { echo "run_sweep.sh: sbatch not found (Slurm client tools)" >&2; exit 1; }
if [ -z "$sim" ]; then
  sim=$(command -v flexarm-sim || true)
  [ -n "$sim" ] || sim="$(cd "$(dirname "$0")/../.." && pwd)/build/flexarm-sim"
fi
[ -x "$sim" ] || { echo "run_sweep.sh: $sim: not an executable flexarm-sim" >&2; exit 1; }
# absolute paths: the jobs run in the submission directory, but be explicit
abs() { (cd "$(dirname "$1")" && printf '%s/%s' "$(pwd)" "$(basename "$1")"); }
sim=$(abs "$sim")
spec=$(abs "$spec")
# validate the spec and every case config before submitting anything (exit 2 names the file,
# line and key; nothing is written)
"$sim" sweep "$spec" -d "$outdir" --dry-run
mkdir -p "$outdir/slurm"
outdir=$(cd "$outdir" && pwd)
q() { printf '%q' "$1"; }
if [ "$shards" -eq 1 ]; then sumfile=summary.csv; else sumfile="summary_shard_\${SLURM_ARRAY_TASK_ID}_of_$shards.csv"; fi
task_cmd="$(q "$sim") sweep $(q "$spec") -d $(q "$outdir") --jobs $jobs --shard \${SLURM_ARRAY_TASK_ID}/$shards $resume; rc=\$?; \
if [ \$rc -eq 3 ] && [ -f $(q "$outdir")/$sumfile ]; then \
echo 'run_sweep.sh: some cases failed (see the status column); the shard is complete'; exit 0; fi; exit \$rc"

array_id=$(sbatch --parsable --job-name=flexarm-sweep --array="$tasks" --cpus-per-task="$jobs" --ntasks=1 \
  --time="$time_limit" --output="$outdir/slurm/shard_%a_of_$shards.out" ${extra[@]+"${extra[@]}"} \
  --wrap "$task_cmd")
array_id=${array_id%%;*}
merge_cmd="$(q "$sim") merge $(q "$outdir") -o $(q "$outdir/summary.csv")"
[ -n "$stats" ] && merge_cmd+=" --stats $(q "$outdir/stats.csv")"
merge_id=$(sbatch --parsable --job-name=flexarm-merge --dependency="afterok:$array_id" --ntasks=1 --cpus-per-task=1 \
  --time=00:10:00 --output="$outdir/slurm/merge.out" ${extra[@]+"${extra[@]}"} --wrap "$merge_cmd")
merge_id=${merge_id%%;*}
echo "run_sweep.sh: array job $array_id (tasks $tasks of $shards), merge job $merge_id (afterok:$array_id); output $outdir"
echo "$array_id $merge_id"
