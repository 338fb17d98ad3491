#!/usr/bin/env bash
# CPU cost per sample frame of pdr-server and of pdr-loadgen, at a load both sustain: the
# figure to compare between builds, because it depends far less on what else runs on the shared
# machine than a throughput ceiling does. Whole-run CPU time (user + system, every thread) of
# each process divided by the frames pdr-loadgen sent; the SQLite store against the in-memory
# one in the same script, each run against a fresh server.
#   tests/bench/frame_cost.sh [BUILD_DIR]      (default: build/release)
# Environment: RUNS (3), DURATION_S (10), SESSIONS (1000), STORAGES ("memory sqlite"),
#   SERVER_ARGS, LOADGEN_ARGS.
set -euo pipefail

build_dir=${1:-build/release}
runs=${RUNS:-3}
duration_s=${DURATION_S:-10}
sessions=${SESSIONS:-1000}
storages=${STORAGES:-"memory sqlite"}
# shellcheck source=tests/bench/bench_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/bench_server.sh"
bench_init frame_cost.sh "$build_dir" pdr-frame-cost

ticks_per_s=$(getconf CLK_TCK)
# cpu_ticks PID: user + system clock ticks of a process so far (all its threads).
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }

echo "pdr frame cost: $sessions sessions (${LOADGEN_ARGS:-binary}), 100 Hz, 10 samples/frame, ${duration_s} s, $runs runs (medians)"
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
for storage in $storages; do
  server_us=() loadgen_us=() accepted=() p99=()
  for run in $(seq 1 "$runs"); do
    start_server --storage "$storage"
    before=$(cpu_ticks "$server_pid")
    report=$work/$storage-$run.txt
    # shellcheck disable=SC2086
    /usr/bin/time -f '%U %S' -o "$work/loadgen-time" "$loadgen_exe" --server "ws://127.0.0.1:$port" \
      --token bench --sessions "$sessions" --rate-hz 100 --batch 10 --encoding binary \
      --duration-s "$duration_s" ${LOADGEN_ARGS:-} >"$report" 2>"$work/$storage-$run.err" || true
    after=$(cpu_ticks "$server_pid")
    stop_server
    frames=$(value frames_sent "$report")
    read -r user_s sys_s <"$work/loadgen-time"
    server_us+=("$(awk -v t=$((after - before)) -v hz="$ticks_per_s" -v f="$frames" 'BEGIN {printf "%.1f", t / hz * 1e6 / f}')")
    loadgen_us+=("$(awk -v u="$user_s" -v s="$sys_s" -v f="$frames" 'BEGIN {printf "%.1f", (u + s) * 1e6 / f}')")
    accepted+=("$(value accepted_samples_per_s "$report")")
    p99+=("$(value latency_ms_p99 "$report")")
  done
  printf '%-7s server_us_per_frame=%-6s loadgen_us_per_frame=%-6s accepted_samples_per_s=%-9s (target %s) p99_ms=%s\n' \
    "$storage" "$(median "${server_us[@]}")" "$(median "${loadgen_us[@]}")" "$(median "${accepted[@]}")" \
    "$((sessions * 100))" "$(median "${p99[@]}")"
done
