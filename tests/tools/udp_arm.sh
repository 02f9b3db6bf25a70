#!/usr/bin/env bash
# ctest udp_arm (docs/embedding.md, "The arm interface"): flexarm-sim serve-arm on an ephemeral
# port of 127.0.0.1 and flexarm-rt --arm udp://127.0.0.1:PORT against it for 200 periods; the
# commands, sample by sample and to the last bit, must be those of flexarm-rt with its in-process
# simulated arm on the same configuration, with no fault on either side. Then the arm stops after
# 100 samples while the loop runs on: the 101 samples without a measurement get the real-time
# path's safe command (fault 1, within the actuator limits), counted as missed, and the run ends normally.
# The in-process commands are also those of the sampled simulation (flexarm-sim run).
# usage: udp_arm.sh FLEXARM_SIM FLEXARM_RT WORKDIR
set -euo pipefail
sim=$1 rt=$2 dir=$3
mkdir -p "$dir"
cd "$dir"
rm -f ./*.csv ./*.txt
cat > arm.yaml <<'YAML'
discretization: {method: chebyshev, nodes: 20}
initial: {theta: 0.62, theta_d: 0.0, w_tip_hat: 0.0}
observer: {type: pde, kp: 100, kd: 10}
reference: {type: cosine, amplitude: 0.62, omega: 2.827433388230814}
loop: {mode: sampled}
controller: {type: lqg}
sensors: {type: noisy, w3: strain_gauge, delay: 1}
actuators: {tau_max: 40, F_max: 30, tau_rate_max: 2000, F_rate_max: 4000}
sampling: {period: 1.0e-3}
YAML
fail() { echo "udp_arm: FAIL: $*"; exit 1; }
server=
trap '[ -n "$server" ] && kill "$server" 2>/dev/null; true' EXIT
serve() {  # serve N: start the arm, set $port
  "$sim" serve-arm arm.yaml --port 0 --samples "$1" --start-timeout 60 > server.txt 2>&1 &
  server=$!
  port=
  for _ in $(seq 300); do
    port=$(sed -n 's|.*listening on udp://127.0.0.1:\([0-9][0-9]*\).*|\1|p' server.txt)
    [ -n "$port" ] && break
    kill -0 "$server" 2>/dev/null || fail "serve-arm ended: $(cat server.txt)"
    sleep 0.1
  done
  [ -n "$port" ] || fail "serve-arm printed no port"
}

# 1. no packet lost: the same commands as the in-process arm
serve 201
"$rt" --no-rt --duration 0.2 --config arm.yaml --arm "udp://127.0.0.1:$port" --arm-timeout 2 --commands udp.csv > rt_udp.txt \
  || fail "flexarm-rt --arm udp exited $?: $(cat rt_udp.txt)"
wait "$server" || fail "serve-arm exited $?"
server=
grep -q "201 samples, 201 commands, 0 missing (last command held), 0 stale, 0 malformed" server.txt || fail "server: $(cat server.txt)"
grep -q "arm faults: missed 0, stale 0, skipped 0, malformed 0, send failed 0" rt_udp.txt || fail "client: $(cat rt_udp.txt)"
"$rt" --no-rt --duration 0.2 --config arm.yaml --commands sim.csv > rt_sim.txt || fail "flexarm-rt --arm sim exited $?"
[ "$(wc -l < udp.csv)" -eq 202 ] || fail "udp.csv: $(wc -l < udp.csv) lines, expected 202 (header + 201 samples)"
cmp udp.csv sim.csv || fail "the commands over UDP differ from the in-process arm's"
awk -F, 'NR > 1 && $3 != 0 { moved = 1 } END { exit !moved }' udp.csv || fail "all commands zero"
# and those of the sampled simulation (flexarm-sim run: its tau, F_b columns, shortest round-trip digits)
"$sim" run arm.yaml -o run.csv --set simulation.t_end=0.2 > run.txt 2>&1 || fail "flexarm-sim run exited $?: $(cat run.txt)"
awk -F, 'FNR == 1 { if (FILENAME == ARGV[1]) { for (i = 1; i <= NF; ++i) { if ($i == "tau") ct = i; if ($i == "F_b") cf = i } } next }
  FILENAME == ARGV[1] { tau[FNR] = $ct; F[FNR] = $cf; rows = FNR; next }
  { if (!(FNR in tau) || $3 != tau[FNR] || $4 != F[FNR]) bad = FNR; seen = FNR }
  END { if (!ct || !cf || bad || seen != rows || rows != 202) { print "row " bad " of " rows; exit 1 } }' run.csv sim.csv \
  || fail "flexarm-rt's commands differ from flexarm-sim run's"

# 2. the arm stops after 100 samples: the loop's last 101 samples are missed, each gets the safe command
serve 100
"$rt" --no-rt --duration 0.2 --config arm.yaml --arm "udp://127.0.0.1:$port" --arm-timeout 0.02 --commands lost.csv > rt_lost.txt \
  || fail "flexarm-rt with a vanished arm exited $?: $(cat rt_lost.txt)"
wait "$server" || true
server=
grep -q "arm faults: missed 101, stale 0, skipped 0, malformed 0" rt_lost.txt || fail "client: $(cat rt_lost.txt)"
grep -q "commands finite" rt_lost.txt || fail "non-finite commands: $(cat rt_lost.txt)"
# rows 0..99 equal the lossless run; rows 100..200: measured 0, fault 1 (NonFiniteInput: the
# controller's safe command, its last finite one), after the actuator limits: within tau_max, F_max
# and moving by at most the rate limits (2000 N m/s, 4000 N/s: 2 N m, 4 N per 1 ms sample)
head -101 lost.csv | cmp - <(head -101 udp.csv) || fail "the samples before the loss differ"
awk -F, 'function abs(x) { return x < 0 ? -x : x }
  NR > 101 && ($6 != 0 || $5 != 1 || abs($3) > 40 || abs($4) > 30 || abs($3 - tau) > 2 * (1 + 1e-12) || abs($4 - F) > 4 * (1 + 1e-12)) { bad = NR }
  NR > 1 { tau = $3; F = $4 } END { exit bad ? 1 : 0 }' lost.csv || fail "a missed sample did not get the safe command"
[ "$(awk -F, 'NR > 1 && $6 == 0' lost.csv | wc -l)" -eq 101 ] || fail "expected 101 missed rows"
echo "udp_arm: ok (200 periods over UDP identical to the in-process arm; 101 missed samples got the safe command)"
