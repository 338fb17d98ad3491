# shellcheck shell=bash
# Sourced by the bench scripts: the machine-readable summary each one writes beside what it
# prints, tests/bench/results/NAME.tsv, from which tests/bench/capacity-tables.sh renders the
# capacity tables of README.md and docs/performance.md. Never edit a results file by hand: rerun
# the script (then `tests/bench/capacity-tables.sh update`).
#   source "$(dirname "${BASH_SOURCE[0]}")/results.sh"
#   results_begin NAME MODE COMMAND   # MODE: "full: ..." or "QUICK: ..."; COMMAND: how to rerun it
#   results_row KEY MEDIAN UNIT NOISE_PCT RUNS [BASELINE_RATIO]
#   results_noise STATED_PCT VALUE...  # prints the noise of a row (below)
#   results_end                        # moves the finished file into place
# Environment: RESULTS_DIR (default tests/bench/results of this checkout; "none" writes
#   nothing), RESULTS_NAME (file name without .tsv; default NAME).
# The file: tab-separated lines, "meta KEY VALUE" (script, command, mode, nproc, load average at
# start and end, kernel, UTC time) then "row KEY MEDIAN UNIT NOISE_PCT RUNS BASELINE_RATIO".
# NOISE_PCT is the larger of the spread the runs showed ((max - min) / median) and the floor
# the script states for that figure from earlier rounds on this shared machine: a fresh figure
# further than that from the committed one is a change, not noise (capacity-tables.sh check).

results_source_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
results_file=

results_begin() {
  local name=$1 mode=$2 command=$3 dir=${RESULTS_DIR:-$results_source_dir/results}
  results_file=
  [[ $dir == none ]] && return 0
  mkdir -p "$dir"
  results_file=$dir/${RESULTS_NAME:-$name}.tsv
  {
    printf 'meta\tscript\t%s\n' "$(realpath --relative-to="$results_source_dir/../.." "$0")"
    printf 'meta\tcommand\t%s\n' "$command"
    printf 'meta\tmode\t%s\n' "$mode"
    printf 'meta\tnproc\t%s\n' "$(nproc)"
    printf 'meta\tload_start\t%s\n' "$(cut -d' ' -f1-3 /proc/loadavg)"
    printf 'meta\tkernel\t%s\n' "$(uname -r)"
    printf 'meta\tutc\t%s\n' "$(date -u +%Y-%m-%dT%H:%MZ)"
  } >"$results_file.part"
}

results_row() {  # results_row KEY MEDIAN UNIT NOISE_PCT RUNS [BASELINE_RATIO]
  [[ -n $results_file ]] || return 0
  printf 'row\t%s\t%s\t%s\t%s\t%s\t%s\n' "$1" "${2:-nan}" "$3" "$4" "$5" "${6:--}" >>"$results_file.part"
}

# results_noise STATED_PCT VALUE...: the noise of a row in percent, the larger of STATED_PCT and
# the spread of the values ((max - min) / |median|; one value has no spread).
results_noise() {
  local stated=$1
  shift
  printf '%s\n' "$@" | sort -g | awk -v stated="$stated" '
    { v[++n] = $1 + 0 }
    END {
      m = v[int((n + 1) / 2)]; m = m < 0 ? -m : m
      spread = (n > 1 && m > 0) ? 100 * (v[n] - v[1]) / m : 0
      noise = spread > stated ? spread : stated
      printf "%.0f\n", noise
    }'
}

results_end() {
  [[ -n $results_file ]] || return 0
  printf 'meta\tload_end\t%s\n' "$(cut -d' ' -f1-3 /proc/loadavg)" >>"$results_file.part"
  mv "$results_file.part" "$results_file"
  echo "results: $results_file" >&2
}
