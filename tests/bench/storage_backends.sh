#!/usr/bin/env bash
# SQLite and PostgreSQL behind the same Store, in the same run on this machine: samples/s
# persisted (every callback after its COMMIT) and the 1-hour trajectory query. The PostgreSQL
# server is started by the benchmark itself (fsync on, as deployed), on a free loopback port.
#   tests/bench/storage_backends.sh [BUILD_DIR]      (default: build/release)
# Environment: RUNS (3 repetitions; medians are printed).
set -euo pipefail
build_dir=${1:-build/release}
bench=${BENCH_EXE:-$build_dir/tests/bench/pdr_bench}
[[ -x $bench ]] || { echo "storage_backends.sh: $bench not built (cmake --build $build_dir --target pdr_bench)" >&2; exit 2; }
echo "pdr storage backends: ${RUNS:-3} repetitions, medians; 5,000 sessions, 10-sample batches + 1 pose each"
echo "machine: $(nproc) cores, $(uname -r), load $(cut -d' ' -f1-3 /proc/loadavg)"
"$bench" --benchmark_filter='BM_Backend' --benchmark_repetitions="${RUNS:-3}" \
  --benchmark_report_aggregates_only=true --benchmark_format=console 2>&1 |
  awk '/_median/ || /^Run on|^---|^Benchmark/ {print}'
