#!/usr/bin/env bash
# The Slurm workflow of docs/sweeps.md, tested on a one-node Slurm cluster brought up on this
# machine (ctest label `slurm`, `make test-slurm`; needs root or password-less sudo):
#
#   tools/slurm/test_slurm.sh [FLEXARM_SIM]      the whole test (default FLEXARM_SIM: build/flexarm-sim)
#   tools/slurm/test_slurm.sh --install-only     only install Debian's slurm-wlm and munge if missing
#
#  1. installs slurm-wlm and munge if missing (apt-get update first; no service is started by the
#     packages: a temporary policy-rc.d denies it);
#  2. writes a private munge key, a munged socket and a minimal slurm.conf for this host into a
#     temporary directory (slurmctld and slurmd here, proctrack/linuxproc, task/none, no cgroup,
#     no accounting, ports SLURM_TEST_PORT and +1, default 16817) and starts munged, slurmctld and
#     slurmd in the foreground as children of this script;
#  3. checks that run_sweep.sh refuses a bad spec before submitting anything (exit 2, nothing
#     written), runs a 12-case Monte-Carlo sweep unsharded (the reference), then submits it with
#     tools/slurm/run_sweep.sh as a 4-task job array plus the dependent merge job, waits, and checks
#     that the merged summary.csv and every case CSV equal the unsharded run's byte for byte (and the
#     merge job's stats.csv equals `flexarm-sim stats` of the reference);
#  4. fault cases: in a second submission task 2 is cancelled with scancel after its first case and
#     task 3 fails (an injected exit 1); the merge job never starts (afterok), a manual merge refuses
#     the directory naming both missing shards, and `run_sweep.sh --resume --tasks 2,3` completes
#     them (task 2 skipping its finished case): merged summary again byte-identical;
#  5. on every exit path (trap): cancels its jobs and stops slurmd, slurmctld and munged (and any
#     slurmstepd that appeared), checks that none is left running, removes the temporary directory.
#
# Prints the time of each phase (install, start, runs, stop) and the total.
set -euo pipefail

src=$(cd "$(dirname "$0")/../.." && pwd)
t0=$(date +%s.%N)
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
log() { echo "test_slurm: $*"; }
die() { echo "test_slurm: FAILED: $*" >&2; exit 1; }

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"
  elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then sudo env DEBIAN_FRONTEND=noninteractive "$@"
  else die "needs root or password-less sudo (package installs, slurmd)"; fi
}

install_packages() {
  local missing=()
  for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then log "slurm-wlm and munge already installed"; return 0; fi
  log "installing ${missing[*]} (apt-get update first)"
  # the packages' maintainer scripts must not start system daemons: deny it while installing
  local policy=/usr/sbin/policy-rc.d made_policy=""
  if [ ! -e "$policy" ]; then
    as_root sh -c "printf '#!/bin/sh\nexit 101\n' > $policy && chmod 755 $policy"
    made_policy=1
  fi
  local rc=0
  as_root env DEBIAN_FRONTEND=noninteractive apt-get update -q >/dev/null || rc=$?
  [ $rc -eq 0 ] && { as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}" \
    >/dev/null || rc=$?; }
  [ -n "$made_policy" ] && as_root rm -f "$policy"
  [ $rc -eq 0 ] || die "apt-get failed (exit $rc)"
}

t_install=$(now)
install_packages
install_s=$(elapsed "$t_install")
log "install: ${install_s} s"
[ "${1:-}" = "--install-only" ] && exit 0

sim=${1:-$src/build/flexarm-sim}
[ -x "$sim" ] || die "$sim: not an executable flexarm-sim (build it first: cmake --build build --target flexarm-sim)"
sim=$(cd "$(dirname "$sim")" && pwd)/$(basename "$sim")
for b in munged slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v "$b" >/dev/null || [ -x "/usr/sbin/$b" ] || die "$b not found after the install"
done
export PATH="$PATH:/usr/sbin"

