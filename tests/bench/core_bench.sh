#!/usr/bin/env bash
# Estimator cost per sample: medians of 5 repetitions, and each figure against the baseline
# (bare attitude update) measured in the same process, since the machine is shared and noisy.
#   tests/bench/core_bench.sh [build/release]
# Environment: QUICK=1 (3 repetitions instead of 5), HANDHELD (1: also BM_HandheldOverEkf, the
#   hand-held estimator's cost per sample over ekf's in the same iterations; 0 skips).
# Writes tests/bench/results/core_bench.tsv (tests/bench/results.sh): each benchmark's median
# per iteration and its ratio to the baseline.
set -euo pipefail
build=${1:-build/release}
bench="$build/tests/bench/pdr_bench"
[[ -x $bench ]] || { echo "core_bench: $bench not built (cmake --build --preset release)" >&2; exit 1; }
# shellcheck source=tests/bench/results.sh
source "$(dirname "${BASH_SOURCE[0]}")/results.sh"
repetitions=5
mode="full: medians of 5 repetitions"
if [[ ${QUICK:-0} == 1 ]]; then repetitions=3 mode="QUICK: medians of 3 repetitions"; fi
# Noise floor stated for one figure between runs on this shared machine: 10 % (three runs at one
# load gave 637-697 ns for ekf); the measured spread of the repetitions when it is larger.
noise_pct=10
work=$(mktemp -d /tmp/pdr-core-bench-XXXXXX)
trap 'rm -rf "$work"' EXIT
results_begin core_bench "$mode" "QUICK=${QUICK:-0} tests/bench/core_bench.sh BUILD_DIR"
"$bench" --benchmark_filter='BM_Core|BM_Track' --benchmark_repetitions="$repetitions" \
  --benchmark_report_aggregates_only=true --benchmark_format=csv 2>/dev/null >"$work/core.csv"
awk -F, -v rows="$work/rows" -v floor="$noise_pct" -v reps="$repetitions" '
  function ns_of(value, unit) {
    gsub(/"/, "", unit)
    if (unit == "ms") return value * 1e6
    if (unit == "us") return value * 1e3
    return value
  }
  # The stddev aggregate, not cv (whose time columns Google Benchmark scales like times).
  $1 ~ /_(median|stddev)"?$/ {
    name = $1; gsub(/"/, "", name); kind = name; sub(/.*_/, "", kind); sub(/_(median|stddev)$/, "", name)
    if (kind == "stddev") { sd[name] = ns_of($4, $5); next }
    order[++n] = name; cost[name] = ns_of($4, $5)
  }
  END {
    base = cost["BM_CoreBaselineRotation"]
    printf "%-28s %16s %10s\n", "benchmark (median of " reps ", CPU)", "per iteration", "x baseline"
    for (i = 1; i <= n; ++i) {
      c = cost[order[i]]
      if (c >= 1e6) printf "%-28s %13.1f ms %10.0f\n", order[i], c / 1e6, c / base
      else printf "%-28s %13.1f ns %10.1f\n", order[i], c, c / base
      cv = c > 0 ? 100 * sd[order[i]] / c : 0  # percent
      noise = 2 * cv > floor ? 2 * cv : floor
      # x baseline only for per-sample costs; a whole file against one update says nothing.
      ratio = c < 1e6 ? sprintf("%.2f", c / base) : "-"
      printf "%s.ns\t%.1f\tns\t%.0f\t%d\t%s\n", order[i], c, noise, reps, ratio > rows
    }
  }' "$work/core.csv"
while IFS=$'\t' read -r key value unit noise runs ratio; do
  results_row "$key" "$value" "$unit" "$noise" "$runs" "$ratio"
done <"$work/rows"

# The hand-held estimator over ekf, measured in the same iterations (the ratio is the figure).
if [[ ${HANDHELD:-1} == 1 ]]; then
  "$bench" --benchmark_filter='^BM_HandheldOverEkf$' --benchmark_format=json 2>/dev/null >"$work/handheld.json"
  read -r ekf_ns handheld_ns ratio < <(awk -F: '
    { gsub(/[ ",]/, "", $1); gsub(/[ ",]/, "", $2) }
    $1 ~ /^(ekf_ns|handheld_ns|ratio)$/ { v[$1] = $2 }
    END { printf "%.1f %.1f %.3f\n", v["ekf_ns"], v["handheld_ns"], v["ratio"] }' "$work/handheld.json")
  printf '%-28s %13s ns %10s\n' "BM_HandheldOverEkf" "$handheld_ns" "(ekf $ekf_ns ns, ratio $ratio)"
  results_row BM_HandheldOverEkf.ratio "$ratio" "x ekf" "$noise_pct" 1
  results_row BM_HandheldOverEkf.handheld_ns "$handheld_ns" ns "$noise_pct" 1
  results_row BM_HandheldOverEkf.ekf_ns "$ekf_ns" ns "$noise_pct" 1
fi
results_end
