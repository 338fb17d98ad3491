#!/usr/bin/env bash
# Heap allocations per sample frame in pdr-server, counted by heaptrack on a pdr-loadgen run.
# Two runs of different streaming time (SHORT_S, LONG_S) against a fresh server each; the
# difference in allocations over the difference in frames leaves out start-up, session open
# and close, so what remains is the cost of a frame. Printed: every allocation, those under
# SQLite's own code (its page cache and statements), those under
# StorageSessionStore::append_frame, and the top call sites per frame.
#   tests/bench/alloc_per_frame.sh [BUILD_DIR]     (default: build/release)
# Environment: SESSIONS (200), BATCH (25), SHORT_S (4), LONG_S (12), LOADGEN_ARGS (extra
#   pdr-loadgen flags, e.g. "--ack-interval-ms 250 --output-rate-hz 4"), SERVER_ARGS.
# Writes tests/bench/results/alloc_per_frame.tsv (tests/bench/results.sh); with other
# LOADGEN_ARGS set RESULTS_NAME (e.g. alloc_per_frame-coalesced) to keep the default file.
set -euo pipefail
[[ -n ${DEBUG_BENCH:-} ]] && set -x

build_dir=${1:-build/release}
sessions=${SESSIONS:-200}
batch=${BATCH:-25}
short_s=${SHORT_S:-4}
long_s=${LONG_S:-12}
command -v heaptrack >/dev/null || { echo "alloc_per_frame.sh: heaptrack not installed" >&2; exit 2; }
# shellcheck source=tests/bench/bench_server.sh
source "$(dirname "${BASH_SOURCE[0]}")/bench_server.sh"
bench_init alloc_per_frame.sh "$build_dir" pdr-alloc
# shellcheck source=tests/bench/results.sh
source "$(dirname "${BASH_SOURCE[0]}")/results.sh"
# Noise floors stated between rounds: 10 % outside SQLite (one figure, 25.4-28.2 over code
# changes), 100 % for SQLite's own (its page cache follows commit timing: 5.2 -> 10.0).
noise_pct=10 noise_sqlite_pct=100

# profile DURATION: one heaptrack'ed server run; leaves $work/DURATION.stacks (flame-graph
# stacks, allocation counts) and prints the frames loadgen sent.
profile() {
  local duration=$1
  rm -rf "$work/data" && mkdir -p "$work/data"
  # shellcheck disable=SC2086
  heaptrack -o "$work/heap-$duration" "$server_exe" --listen 127.0.0.1:0 --data-dir "$work/data" \
    --token bench --max-sessions 20000 ${SERVER_ARGS:-} >"$work/server.out" 2>"$work/server.err" &
  local heaptrack_pid=$! port=
  for _ in $(seq 1 300); do
    port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/server.out")
    [[ -n $port ]] && break
    sleep 0.1
  done
  [[ -n $port ]] || { echo "alloc_per_frame.sh: server did not start" >&2; cat "$work/server.err" >&2; exit 1; }
  # shellcheck disable=SC2086
  "$loadgen_exe" --server "ws://127.0.0.1:$port" --token bench --sessions "$sessions" \
    --batch "$batch" --duration-s "$duration" ${LOADGEN_ARGS:-} >"$work/lg-$duration.txt" 2>/dev/null || true
  # The server is heaptrack's child (beside heaptrack's own recorder, which must live on).
  local child
  for child in $(pgrep -P "$heaptrack_pid"); do
    [[ $(readlink "/proc/$child/exe" 2>/dev/null) == "$(readlink -f "$server_exe")" ]] && kill -TERM "$child"
  done
  wait "$heaptrack_pid" || true
  heaptrack_print -f "$work"/heap-"$duration".*zst -F "$work/$duration.stacks" \
    --flamegraph-cost-type allocations >/dev/null 2>&1
  value frames_sent "$work/lg-$duration.txt"
}

# count DURATION PATTERN: allocations whose backtrace matches PATTERN (awk regex; "" = all).
count() { awk -v p="$2" '{ n = $NF } p == "" || $0 ~ p { t += n } END { print t + 0 }' "$work/$1.stacks"; }

results_begin alloc_per_frame "full: ${long_s} s minus ${short_s} s runs, $sessions sessions" \
  "SESSIONS=$sessions BATCH=$batch SHORT_S=$short_s LONG_S=$long_s LOADGEN_ARGS=\"${LOADGEN_ARGS:-}\" tests/bench/alloc_per_frame.sh BUILD_DIR"
frames_short=$(profile "$short_s")
frames_long=$(profile "$long_s")
frames=$((frames_long - frames_short))
per_frame() {
  awk -v a="$(count "$long_s" "$1")" -v b="$(count "$short_s" "$1")" -v f="$frames" \
    'BEGIN { printf "%.1f", (a - b) / f }'
}
echo "pdr-server heap allocations per frame: $sessions sessions, $batch samples/frame, 100 Hz,"
echo "  ${long_s} s minus ${short_s} s runs ($frames frames), loadgen flags: ${LOADGEN_ARGS:-none}"
total=$(per_frame "")
sqlite=$(per_frame "sqlite3")
outside=$(awk -v t="$total" -v s="$sqlite" 'BEGIN { printf "%.1f", t - s }')
append=$(per_frame "StorageSessionStore::append_frame")
echo "allocations_per_frame=$total sqlite_internal=$sqlite pdr_and_libraries=$outside append_frame=$append"
results_row allocations_per_frame "$total" allocations "$noise_pct" 1
results_row sqlite_internal "$sqlite" allocations "$noise_sqlite_pct" 1
results_row pdr_and_libraries "$outside" allocations "$noise_pct" 1
results_row append_frame "$append" allocations "$noise_pct" 1
results_row frames "$frames" frames - 1
results_end
echo "top call sites (innermost pdr or library frame named in the backtrace), per frame:"
# The innermost named function of each stack that is not the allocator itself.
for d in "$short_s" "$long_s"; do
  awk '{ n = $NF; $NF = ""; k = split($0, f, ";"); site = ""
         for (i = k; i >= 1; --i) if (f[i] !~ /^ *$/ && f[i] !~ /^0x/ && f[i] !~ /operator new|malloc|allocate/) { site = f[i]; break }
         c[site] += n } END { for (s in c) print c[s] "\t" s }' "$work/$d.stacks" | sort -t$'\t' -k2 >"$work/$d.sites"
done
join -t$'\t' -1 2 -2 2 -a 1 -e 0 -o 0,1.1,2.1 "$work/$long_s.sites" "$work/$short_s.sites" |
  awk -F'\t' -v f="$frames" '{ d = ($2 - $3) / f; if (d >= 0.2) printf "%6.1f  %s\n", d, substr($1, 1, 110) }' |
  sort -rn | head -15
