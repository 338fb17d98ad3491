#!/usr/bin/env bash
# Soak (docs/reliability.md): SESSIONS devices stream 100 Hz binary frames into one pdr-server
# on SQLite for DURATION_S; every INTERVAL_S the server's resident set and the size of its data
# directory are sampled. Passes when, after the warm-up (WARMUP_S), RSS grew by <= 5 %, the
# loadgen saw zero errors and nothing unacknowledged, and the database grew by about the
# documented bytes per session-hour (printed beside the measured figure).
#   tests/reliability/soak.sh [BUILD_DIR]      (default build/release)
# The documented size (README, storage under streaming load): 27.8 MiB per session-hour at
# 100 Hz; the measured growth after warm-up must be within 25 % of it.
# Environment: SESSIONS (1000), DURATION_S (3600), INTERVAL_S (60), WARMUP_S (600).
# A shortened run (DURATION_S=300 WARMUP_S=60 INTERVAL_S=15) is a smoke check, not the soak.
set -euo pipefail
cd "$(dirname "$0")/../.."
build_dir=${1:-build/release}
sessions=${SESSIONS:-1000}
duration_s=${DURATION_S:-3600}
interval_s=${INTERVAL_S:-60}
warmup_s=${WARMUP_S:-600}
# shellcheck source=tests/bench/bench_server.sh
source tests/bench/bench_server.sh
bench_init soak.sh "$build_dir" pdr-soak

rss_kib() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status"; }
dir_bytes() { du -sb "$1" | cut -f1; }

start_server
echo "soak: $sessions sessions, ${duration_s} s, sample every ${interval_s} s, warm-up ${warmup_s} s; $(nproc) cores"
"$loadgen_exe" --server "ws://127.0.0.1:$port" --token bench --sessions "$sessions" --rate-hz 100 \
  --batch 10 --encoding binary --duration-s "$duration_s" --ramp-s 10 >"$work/loadgen.txt" 2>"$work/loadgen.err" &
loadgen_pid=$!
samples=$work/samples.txt
start=$SECONDS
while kill -0 "$loadgen_pid" 2>/dev/null; do
  elapsed=$((SECONDS - start))
  kill -0 "$server_pid" 2>/dev/null || { echo "soak: pdr-server died" >&2; cat "$work/server.err" >&2; exit 1; }
  echo "$elapsed $(rss_kib "$server_pid") $(dir_bytes "$work/data")" | tee -a "$samples"
  sleep "$interval_s"
done
loadgen_status=0
wait "$loadgen_pid" || loadgen_status=$?
stop_server
cat "$work/loadgen.txt"
errors=$(value errors "$work/loadgen.txt")
unacked=$(value unacked_samples "$work/loadgen.txt")
final_db=$(dir_bytes "$work/data")
documented_bytes_per_session_hour=$((278 * 1048576 / 10))
awk -v documented="$documented_bytes_per_session_hour" -v warmup="$warmup_s" -v sessions="$sessions" -v duration="$duration_s" -v final_db="$final_db" '
  $1 >= warmup && !base_rss { base_rss = $2; base_t = $1; base_db = $3 }
  { last_rss = $2; last_t = $1; last_db = $3; if ($2 > max_rss) max_rss = $2 }
  END {
    growth = base_rss ? 100 * (max_rss - base_rss) / base_rss : -1
    hours = (last_t - base_t) / 3600
    per = hours > 0 ? (last_db - base_db) / (sessions * hours) : 0
    printf "soak: rss_kib after warm-up %d, max %d, growth %.2f %% (limit 5 %%)\n", base_rss, max_rss, growth
    printf "soak: database %.1f MiB at the end, %.1f MiB per session-hour after warm-up (documented %.1f)\n", final_db / 1048576, per / 1048576, documented / 1048576
    exit growth > 5 || growth < 0 || per < 0.75 * documented || per > 1.25 * documented
  }' "$samples" && rss_ok=1 || rss_ok=0
echo "soak: loadgen exit $loadgen_status, errors=$errors, unacked_samples=$unacked"
[[ $loadgen_status == 0 && $errors == none && $unacked == 0 && $rss_ok == 1 ]] && echo "soak: PASS" || { echo "soak: FAIL"; exit 1; }