# ---- the private cluster -----------------------------------------------------------------------
D=$(mktemp -d /tmp/flexarm_slurm.XXXXXX)
chmod 700 "$D"
pids=()              # daemons started here, in start order
steps_before=" $(pgrep -x slurmstepd | tr '\n' ' ' || true) "
cleanup() {
  local rc=$?
  set +e
  local t_stop
  t_stop=$(now)
  if [ -n "${SLURM_CONF:-}" ] && [ ${#pids[@]} -ge 2 ]; then
    scancel --quiet --user="$(id -un)" 2>/dev/null
    for _ in $(seq 1 100); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  # let the step daemons of the cancelled jobs finish (they outlive squeue's view for a moment)
  for _ in $(seq 1 50); do
    local mine=""
    for p in $(pgrep -x slurmstepd); do case "$steps_before" in *" $p "*) ;; *) mine+=" $p" ;; esac; done
    [ -z "$mine" ] && break
    sleep 0.2
  done
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill -TERM "${pids[i]}" 2>/dev/null; done
  for p in "${pids[@]}"; do
    for _ in $(seq 1 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$p" 2>/dev/null && { echo "test_slurm: pid $p did not stop on TERM, killing" >&2; kill -KILL "$p"; }
    wait "$p" 2>/dev/null
  done
  # step daemons of this cluster (none should be left once the jobs are cancelled)
  for p in $(pgrep -x slurmstepd); do
    case "$steps_before" in *" $p "*) ;; *) echo "test_slurm: stopping leftover slurmstepd $p" >&2; kill -KILL "$p" ;; esac
  done
  local left=""
  for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && left+=" $p"; done
  if [ -n "$left" ]; then echo "test_slurm: still running:$left" >&2; rc=1
  elif [ ${#pids[@]} -gt 0 ]; then log "stopped munged, slurmctld and slurmd (nothing left running) in $(elapsed "$t_stop") s"; fi
  if [ $rc -ne 0 ] && [ -d "$D" ]; then
    for f in "$D"/log/*.log; do [ -f "$f" ] && { echo "---- $f (last 15 lines)" >&2; tail -n 15 "$f" >&2; }; done
  fi
  rm -rf "$D"
  log "total $(elapsed "$t0") s"
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

t_start=$(now)
mkdir -p "$D/munge" "$D/log" "$D/state" "$D/spool" "$D/run" "$D/work"
chmod 700 "$D/munge"
dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$D/munge/munge.key"
munged --foreground --force --key-file="$D/munge/munge.key" --socket="$D/munge/munge.socket" \
  --pid-file="$D/munge/munged.pid" --log-file="$D/log/munged.log" --seed-file="$D/munge/munged.seed" \
  >>"$D/log/munged.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 50); do [ -S "$D/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$D/munge/munge.socket" ] || die "munged did not create its socket"
munge --socket="$D/munge/munge.socket" -n | unmunge --socket="$D/munge/munge.socket" >/dev/null || die "munge round trip failed"

host=$(hostname -s)
port=${SLURM_TEST_PORT:-16817}
cpus=$(nproc)
export SLURM_CONF="$D/slurm.conf"
cat > "$SLURM_CONF" <<EOF
# one-node test cluster of tools/slurm/test_slurm.sh (temporary)
ClusterName=flexarmtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$D/munge/munge.socket
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/run/slurmctld.pid
SlurmdPidFile=$D/run/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
SchedulerParameters=sched_interval=1
MinJobAge=3600
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
slurmctld -D -c -f "$SLURM_CONF" >>"$D/log/slurmctld.out" 2>&1 &
pids+=($!)
for _ in $(seq 1 100); do scontrol ping 2>/dev/null | grep -q "is UP" && break; sleep 0.2; done
scontrol ping | grep -q "is UP" || die "slurmctld did not come up"
slurmd -D -f "$SLURM_CONF" -N "$host" >>"$D/log/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 1 150); do
  state=$(sinfo -h -N -o %T 2>/dev/null | head -n 1)
  [ "$state" = idle ] && break
  sleep 0.2
done
[ "$state" = idle ] || die "node not idle after 30 s (state '$state')"
start_s=$(elapsed "$t_start")
log "cluster up ($host, $cpus CPUs, slurm $(sinfo -V | awk '{print $2}')) in ${start_s} s"

# ---- the sweep ---------------------------------------------------------------------------------
W=$D/work
cd "$W"
# open loop, Chebyshev N = 8, 0.4 s: about a second of wall time per case
cat > base.yaml <<'EOF'
discretization: {method: chebyshev, nodes: 8}
sampling: {period: 1.0e-3}
simulation: {t_end: 0.4}
controller: {type: none}
inputs: {tau: 1.0}
metrics: {t_from: 0.0, t_to: 0.4}
EOF
cat > mc.yaml <<'EOF'
base: base.yaml
grid:
  sample:
    count: 12
    seed: 18
    plant.EI: {dist: uniform, min: 3600, max: 5400}
    plant.tip_mass: {dist: normal, mean: 2.0, sd: 0.2}
    plant.rho_A: {dist: lognormal, mu: 0.85, sigma: 0.1}
    inputs.tau: {dist: choice, values: [0.5, 1.0, 2.0]}
EOF
t_ref=$(now)
"$sim" sweep mc.yaml -d ref > ref.log 2>&1 || { cat ref.log >&2; die "unsharded reference sweep failed"; }
ref_s=$(elapsed "$t_ref")
log "unsharded reference: 12 cases in ${ref_s} s"

job_state() { scontrol -o show job "$1" 2>/dev/null | tr ' ' '\n' | sed -n 's/^JobState=//p' | head -n 1; }
job_reason() { scontrol -o show job "$1" 2>/dev/null | tr ' ' '\n' | sed -n 's/^Reason=//p' | head -n 1; }
# waits until none of the given jobs (array ids cover their tasks) is pending or running
wait_done() {
  local limit=$1; shift
  local t; t=$(date +%s)
  while [ -n "$(squeue -h -t PD,R,CG,CF -j "$(IFS=,; echo "$*")" 2>/dev/null)" ]; do
    [ $(($(date +%s) - t)) -lt "$limit" ] || { squeue >&2; die "jobs $* not done after $limit s"; }
    sleep 0.2
  done
}
same_outputs() {  # DIR: summary.csv and every case CSV byte-identical to the reference
  cmp "$1/summary.csv" ref/summary.csv || die "$1/summary.csv differs from the unsharded summary"
  local n=0
  for f in ref/case_*.csv; do
    case "$f" in *.summary.csv) continue ;; esac
    cmp "$f" "$1/$(basename "$f")" || die "$1/$(basename "$f") differs from the unsharded run"
    n=$((n + 1))
  done
  [ "$n" -eq 12 ] || die "expected 12 case CSVs in ref, got $n"
}

# 0. a bad spec: run_sweep.sh exits 2 naming the key, submits nothing, writes nothing
sed 's/max: 5400/max: 3000/' mc.yaml > bad.yaml
rc=0
"$src/tools/slurm/run_sweep.sh" -n 4 --sim "$sim" bad.yaml outbad > bad.out 2>&1 || rc=$?
[ $rc -eq 2 ] || die "bad spec: run_sweep.sh exited $rc, expected 2 ($(cat bad.out))"
grep -q "grid.sample.plant.EI.max: max must be greater than min" bad.out || die "bad spec: unexpected message $(cat bad.out)"
[ -z "$(squeue -h)" ] && [ ! -e outbad ] || die "bad spec: something was submitted or written"
log "bad spec refused before submission: $(cat bad.out)"

# A. the plain run: 4 shards + merge (with statistics)
t_a=$(now)
ids=$("$src/tools/slurm/run_sweep.sh" -n 4 --stats --sim "$sim" mc.yaml outA | tail -n 1)
read -r arr mrg <<< "$ids"
log "A: submitted array job $arr and merge job $mrg"
wait_done 600 "$arr" "$mrg"
for k in 1 2 3 4; do [ "$(job_state "${arr}_$k")" = COMPLETED ] || die "A: task $k: $(job_state "${arr}_$k")"; done
[ "$(job_state "$mrg")" = COMPLETED ] || die "A: merge job: $(job_state "$mrg") ($(cat outA/slurm/merge.out 2>/dev/null))"
same_outputs outA
"$sim" stats ref -o ref_stats.csv > /dev/null
cmp outA/stats.csv ref_stats.csv || die "A: stats.csv differs from flexarm-sim stats of the reference"
a_s=$(elapsed "$t_a")
log "A: 4 shards + merge: merged summary and 12 case CSVs byte-identical to the unsharded run (${a_s} s)"

# B. faults: task 2 cancelled after its first case, task 3 fails; then resubmitted with --resume
cat > fault-sim <<EOF
#!/bin/bash
if [ "\${SLURM_ARRAY_TASK_ID:-}" = 3 ] && [ -e "$W/fail_task_3" ]; then
  rm -f "$W/fail_task_3"; echo "fault-sim: injected failure of task 3" >&2; exit 1
fi
exec "$sim" "\$@"
EOF
chmod +x fault-sim
touch fail_task_3
t_b=$(now)
ids=$("$src/tools/slurm/run_sweep.sh" -n 4 --sim "$W/fault-sim" mc.yaml outB | tail -n 1)
read -r arr mrg <<< "$ids"
log "B: submitted array job $arr and merge job $mrg"
# shard 2 holds cases 1, 5, 9: cancel it once case 1 is finished
t=$(date +%s)
until [ -f outB/case_0001.summary.csv ]; do
  [ $(($(date +%s) - t)) -lt 300 ] || die "B: case 1 not finished after 300 s"
  sleep 0.05
done
scancel "${arr}_2"
log "B: cancelled task ${arr}_2 after its first case"
wait_done 600 "$arr"
[ -f outB/summary_shard_2_of_4.csv ] && die "B: task 2 finished all its cases before it was cancelled (cases too fast?)"
[ "$(job_state "${arr}_2")" = CANCELLED ] || die "B: task 2: $(job_state "${arr}_2"), expected CANCELLED"
[ "$(job_state "${arr}_3")" = FAILED ] || die "B: task 3: $(job_state "${arr}_3"), expected FAILED"
for k in 1 4; do [ "$(job_state "${arr}_$k")" = COMPLETED ] || die "B: task $k: $(job_state "${arr}_$k")"; done
for _ in $(seq 1 50); do [ "$(job_reason "$mrg")" = DependencyNeverSatisfied ] && break; sleep 0.2; done
[ "$(job_state "$mrg")" = PENDING ] && [ "$(job_reason "$mrg")" = DependencyNeverSatisfied ] ||
  die "B: merge job: $(job_state "$mrg") ($(job_reason "$mrg")), expected PENDING (DependencyNeverSatisfied)"
scancel "$mrg"
[ -e outB/summary.csv ] && die "B: a merged summary was written"
rc=0
"$sim" merge outB -o outB/summary.csv > merge_b.out 2> merge_b.err || rc=$?
[ $rc -eq 2 ] || die "B: merge of the incomplete shards exited $rc, expected 2"
grep -q "missing shard summary summary_shard_2_of_4.csv, summary_shard_3_of_4.csv" merge_b.err ||
  die "B: merge message does not name the missing shards: $(cat merge_b.err)"
[ -e outB/summary.csv ] && die "B: the refused merge wrote outB/summary.csv"
log "B: merge refused: $(cat merge_b.err)"
ids=$("$src/tools/slurm/run_sweep.sh" -n 4 --tasks 2,3 --resume --sim "$W/fault-sim" mc.yaml outB | tail -n 1)
read -r arr2 mrg2 <<< "$ids"
log "B: resubmitted tasks 2,3 with --resume: array job $arr2, merge job $mrg2"
wait_done 600 "$arr2" "$mrg2"
for k in 2 3; do [ "$(job_state "${arr2}_$k")" = COMPLETED ] || die "B: resubmitted task $k: $(job_state "${arr2}_$k")"; done
[ "$(job_state "$mrg2")" = COMPLETED ] || die "B: merge job: $(job_state "$mrg2")"
grep -q "3 cases (1 already done, skipped), 2 run" outB/slurm/shard_2_of_4.out ||
  die "B: resumed task 2 did not skip its finished case: $(cat outB/slurm/shard_2_of_4.out)"
same_outputs outB
b_s=$(elapsed "$t_b")
log "B: cancelled + failed tasks resubmitted with --resume: merged outputs byte-identical (${b_s} s)"
log "PASSED (install ${install_s} s, cluster start ${start_s} s, reference ${ref_s} s, A ${a_s} s, B ${b_s} s)"
