#!/usr/bin/env bash
# Storage figures: pdr-loadgen against pdr-server with the SQLite store, against the
# same server with --storage memory as the baseline (same script, same machine, same load).
#   tests/bench/storage_load.sh [BUILD_DIR]      (default: build/release)
# Environment: QUICK=1 (a short iteration: 1 run of 10 s, 2,000 sessions), RUNS (3),
#   DURATION_S (30), SESSIONS ("5000"), SERVER_ARGS, LOADGEN_ARGS, STORE_ALONE (1: also the
#   store without the server, pdr_bench BM_StorageIngestPaced/5000, when built; 0 skips).
# Prints per scenario the medians of accepted samples/s, unacknowledged samples, p99 latency,
# storage queue peak, and (SQLite) the database size per session-hour; writes them to
# tests/bench/results/storage_load.tsv (tests/bench/results.sh), with SQLite's accepted rate as
# a ratio to the in-memory store's (the baseline).
set -euo pipefail

build_dir=${1:-build/release}
if [[ ${QUICK:-0} == 1 ]]; then : "${RUNS:=1}" "${DURATION_S:=10}" "${SESSIONS:=2000}"; fi
runs=${RUNS:-3}
duration_s=${DURATION_S:-30}
sessions_list=${SESSIONS:-5000}
# shellcheck source=tests/bench/bench_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/bench_server.sh"
bench_init storage_load.sh "$build_dir" pdr-storage-bench
# shellcheck source=tests/bench/results.sh
source "$(dirname "${BASH_SOURCE[0]}")/results.sh"
# Noise floors stated for one figure between rounds on this shared machine: accepted samples/s
# 15 %, size per hour 5 %. The writer queue's peak is shown, not compared: it follows commit
# timing and scheduling (8,204 and 17,922 records in two single runs at one load), and what it
# tells is its distance to the bound (1,000,000 records).
noise_rate_pct=15 noise_size_pct=5
declare -A accepted_median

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
  local key=$storage.$sessions ratio=-
  accepted_median[$key]=$(median "${accepted[@]}")
  # SQLite against the in-memory store of the same session count (run just before it).
  [[ $storage == sqlite && -n ${accepted_median[memory.$sessions]:-} ]] &&
    ratio=$(awk -v s="${accepted_median[$key]}" -v m="${accepted_median[memory.$sessions]}" 'BEGIN { printf "%.3f", (m > 0 ? s / m : 0) }')
  results_row "$key.accepted_samples_per_s" "${accepted_median[$key]}" samples/s "$(results_noise "$noise_rate_pct" "${accepted[@]}")" "$runs" "$ratio"
  results_row "$key.unacked_samples" "$(median "${unacked[@]}")" samples - "$runs"
  results_row "$key.p99_ms" "$(median "${p99[@]}")" ms - "$runs"
  results_row "$key.queue_peak_records" "$(median "${queue[@]}")" records - "$runs"
  if [[ $storage == sqlite ]]; then
    results_row "$key.mib_per_session_hour" "$(median "${per_hour[@]}")" MiB "$(results_noise "$noise_size_pct" "${per_hour[@]}")" "$runs"
  fi
}

# store_alone: BM_StorageIngestPaced/5000 (5,000 sessions appending 10 samples and a pose every
# 100 ms to a real SQLite file, no server), one line and its rows; skipped without pdr_bench.
store_alone() {
  local bench=$build_dir/tests/bench/pdr_bench
  [[ ${STORE_ALONE:-1} == 1 && -x $bench ]] || return 0
  "$bench" --benchmark_filter='^BM_StorageIngestPaced/5000' --benchmark_format=json 2>/dev/null >"$work/paced.json"
  local line
  line=$(awk -F: '
    { gsub(/[ ",]/, "", $1); gsub(/[ ",]/, "", $2) }
    $1 ~ /^(samples_per_s|refused|cpu_cores|ack_p99_ms|max_queued_records)$/ { v[$1] = $2 }
    END { printf "%.0f %.0f %.2f %.0f %.0f\n", v["samples_per_s"], v["refused"], v["cpu_cores"], v["ack_p99_ms"], v["max_queued_records"] }' "$work/paced.json")
  local samples refused cores ack99 queued
  read -r samples refused cores ack99 queued <<<"$line"
  printf '%-7s sessions=%-6s samples/s=%-9s refused=%-5s cpu_cores=%-5s ack_p99_ms=%-7s queue_peak=%s\n' \
    store 5000 "$samples" "$refused" "$cores" "$ack99" "$queued"
  results_row store_alone.5000.samples_per_s "$samples" samples/s 5 1
  results_row store_alone.5000.refused "$refused" batches - 1
  results_row store_alone.5000.cpu_cores "$cores" cores 20 1
  results_row store_alone.5000.ack_p99_ms "$ack99" ms 100 1
}

echo "pdr storage figures: ${runs} runs of ${duration_s} s, medians; 100 Hz, binary, 10 samples/frame, poses at 10 Hz"
echo "machine: $(nproc) cores, $(uname -r)"
mode="$runs run$( ((runs == 1)) || echo s) of $duration_s s"
if [[ ${QUICK:-0} == 1 ]]; then mode="QUICK: $mode"; else mode="full: $mode"; fi
results_begin storage_load "$mode" "RUNS=$runs DURATION_S=$duration_s SESSIONS=\"$sessions_list\" tests/bench/storage_load.sh BUILD_DIR"
for sessions in $sessions_list; do
  run_scenario memory "$sessions"
  run_scenario sqlite "$sessions"
done
store_alone
results_end
