#!/usr/bin/env bash
# Server CPU per session-second as a deployment sees it: pdr-server alone on CPU 0 (taskset),
# pdr-loadgen on CPU 1, so the load generator's own cost and kernel work stay out of the
# server's figure. Beside it the floor that the transport sets: pdr-bench-sink (tests/bench/sink,
# a bare Beast WebSocket server that acks every frame and does nothing else) measured the same
# way, and the estimator's own cost from the core benchmark. For each case it prints
#   pdr_us  = pdr-server CPU (user + system, every thread) per session-second, kernel share
#   floor_us, est_us (BM_CoreEkfPerSample x rate), ratio = (pdr_us - est_us) / floor_us
# CPU is read from /proc/PID/stat over a steady window (every session open and streaming), and
# divided by the session-seconds served in it (accepted samples / rate); medians of RUNS runs,
# each against a fresh process. "sustained" counts the runs that kept up (clean, accepted rate
# within 1 % of the offered one): on a shared machine a starved run is still a cost figure.
#   tests/bench/session_cost.sh [BUILD_DIR]     (default: build/release)
# Environment: QUICK=1 (a short iteration: 1 run, 6 s window, binary, SQLite, 1,000 sessions,
#   10 and 25 samples); RUNS (3), WINDOW_S (10), BATCHES ("10 25 50"), ENCODINGS ("binary json"),
#   STORAGES ("memory sqlite"), SESSIONS ("1000 2000"), LOADGEN_ARGS (extra pdr-loadgen flags
#   for the matrix, e.g. "--ack-interval-ms 250 --output-rate-hz 4"), TARGET (1: also the
#   issue's target case, binary 25-sample SQLite 1,000 sessions, acks every 250 ms, poses at
#   4 Hz; 0 skips), SERVER_CPU (0) / LOADGEN_CPU (1).
# Writes tests/bench/results/session_cost.tsv (tests/bench/results.sh): each row's pdr and floor
# figures, and the ratio (its baseline: the floor measured in the same script).
set -euo pipefail

build_dir=${1:-build/release}
if [[ ${QUICK:-0} == 1 ]]; then
  : "${RUNS:=1}" "${WINDOW_S:=6}" "${BATCHES:=10 25}" "${ENCODINGS:=binary}" "${STORAGES:=sqlite}"
  : "${SESSIONS:=1000}"
fi
runs=${RUNS:-3}
window_s=${WINDOW_S:-10}
batches=${BATCHES:-"10 25 50"}
encodings=${ENCODINGS:-"binary json"}
storages=${STORAGES:-"memory sqlite"}
session_counts=${SESSIONS:-"1000 2000"}
target=${TARGET:-1}
server_cpu=${SERVER_CPU:-0}
loadgen_cpu=${LOADGEN_CPU:-1}
rate_hz=100
target_args="--ack-interval-ms 250 --output-rate-hz 4"

# shellcheck source=tests/bench/bench_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/bench_server.sh"
bench_init session_cost.sh "$build_dir" pdr-session-cost
# shellcheck source=tests/bench/results.sh
source "$(dirname "${BASH_SOURCE[0]}")/results.sh"
# Noise floor stated for a figure per session-second between rounds on this shared machine:
# 10 % (the same case gave 364-389 us in back-to-back rounds at one load); the spread of the runs
# when it is larger.
noise_pct=10
sink_exe=${SINK_EXE:-$build_dir/tests/bench/sink/pdr-bench-sink}
bench_exe=${BENCH_EXE:-$build_dir/tests/bench/pdr_bench}
for exe in "$sink_exe" "$bench_exe"; do
  [[ -x $exe ]] || { echo "session_cost.sh: $exe not built (cmake --build $build_dir)" >&2; exit 2; }
done
ticks_per_s=$(getconf CLK_TCK)

# cpu_ticks PID: "user system" clock ticks of a process so far (every thread).
cpu_ticks() { awk '{print $14, $15}' "/proc/$1/stat"; }

