#!/usr/bin/env bash
# The REST query figures: pdr_rest_bench (trajectory queries of a 1-hour session against a real
# pdr-server, /healthz as the baseline), printed as the benchmark prints them, and written to
# tests/bench/results/rest_bench.tsv (tests/bench/results.sh): each query's median wall time,
# its ratio to /healthz's median, the server's CPU per query, the upload time and database size.
#   tests/bench/rest/rest_bench.sh [BUILD_DIR]   (default: build/release, configured with
#                                                 -DPDR_BUILD_REST_BENCH=ON)
# Environment: QUICK=1 (3 repetitions instead of 10).
set -euo pipefail
build_dir=${1:-build/release}
bench=$build_dir/tests/bench/rest/pdr_rest_bench
[[ -x $bench ]] || { echo "rest_bench.sh: $bench not built (configure with -DPDR_BUILD_REST_BENCH=ON)" >&2; exit 2; }
# shellcheck source=tests/bench/results.sh
source "$(dirname "${BASH_SOURCE[0]}")/../results.sh"
repetitions=10
mode="full: medians of 10 repetitions"
if [[ ${QUICK:-0} == 1 ]]; then repetitions=3 mode="QUICK: medians of 3 repetitions"; fi
# Noise floor stated for a query's wall time on this shared machine: 100 % (the JSON query gave
# 34.7 ms at load 3-9 and 65.4 ms at load 13-15, its server CPU unchanged); the server's CPU per
# query 20 %; the repetitions' spread (2 x their coefficient of variation) when it is larger.
noise_wall_pct=100 noise_cpu_pct=20
work=$(mktemp -d /tmp/pdr-rest-bench-XXXXXX)
trap 'rm -rf "$work"' EXIT
results_begin rest_bench "$mode" "QUICK=${QUICK:-0} tests/bench/rest/rest_bench.sh BUILD_DIR"
"$bench" --benchmark_repetitions="$repetitions" --benchmark_report_aggregates_only=true \
  --benchmark_out="$work/rest.csv" --benchmark_out_format=csv 2> >(tee "$work/stderr" >&2)
wait  # for tee
awk -F, -v rows="$work/rows" -v wall_floor="$noise_wall_pct" -v cpu_floor="$noise_cpu_pct" -v reps="$repetitions" '
  $1 == "name" { for (i = 1; i <= NF; ++i) { h = $i; gsub(/"/, "", h); col[h] = i }; header = 1; next }
  !header { next }
  {
    name = $1; gsub(/"/, "", name)
    kind = name; sub(/.*_/, "", kind)
    sub(/\/.*/, "", name); sub(/_(mean|median|stddev|cv)$/, "", name)
    # The stddev aggregate, not cv (whose time columns Google Benchmark scales like times).
    if (kind == "stddev") sd[name] = $(col["real_time"])
    if (kind != "median") next
    order[++n] = name; wall[name] = $(col["real_time"]); cpu[name] = $(col["server_cpu_ms"])
  }
  END {
    base = wall["BM_Healthz"]
    for (i = 1; i <= n; ++i) {
      b = order[i]
      cv = wall[b] > 0 ? 100 * sd[b] / wall[b] : 0
      noise = 2 * cv > wall_floor ? 2 * cv : wall_floor
      ratio = base > 0 ? wall[b] / base : 0
      printf "%s.wall_ms\t%.3f\tms\t%.0f\t%d\t%.1f\n", b, wall[b], noise, reps, ratio > rows
      printf "%s.server_cpu_ms\t%.3f\tms\t%.0f\t%d\t-\n", b, cpu[b], cpu_floor, reps > rows
    }
  }' "$work/rest.csv"
while IFS=$'\t' read -r key value unit noise runs ratio; do
  results_row "$key" "$value" "$unit" "$noise" "$runs" "$ratio"
done <"$work/rows"
# The fixture's line: "1-hour session: N samples, P poses, upload+process S s, database file M MiB ..."
read -r samples poses upload_s db_mib < <(sed -n 's/^1-hour session: \([0-9]*\) samples, \([0-9]*\) poses, upload+process \([0-9.e+-]*\) s, database file \([0-9.e+-]*\) MiB.*/\1 \2 \3 \4/p' "$work/stderr")
results_row session.samples "$samples" samples 0 1
results_row session.poses "$poses" poses 0 1
results_row session.upload_s "$upload_s" s "$noise_wall_pct" 1
results_row session.database_mib "$db_mib" MiB 10 1
results_end
