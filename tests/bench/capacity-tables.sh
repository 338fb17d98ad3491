#!/usr/bin/env bash
# The capacity tables of README.md and docs/performance.md, rendered from the bench results
# that the scripts in tests/bench write (tests/bench/results/*.tsv, see results.sh), never typed.
# Usage: tests/bench/capacity-tables.sh render|update|verify|check [BUILD_DIR] [NAME...]
#   render:  print every block (what `update` would write), each after its marker line.
#   update:  rewrite the blocks between <!-- capacity:NAME:begin --> and <!-- capacity:NAME:end -->
#            in README.md and docs/performance.md from the committed results files.
#   verify:  fail, showing the diff, if a document's blocks differ from what `render` prints
#            (exact and cheap: ctest docs_capacity_tables).
#   check BUILD_DIR [NAME...]: rerun the benches behind the committed results (the quick
#            variant: a results file measured in QUICK mode reruns its own command, a full one
#            reruns the script with QUICK=1) into a temporary folder, and fail when a fresh
#            figure and the committed one differ by more than the noise stated for that row
#            (NOISE_PCT of the committed figure; rows without a noise are shown, not compared).
#            NAME limits it to those results files (loadgen, storage_load, core_bench, ...).
#            Minutes of CPU on both cores: a script a person runs, not a test.
set -euo pipefail

action=${1:?usage: capacity-tables.sh render|update|verify|check [BUILD_DIR] [NAME...]}
shift
bench_dir=$(cd "$(dirname "$0")" && pwd)
source_dir=$(cd "$bench_dir/../.." && pwd)
results_dir=${RESULTS_DIR:-$bench_dir/results}
renderer=$bench_dir/capacity-tables.awk
# block FILE: the blocks each document holds.
readme_blocks="summary"
performance_blocks="loadgen memory frame-cost rest storage store-alone core session-cost whole-machine alloc"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

render_block() {  # render_block NAME: the markdown of one block, from $results_dir
  local files=("$results_dir"/*.tsv)
  [[ -e ${files[0]} ]] || files=(/dev/null)
  awk -F '\t' -v block="$1" -f "$renderer" "${files[@]}"
}

# The blocks between <!-- capacity:NAME:begin/end --> are rewritten by replace_block.
source "$source_dir/tests/docs/marked-blocks.sh"

rewrite() {  # rewrite DIR: the blocks of DIR/README.md and DIR/docs/performance.md
  local block
  for block in $readme_blocks; do
    render_block "$block" >"$work/$block.md"
    replace_block "$1/README.md" "capacity:$block" "$work/$block.md"
  done
  for block in $performance_blocks; do
    render_block "$block" >"$work/$block.md"
    replace_block "$1/docs/performance.md" "capacity:$block" "$work/$block.md"
  done
}

# compare COMMITTED FRESH: one line per row of both, and exit 1 when any differs beyond its noise.
compare() {
  awk -F '\t' '
    FNR == 1 { side++ }
    $1 != "row" { next }
    side == 1 { old[$2] = $3; noise[$2] = $5; unit[$2] = $4; order[++n] = $2; next }
    { fresh[$2] = $3 }
    END {
      for (i = 1; i <= n; ++i) {
        k = order[i]
        if (!(k in fresh)) continue
        verdict = "shown"
        if (noise[k] != "-" && old[k] != "nan" && fresh[k] != "nan") {
          d = fresh[k] - old[k]; d = d < 0 ? -d : d; a = old[k] < 0 ? -old[k] : old[k]
          verdict = d <= noise[k] / 100 * a ? "ok" : "DIFFERS"
          if (verdict == "DIFFERS") bad++
        }
        printf "  %-58s committed %-12s fresh %-12s %-10s noise %s%%  %s\n", k, old[k], fresh[k], unit[k], noise[k], verdict
      }
      exit bad > 0
    }' "$1" "$2"
}

check() {
  local build_dir=${1:?check needs BUILD_DIR}
  build_dir=$(cd "$build_dir" && pwd)
  shift
  local names=("$@") failed=0 file name command mode
  if ((${#names[@]} == 0)); then
    for file in "$results_dir"/*.tsv; do names+=("$(basename "$file" .tsv)"); done
  fi
  for name in "${names[@]}"; do
    file=$results_dir/$name.tsv
    [[ -f $file ]] || { echo "capacity-tables: no $file" >&2; exit 2; }
    command=$(awk -F '\t' '$1 == "meta" && $2 == "command" { print $3 }' "$file")
    mode=$(awk -F '\t' '$1 == "meta" && $2 == "mode" { print $3 }' "$file")
    if [[ $mode != QUICK* ]]; then
      command="QUICK=1 $(awk -F '\t' '$1 == "meta" && $2 == "script" { print $3 }' "$file") BUILD_DIR"
    fi
    command=${command//BUILD_DIR/$build_dir}
    echo "capacity-tables: $name: $command"
    (cd "$source_dir" && eval "RESULTS_DIR='$work/fresh' RESULTS_NAME='$name' $command") >"$work/$name.out" 2>&1 ||
      { echo "capacity-tables: $name: the bench failed:" >&2; tail -20 "$work/$name.out" >&2; failed=1; continue; }
    if compare "$file" "$work/fresh/$name.tsv"; then
      echo "capacity-tables: $name: every figure within its noise of the committed one"
    else
      echo "capacity-tables: $name: FAILED: figures beyond their noise (DIFFERS above)"
      failed=1
    fi
  done
  return "$failed"
}

case $action in
  render)
    for block in $readme_blocks $performance_blocks; do
      echo "<!-- capacity:$block:begin -->"
      render_block "$block"
    done
    ;;
  update)
    rewrite "$source_dir"
    echo "capacity-tables: rewrote the capacity blocks of README.md and docs/performance.md from $results_dir"
    ;;
  verify)
    mkdir -p "$work/copy/docs"
    cp "$source_dir/README.md" "$work/copy/"
    cp "$source_dir/docs/performance.md" "$work/copy/docs/"
    rewrite "$work/copy"
    if diff -u "$source_dir/README.md" "$work/copy/README.md" &&
       diff -u "$source_dir/docs/performance.md" "$work/copy/docs/performance.md"; then
      echo "capacity-tables: the capacity tables equal what the committed bench results render"
    else
      echo "capacity-tables: FAILED: documented tables differ from the bench results (above);" \
           "run tests/bench/capacity-tables.sh update" >&2
      exit 1
    fi
    ;;
  check)
    check "$@"
    ;;
  *) echo "usage: capacity-tables.sh render|update|verify|check [BUILD_DIR] [NAME...]" >&2; exit 2 ;;
esac