# start_sink: a fresh sink on CPU 0; sets server_pid and port like start_server.
start_sink() {
  taskset -c "$server_cpu" "$sink_exe" >"$work/server.out" 2>"$work/server.err" &
  server_pid=$!
  for _ in $(seq 1 100); do
    port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/server.out")
    [[ -n $port ]] && return 0
    sleep 0.1
  done
  echo "session_cost.sh: pdr-bench-sink did not start" >&2
  exit 1
}

# measure_once KIND BATCH ENCODING STORAGE SESSIONS ARGS: one run against a fresh server (KIND
# pdr) or sink; prints "us_per_session_s kernel_us ok p99_ack_ms".
measure_once() {
  local kind=$1 batch=$2 encoding=$3 storage=$4 sessions=$5 args=$6
  if [[ $kind == pdr ]]; then
    start_server --storage "$storage"
    # Every thread, those already started and (inheriting it) those to come.
    taskset -a -p -c "$server_cpu" "$server_pid" >/dev/null
  else
    start_sink
  fi
  local ramp_s=$(( (sessions + 999) / 1000 )) settle_s=2
  local duration_s=$((ramp_s + settle_s + window_s + 2))
  local report=$work/run.txt
  # shellcheck disable=SC2086
  taskset -c "$loadgen_cpu" "$loadgen_exe" --server "ws://127.0.0.1:$port" --token bench \
    --sessions "$sessions" --rate-hz "$rate_hz" --batch "$batch" --encoding "$encoding" \
    --ramp-s "$ramp_s" --duration-s "$duration_s" $args >"$report" 2>"$work/run.err" &
  local loadgen_pid=$! u0 s0 u1 s1 ok=1
  sleep $((ramp_s + settle_s))
  read -r u0 s0 < <(cpu_ticks "$server_pid")
  sleep "$window_s"
  read -r u1 s1 < <(cpu_ticks "$server_pid")
  wait "$loadgen_pid" || ok=0
  stop_server
  # Sustained: a clean loadgen run whose accepted rate is within 1 % of the offered one.
  awk -v a="$(value accepted_samples_per_s "$report")" -v n="$sessions" -v r="$rate_hz" \
    'BEGIN { exit !(a >= 0.99 * n * r) }' || ok=0
  # Session-seconds served in the window: the accepted rate over the steady window (so a run
  # that could not keep up on the shared machine is still charged per walker served).
  awk -v u=$((u1 - u0)) -v s=$((s1 - s0)) -v hz="$ticks_per_s" -v w="$window_s" -v r="$rate_hz" \
    -v a="$(value accepted_samples_per_s "$report")" -v ok="$ok" \
    -v p="$(value ack_latency_ms_p99 "$report")" \
    'BEGIN { ss = a / r * w; if (ss <= 0) ss = 1e-9
             printf "%.1f %.1f %d %s\n", (u + s) / hz * 1e6 / ss, s / hz * 1e6 / ss, ok, p }'
}

# measure KIND BATCH ENCODING STORAGE SESSIONS ARGS: RUNS runs; prints the medians
# "us kernel_us sustained_runs p99_ack_ms noise_pct" (noise: of us, results_noise).
measure() {
  local lines=() us=() kernel=() p99=() sustained=0
  for _ in $(seq 1 "$runs"); do
    local line
    line=$(measure_once "$@")
    lines+=("$line")
    read -r a b c d <<<"$line"
    us+=("$a"); kernel+=("$b"); p99+=("${d:-nan}"); sustained=$((sustained + c))
  done
  echo "$(median "${us[@]}") $(median "${kernel[@]}") $sustained $(median "${p99[@]}") $(results_noise "$noise_pct" "${us[@]}")"
}

# The estimator's own cost per session-second: the EKF per sample (core benchmark, median of
# 3) times the sample rate.
est_ns=$("$bench_exe" --benchmark_filter='^BM_CoreEkfPerSample$' --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=csv 2>/dev/null |
  awk -F, '$1 ~ /_median"?$/ { ns = $4; u = $5; gsub(/"/, "", u); if (u == "us") ns *= 1e3; print ns }')
est_us=$(awk -v ns="$est_ns" -v r="$rate_hz" 'BEGIN { printf "%.1f", ns * r / 1e3 }')

