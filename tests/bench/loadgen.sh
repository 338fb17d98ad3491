#!/usr/bin/env bash
# Load figures: pdr-loadgen against pdr-server, both on this machine.
#   tests/bench/loadgen.sh [BUILD_DIR]      (default: build/release)
# Environment (session counts are lists; "" skips a scenario): RUNS (3), DURATION_S (30),
#   BINARY_SESSIONS ("5000 10000"), JSON_SESSIONS (2000),
#   LATENCY_SESSIONS (2500), MEMORY_SESSIONS (2000; "" skips), SERVER_ARGS (extra pdr-server
#   flags), LOADGEN_ARGS (extra flags), LOADGEN_EXE (another pdr-loadgen binary to drive the load).
# Each scenario runs RUNS times against a fresh server; the medians are printed. A run is
# "sustained" when every session opened and ended, nothing was refused or left unacknowledged,
# no error came back, and the accepted rate is within 1 % of sessions x 100 Hz.
# p50/p99/max: frame sent to its first pose; ack_p99: frame sent to the ack that covers it.
# Memory: pdr-server's resident set before the sessions and while MEMORY_SESSIONS are open,
# idle (hello only, no frames) and active (streaming binary frames), per session.
set -euo pipefail

build_dir=${1:-build/release}
runs=${RUNS:-3}
duration_s=${DURATION_S:-30}
binary_sessions=${BINARY_SESSIONS-"5000 10000"}
json_sessions=${JSON_SESSIONS-2000}
latency_sessions=${LATENCY_SESSIONS-2500}
memory_sessions=${MEMORY_SESSIONS-2000}
# shellcheck source=tests/bench/bench_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/bench_server.sh"
bench_init loadgen.sh "$build_dir" pdr-bench

# run_scenario NAME SESSIONS ENCODING: RUNS runs, then one line of medians.
run_scenario() {
  local name=$1 sessions=$2 encoding=$3
  local accepted=() sent=() unacked=() p50=() p99=() pmax=() ack99=() sustained=0 errors="" clean=0
  for run in $(seq 1 "$runs"); do
    start_server
    local report=$work/$name-$run.txt
    # shellcheck disable=SC2086
    "$loadgen_exe" --server "ws://127.0.0.1:$port" --token bench --sessions "$sessions" \
      --rate-hz 100 --batch 10 --encoding "$encoding" --duration-s "$duration_s" \
      ${LOADGEN_ARGS:-} >"$report" 2>"$work/$name-$run.err" && clean=1 || clean=0
    stop_server
    accepted+=("$(value accepted_samples_per_s "$report")")
    # sustained: a clean run whose accepted rate is within 1 % of sessions x 100 Hz
    if ((clean)) && awk -v a="${accepted[-1]:-0}" -v n="$sessions" 'BEGIN { exit !(a >= 0.99 * n * 100) }'; then
      sustained=$((sustained + 1))
    fi
    sent+=("$(value sent_samples_per_s "$report")")
    unacked+=("$(value unacked_samples "$report")")
    p50+=("$(value latency_ms_p50 "$report")")
    p99+=("$(value latency_ms_p99 "$report")")
    pmax+=("$(value latency_ms_max "$report")")
    ack99+=("$(value ack_latency_ms_p99 "$report")")
    local run_errors
    run_errors=$(value errors "$report")
    [[ $run_errors == none ]] || errors="$errors run$run:$run_errors"
  done
  printf '%-22s sessions=%-6s sustained=%s/%s sent/s=%-9s accepted/s=%-9s unacked=%-6s p50_ms=%-7s p99_ms=%-7s max_ms=%-7s ack_p99_ms=%-7s errors=%s\n' \
    "$name" "$sessions" "$sustained" "$runs" "$(median "${sent[@]}")" "$(median "${accepted[@]}")" \
    "$(median "${unacked[@]}")" "$(median "${p50[@]}")" "$(median "${p99[@]}")" \
    "$(median "${pmax[@]}")" "$(median "${ack99[@]}")" "${errors:-none}"
}

# rss_kib PID: resident set size of a process, KiB.
rss_kib() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status"; }

# memory_scenario NAME SESSIONS [LOADGEN FLAGS]: RUNS runs; median server RSS growth per session,
# sampled halfway through the streaming time, once every session has opened.
memory_scenario() {
  local name=$1 sessions=$2
  shift 2
  local per_session=() base=() loaded=()
  local ramp_s=$(( (sessions + 999) / 1000 )) stream_s=10
  for run in $(seq 1 "$runs"); do
    start_server
    local before
    before=$(rss_kib "$server_pid")
    "$loadgen_exe" --server "ws://127.0.0.1:$port" --token bench --sessions "$sessions" \
      --rate-hz 100 --batch 10 --ramp-s "$ramp_s" --duration-s "$stream_s" "$@" \
      >"$work/$name-$run.txt" 2>&1 &
    local loadgen_pid=$!
    sleep $((ramp_s + stream_s / 2))
    local during
    during=$(rss_kib "$server_pid")
    wait "$loadgen_pid" || true
    stop_server
    base+=("$before")
    loaded+=("$during")
    per_session+=($(( (during - before) * 1024 / sessions )))
  done
  printf '%-22s sessions=%-6s server_rss_kib_before=%-8s during=%-8s bytes_per_session=%s\n' \
    "$name" "$sessions" "$(median "${base[@]}")" "$(median "${loaded[@]}")" "$(median "${per_session[@]}")"
}

echo "pdr load figures: ${runs} runs of ${duration_s} s each, medians; 100 Hz, 10 samples/frame unless LOADGEN_ARGS has --batch (${LOADGEN_ARGS:-no extra flags})"
echo "machine: $(nproc) cores, $(uname -r); reports in $work until exit"
for sessions in $binary_sessions; do run_scenario "binary" "$sessions" binary; done
for sessions in $json_sessions; do run_scenario "json" "$sessions" json; done
for sessions in $latency_sessions; do run_scenario "binary-latency" "$sessions" binary; done
if [[ -n $memory_sessions ]]; then
  memory_scenario "memory-idle" "$memory_sessions" --idle
  memory_scenario "memory-active" "$memory_sessions" --encoding binary
fi
