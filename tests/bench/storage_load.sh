#!/usr/bin/env bash
# Storage figures: pdr-loadgen against pdr-server with the SQLite store, against the
# same server with --storage memory as the baseline (same script, same machine, same load).
#   tests/bench/storage_load.sh [BUILD_DIR]      (default: build/release)
# Environment: RUNS (3), DURATION_S (30), SESSIONS ("5000"), SERVER_ARGS, LOADGEN_ARGS.
# Prints per scenario the medians of accepted samples/s, unacknowledged samples, p99 latency,
# storage queue peak, and (SQLite) the database size per session-hour.
set -euo pipefail

build_dir=${1:-build/release}
runs=${RUNS:-3}
duration_s=${DURATION_S:-30}
sessions_list=${SESSIONS:-5000}
# shellcheck source=tests/bench/bench_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/bench_server.sh"
bench_init storage_load.sh "$build_dir" pdr-storage-bench

metric() { curl -s "http://127.0.0.1:$port/metrics" | awk -v k="$1" '$1==k {print $2}'; }

run_scenario() {  # run_scenario STORAGE SESSIONS
  local storage=$1 sessions=$2
  local accepted=() unacked=() p99=() size=() per_hour=() queue=() errors=""
  for run in $(seq 1 "$runs"); do
    start_server --storage "$storage"
    local report=$work/$storage-$sessions-$run.txt
    # shellcheck disable=SC2086
    "$loadgen_exe" --server "ws://127.0.0.1:$port" --token bench --sessions "$sessions" \
      --rate-hz 100 --batch 10 --encoding binary --duration-s "$duration_s" \
      ${LOADGEN_ARGS:-} >"$report" 2>"$work/$storage-$run.err" || true
    queue+=("$(metric pdr_storage_queue_records_peak || echo 0)")
    stop_server  # commits what is queued, checkpoints the WAL into the file
    accepted+=("$(value accepted_samples_per_s "$report")")
    unacked+=("$(value unacked_samples "$report")")
    p99+=("$(value latency_ms_p99 "$report")")
    local bytes=0
    [[ -f $work/data/pdr.sqlite3 ]] && bytes=$(stat -c %s "$work/data/pdr.sqlite3")
    size+=("$bytes")
    # Per session-hour at 100 Hz from the bytes per stored sample: an overloaded run stores
    # fewer samples than sessions x duration, so sessions x time would understate it.
    local acked
    acked=$(value samples_acked "$report")
    per_hour+=("$(awk -v b="$bytes" -v n="${acked:-0}" 'BEGIN {printf "%.1f", (n > 0 ? b / n * 360000 / 1048576 : 0)}')")
    local run_errors
    run_errors=$(value errors "$report")
    [[ $run_errors == none ]] || errors="$errors run$run:$run_errors"
  done
  printf '%-7s sessions=%-6s accepted/s=%-9s unacked=%-7s p99_ms=%-7s queue_peak=%-8s db_bytes=%-11s MiB_per_session_hour=%-6s errors=%s\n' \
    "$storage" "$sessions" "$(median "${accepted[@]}")" "$(median "${unacked[@]}")" "$(median "${p99[@]}")" \
    "$(median "${queue[@]}")" "$(median "${size[@]}")" "$(median "${per_hour[@]}")" "${errors:-none}"
}

echo "pdr storage figures: ${runs} runs of ${duration_s} s, medians; 100 Hz, binary, 10 samples/frame, poses at 10 Hz"
echo "machine: $(nproc) cores, $(uname -r)"
for sessions in $sessions_list; do
  run_scenario memory "$sessions"
  run_scenario sqlite "$sessions"
done
