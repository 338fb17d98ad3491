#!/usr/bin/env bash
# CPU cost per sample frame of pdr-server and of pdr-loadgen, at a load both sustain: the
# figure to compare between builds, because it depends far less on what else runs on the shared
# machine than a throughput ceiling does. Whole-run CPU time (user + system, every thread) of
# each process divided by the frames pdr-loadgen sent; the SQLite store against the in-memory
# one in the same script, each run against a fresh server.
#   tests/bench/frame_cost.sh [BUILD_DIR]      (default: build/release)
# Environment: QUICK=1 (a short iteration: 1 run of 10 s, 1,000 and 2,000 sessions), RUNS (3),
#   DURATION_S (10), SESSIONS (1000; a list runs each in turn), STORAGES ("memory sqlite"),
#   SERVER_ARGS, LOADGEN_ARGS, SERVER_EXE / LOADGEN_EXE (the builds to measure; default
#   BUILD_DIR's), BASELINE_SERVER / BASELINE_LOADGEN (other binaries: baseline runs, with the
#   baseline server or loadgen and the other side unchanged, interleave with the measured ones,
#   and a ratio line follows each storage).
# Writes tests/bench/results/frame_cost.tsv (tests/bench/results.sh): the medians per storage
# and session count, with the ratio to the baseline binaries when they are given.
set -euo pipefail

build_dir=${1:-build/release}
if [[ ${QUICK:-0} == 1 ]]; then : "${RUNS:=1}" "${DURATION_S:=10}" "${SESSIONS:=1000 2000}"; fi
runs=${RUNS:-3}
duration_s=${DURATION_S:-10}
sessions_list=${SESSIONS:-1000}
storages=${STORAGES:-"memory sqlite"}
# shellcheck source=tests/bench/bench_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/bench_server.sh"
bench_init frame_cost.sh "$build_dir" pdr-frame-cost
# shellcheck source=tests/bench/results.sh
source "$(dirname "${BASH_SOURCE[0]}")/results.sh"
# Noise floors stated for a CPU cost per frame between rounds on this shared machine: 15 % for
# a process's whole cost (the same case moved 50-60 us for the server with the memory store at
# one load), 25 % for its kernel part alone (two single runs at one load: 17.4 and 20.6 us).
noise_pct=15 noise_kernel_pct=25
measured_server=$server_exe
baseline_server=${BASELINE_SERVER:-$server_exe}
baseline_exe=
if [[ -n ${BASELINE_LOADGEN:-}${BASELINE_SERVER:-} ]]; then baseline_exe=${BASELINE_LOADGEN:-$loadgen_exe}; fi
for exe in "$baseline_server" "$baseline_exe"; do
  if [[ -n $exe && ! -x $exe ]]; then
    echo "frame_cost.sh: baseline $exe is not an executable" >&2
    exit 2
  fi
done

ticks_per_s=$(getconf CLK_TCK)
# cpu_ticks PID: "user system" clock ticks of a process so far (all its threads).
cpu_ticks() { awk '{print $14, $15}' "/proc/$1/stat"; }

# measure NAME EXE STORAGE RUN: one run of loadgen EXE against a fresh $server_exe; appends a
# line "server_us loadgen_us accepted p99 server_kernel_us loadgen_kernel_us" to
# $work/NAME-STORAGE.runs (the kernel part: system time, the socket and scheduler work).
# NAME carries the session count ($sessions), so that each count has its own runs.
measure() {
  local name=$1 exe=$2 storage=$3 run=$4
  start_server --storage "$storage"
  local user_before sys_before user_after sys_after report=$work/$name-$storage-$run.txt
  read -r user_before sys_before < <(cpu_ticks "$server_pid")
  # shellcheck disable=SC2086
  /usr/bin/time -f '%U %S' -o "$work/loadgen-time" "$exe" --server "ws://127.0.0.1:$port" \
    --token bench --sessions "$sessions" --rate-hz 100 --batch 10 --encoding binary \
    --duration-s "$duration_s" ${LOADGEN_ARGS:-} >"$report" 2>"$work/$name-$storage-$run.err" || true
  read -r user_after sys_after < <(cpu_ticks "$server_pid")
  stop_server
  local frames user_s sys_s
  frames=$(value frames_sent "$report")
  read -r user_s sys_s <"$work/loadgen-time"
  awk -v su=$((user_after - user_before)) -v ss=$((sys_after - sys_before)) -v hz="$ticks_per_s" \
    -v f="$frames" -v u="$user_s" -v s="$sys_s" \
    -v a="$(value accepted_samples_per_s "$report")" -v p="$(value latency_ms_p99 "$report")" \
    'BEGIN {printf "%.1f %.1f %s %s %.1f %.1f\n", (su + ss) / hz * 1e6 / f, (u + s) * 1e6 / f, a, p,
                   ss / hz * 1e6 / f, s * 1e6 / f}' \
    >>"$work/$name-$storage.runs"
}