echo "pdr cost per session-second: server on CPU $server_cpu, pdr-loadgen on CPU $loadgen_cpu, $rate_hz Hz,"
echo "  ${window_s} s steady window, medians of $runs runs, a fresh server each run"
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "estimator: BM_CoreEkfPerSample ${est_ns} ns/sample = est_us $est_us per session-second"
mode="$runs run$( ((runs == 1)) || echo s), ${window_s} s windows"
if [[ ${QUICK:-0} == 1 ]]; then mode="QUICK: $mode"; else mode="full: $mode"; fi
results_begin session_cost "$mode" "$(printf 'QUICK=%s RUNS=%s WINDOW_S=%s BATCHES="%s" ENCODINGS="%s" STORAGES="%s" SESSIONS="%s" TARGET=%s LOADGEN_ARGS="%s" tests/bench/session_cost.sh BUILD_DIR' \
  "${QUICK:-0}" "$runs" "$window_s" "$batches" "$encodings" "$storages" "$session_counts" "$target" "${LOADGEN_ARGS:-}")"
results_row estimator.us_per_session_s "$est_us" us "$noise_pct" 3
printf '%-7s %-6s %-6s %-6s %-9s %-22s %-22s %-6s %s\n' case batch enc store sessions \
  "pdr_us (kernel)" "floor_us (kernel)" ratio "sustained p99_ack_ms(pdr,floor)"

# row LABEL BATCH ENCODING STORAGE SESSIONS ARGS: pdr and the floor, side by side. The floor
# depends only on the transport (batch, encoding, sessions): measured once per combination.
declare -A floor_cache
row() {
  local label=$1 batch=$2 encoding=$3 storage=$4 sessions=$5 args=$6
  local key="$batch-$encoding-$sessions" pdr floor
  pdr=$(measure pdr "$batch" "$encoding" "$storage" "$sessions" "$args")
  if [[ -z ${floor_cache[$key]:-} ]]; then
    floor_cache[$key]=$(measure sink "$batch" "$encoding" "$storage" "$sessions" "")
  fi
  floor=${floor_cache[$key]}
  read -r p pk ps pp pn <<<"$pdr"
  read -r f fk fs fp fn <<<"$floor"
  local ratio
  ratio=$(awk -v p="$p" -v e="$est_us" -v f="$f" 'BEGIN { printf "%.2f", (p - e) / f }')
  printf '%-7s %-6s %-6s %-6s %-9s %-22s %-22s %-6s %s/%s,%s/%s %s,%s\n' "$label" "$batch" "$encoding" \
    "$storage" "$sessions" "$p ($pk)" "$f ($fk)" "$ratio" \
    "$ps" "$runs" "$fs" "$runs" "$pp" "$fp"
  local key=$label.$batch.$encoding.$storage.$sessions
  results_row "$key.pdr_us_per_session_s" "$p" us "$pn" "$runs" "$ratio"
  results_row "$key.pdr_kernel_us" "$pk" us - "$runs"
  results_row "$key.floor_us_per_session_s" "$f" us "$fn" "$runs"
  results_row "$key.floor_kernel_us" "$fk" us - "$runs"
  # The ratio's noise: those of its two terms added.
  results_row "$key.ratio" "$ratio" "x floor" "$((pn + fn))" "$runs"
  results_row "$key.sustained_runs" "$ps" runs - "$runs"
  results_row "$key.floor_sustained_runs" "$fs" runs - "$runs"
  results_row "$key.p99_ack_ms" "$pp" ms - "$runs"
}

if [[ $target == 1 ]]; then
  row target 25 binary sqlite 1000 "$target_args"
fi
for sessions in $session_counts; do
  for encoding in $encodings; do
    for batch in $batches; do
      for storage in $storages; do
        row matrix "$batch" "$encoding" "$storage" "$sessions" "${LOADGEN_ARGS:-}"
      done
    done
  done
done
echo "matrix loadgen flags: ${LOADGEN_ARGS:-none: per-frame acks, the default pose rate}; target: $target_args"
results_end