# column_median NAME STORAGE COLUMN: the median of one column of NAME-STORAGE's runs.
column_median() {
  local values
  mapfile -t values < <(awk -v c="$3" '{print $c}' "$work/$1-$2.runs")
  median "${values[@]}"
}

# column_noise NAME STORAGE COLUMN: results_noise of one column of NAME-STORAGE's runs (the
# kernel columns, 5 and 6, with their own floor).
column_noise() {
  local values floor=$noise_pct
  ((${3} >= 5)) && floor=$noise_kernel_pct
  mapfile -t values < <(awk -v c="$3" '{print $c}' "$work/$1-$2.runs")
  results_noise "$floor" "${values[@]}"
}

# report_rows NAME STORAGE [RATIO_SERVER RATIO_LOADGEN]: the results rows of one report line.
report_rows() {
  local key=$2.$sessions
  [[ $1 == old* ]] && key=$2.$sessions.baseline
  results_row "$key.server_us_per_frame" "$(column_median "$1" "$2" 1)" us "$(column_noise "$1" "$2" 1)" "$runs" "${3:--}"
  results_row "$key.server_kernel_us_per_frame" "$(column_median "$1" "$2" 5)" us "$(column_noise "$1" "$2" 5)" "$runs"
  results_row "$key.loadgen_us_per_frame" "$(column_median "$1" "$2" 2)" us "$(column_noise "$1" "$2" 2)" "$runs" "${4:--}"
  results_row "$key.loadgen_kernel_us_per_frame" "$(column_median "$1" "$2" 6)" us "$(column_noise "$1" "$2" 6)" "$runs"
  results_row "$key.accepted_samples_per_s" "$(column_median "$1" "$2" 3)" samples/s "$(column_noise "$1" "$2" 3)" "$runs"
  results_row "$key.p99_ms" "$(column_median "$1" "$2" 4)" ms - "$runs"
}

# report LABEL NAME STORAGE: one line of medians; the kernel's share of each cost in brackets.
report() {
  printf '%-16s server_us_per_frame=%-6s (kernel %s) loadgen_us_per_frame=%-6s (kernel %s) accepted_samples_per_s=%-9s (target %s) p99_ms=%s\n' \
    "$1" "$(column_median "$2" "$3" 1)" "$(column_median "$2" "$3" 5)" "$(column_median "$2" "$3" 2)" \
    "$(column_median "$2" "$3" 6)" "$(column_median "$2" "$3" 3)" "$((sessions * 100))" \
    "$(column_median "$2" "$3" 4)"
}

# ratio STORAGE COLUMN: median of the new runs over median of the baseline runs.
ratio() {
  awk -v n="$(column_median "new$sessions" "$1" "$2")" -v o="$(column_median "old$sessions" "$1" "$2")" 'BEGIN {printf "%.2f", n / o}'
}

mode="$runs run$( ((runs == 1)) || echo s) of $duration_s s"
if [[ ${QUICK:-0} == 1 ]]; then mode="QUICK: $mode"; else mode="full: $mode"; fi
results_begin frame_cost "$mode" "RUNS=$runs DURATION_S=$duration_s SESSIONS=\"$sessions_list\" STORAGES=\"$storages\" LOADGEN_ARGS=\"${LOADGEN_ARGS:-}\" tests/bench/frame_cost.sh BUILD_DIR"
for sessions in $sessions_list; do
  echo "pdr frame cost: $sessions sessions (${LOADGEN_ARGS:-binary}), 100 Hz, 10 samples/frame, ${duration_s} s, $runs runs (medians)"
  echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
  [[ -z $baseline_exe ]] || echo "measured: $measured_server + $loadgen_exe; baseline: $baseline_server + $baseline_exe (runs interleaved)"
  for storage in $storages; do
    for run in $(seq 1 "$runs"); do
      if [[ -n $baseline_exe ]]; then
        server_exe=$baseline_server
        measure "old$sessions" "$baseline_exe" "$storage" "$run"
      fi
      server_exe=$measured_server
      measure "new$sessions" "$loadgen_exe" "$storage" "$run"
    done
    if [[ -z $baseline_exe ]]; then
      report "$storage" "new$sessions" "$storage"
      report_rows "new$sessions" "$storage"
      continue
    fi
    report "$storage baseline" "old$sessions" "$storage"
    report "$storage" "new$sessions" "$storage"
    printf '%-16s loadgen_us_per_frame new/baseline=%s server_us_per_frame new/baseline=%s\n' \
      "$storage ratio" "$(ratio "$storage" 2)" "$(ratio "$storage" 1)"
    report_rows "old$sessions" "$storage"
    report_rows "new$sessions" "$storage" "$(ratio "$storage" 1)" "$(ratio "$storage" 2)"
  done
done
results_end
