#!/usr/bin/env bash
# Rewrites the accuracy tables of docs/accuracy.md and README.md from what the tools print:
#   pdr-eval --format markdown        -> docs/accuracy.md, between <!-- pdr-eval:foot:begin/end -->
#   pdr-track on phone-pedometer/*.log -> docs/accuracy.md, between <!-- pdr-track:handheld:... -->
#   pdr-eval on phone-steps/manifest.json -> docs/accuracy.md, between <!-- pdr-eval:phones:... -->
#   the README's target/measured/met   -> README.md, between <!-- pdr-eval:summary:begin/end -->
# Usage: tests/docs/accuracy-tables.sh write|check [BUILD_DIR] [DATASETS_DIR]
#   write: rewrite the marked blocks in place (what tests/docs/regenerate-accuracy.sh runs).
#   check: rewrite copies in a temporary folder and fail, showing the diff, if any block differs.
# Both tools are deterministic (same input, same bytes), so the comparison is exact: any change
# to an estimator's output shows, and the fix is to rerun `tests/docs/regenerate-accuracy.sh`.
# Exit 77 (ctest: skipped) when the datasets folder or its manifest is absent.
set -euo pipefail

action=${1:?usage: accuracy-tables.sh write|check [BUILD_DIR] [DATASETS_DIR]}
source_dir=$(cd "$(dirname "$0")/../.." && pwd)
build_dir=$(cd "${2:-$source_dir/build/dev}" && pwd)
datasets=${3:-${PDR_DATASETS:-$source_dir/../shared/datasets}}
eval_exe=$build_dir/clients/eval/pdr-eval
track_exe=$build_dir/clients/track/pdr-track

if [[ ! -f $datasets/manifest.json ]]; then
  echo "accuracy-tables: SKIPPED: no $datasets/manifest.json (the shared recordings are absent;" \
       "set PDR_DATASETS or pass DATASETS_DIR)"
  exit 77
fi
for exe in "$eval_exe" "$track_exe"; do
  [[ -x $exe ]] || { echo "accuracy-tables: $exe not built" >&2; exit 2; }
done

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# --- what the tools print ---------------------------------------------------------------------
"$eval_exe" --datasets "$datasets" --manifest "$datasets/manifest.json" --format markdown \
  --jobs 2 > "$work/foot.md"

# Phones in any placement (step truth): their own manifest.
if [[ -f $datasets/phone-steps/manifest.json ]]; then
  "$eval_exe" --manifest "$datasets/phone-steps/manifest.json" --format markdown > "$work/phones.md"
else
  echo "(phone-steps/ absent: no table)" > "$work/phones.md"
fi

# Hand-held: every pedometer log of the folder (it has no manifest: its own listing is the list).
{
  echo "| recording | rate | true steps | steps | true distance | distance | error |"
  echo "|---|---|---|---|---|---|---|"
  shopt -s nullglob
  for log in "$datasets"/phone-pedometer/*.log; do
    "$track_exe" --placement handheld --format pedometer-log "$log" 2>&1 >/dev/null |
      awk -v name="$(basename "$log" .log)" '
        { for (i = 1; i <= NF; ++i) { split($i, kv, "="); v[kv[1]] = kv[2] } }
        END {
          if (!("truth_steps" in v)) { print "no truth in " name > "/dev/stderr"; exit 1 }
          steps_err = 100 * (v["steps"] - v["truth_steps"]) / v["truth_steps"]
          dist_err = 100 * (v["distance_m"] - v["truth_distance_m"]) / v["truth_distance_m"]
          printf "| %s | %s Hz | %d | %d (%+.1f %%) | %s m | %s m | %+.1f %% |\n", name,
                 v["rate_hz"], v["truth_steps"], v["steps"], steps_err, v["truth_distance_m"],
                 v["distance_m"], dist_err
        }'
  done
} > "$work/handheld.md"

# The README's summary: the targets, and pdr-eval's figure for each (ekf, calibration on).
awk '
  function num(text, k,   parts) { gsub(/[()%a-z ]+/, " ", text); split(text, parts, /[ \/]+/); return parts[k] }
  function cell(rec, slow) { return ekf[rec "|" slow] }
  function row(what, metric, target, measured, met) {
    printf "| %s | %s | %s | %s | %s |\n", what, metric, target, measured, met ? "yes" : "**no**"
  }
  /^## / { section = $0 }
  section ~ /^## Accuracy per recording/ && /^\| [a-z]/ && $0 !~ /^\| recording/ {
    split($0, c, / *\| */)           # c[2] recording, c[4] rate, c[7] ekf with calibration
    ekf[c[2] "|" (c[4] ~ /avg/)] = c[7]
  }
  section ~ /^## openshoe loops/ && /^\| (native|100 Hz)/ {
    split($0, c, / *\| */)
    loops[(c[2] ~ /100 Hz/)] = c[6]; nloops = c[3]
  }
  END {
    print "| recording (rate) | metric | target | measured | met |"
    print "|---|---|---|---|---|"
    for (slow = 0; slow <= 1; ++slow) {
      rate = slow ? "100 Hz" : "native"
      h = num(loops[slow], 1); d = num(loops[slow], 2)
      if (slow) row("openshoe, " nloops " loops (" rate ")", "mean start-to-end, horizontal / 3-D", "<= 0.30 / <= 0.30 m", h " / " d " m", h <= 0.30 && d <= 0.30)
      else      row("openshoe, " nloops " loops (" rate ")", "mean start-to-end, horizontal / 3-D", "<= 0.25 / <= 0.40 m", h " / " d " m", h <= 0.25 && d <= 0.40)
    }
    for (slow = 0; slow <= 1; ++slow) {
      rate = slow ? "100 Hz" : "native"
      h = num(cell("xio-short-walk", slow), 1)
      row("xio-short-walk (" rate ")", "start-to-end, horizontal", "<= 0.08 m", h " m", h <= 0.08)
    }
    n = split("vicon-2017-11-22-11-22-03 vicon-2018-02-09-11-29-43", vicon, " ")
    for (i = 1; i <= n; ++i) for (slow = 0; slow <= 1; ++slow) {
      r = num(cell(vicon[i], slow), 1)
      row(vicon[i] " (" (slow ? "100 Hz" : "native") ")", "RMSE 3-D", "<= 0.05 m", r " m", r <= 0.05)
    }
    n = split("walk-31 walk-33", walks, " ")
    for (i = 1; i <= n; ++i) for (slow = 0; slow <= 1; ++slow) {
      f = num(cell(walks[i], slow), 2)
      row(walks[i] " (" (slow ? "100 Hz" : "native") ")", "final checkpoint", "<= 1.0 m", f " m", f <= 1.0)
    }
  }' "$work/foot.md" > "$work/summary.md"
# Hand-held rows of the summary: steps within 3 %, distance within 5 % (from the table above).
awk -F ' *[|] *' 'NR > 2 {
    steps = $5; sub(/.*[(]/, "", steps); sub(/ %[)]/, "", steps); dist = $8; sub(/ %/, "", dist)
    a = steps + 0; b = dist + 0; a = a < 0 ? -a : a; b = b < 0 ? -b : b
    printf "| %s (phone, %s) | steps / distance error | <= 3 %% / <= 5 %% | %s %% / %s %% | %s |\n",
           $2, $3, steps, dist, (a <= 3 && b <= 5) ? "yes" : "**no**"
  }' "$work/handheld.md" >> "$work/summary.md"

# --- the marked blocks -------------------------------------------------------------------------
# The marked blocks are rewritten by replace_block (tests/docs/marked-blocks.sh).
source "$source_dir/tests/docs/marked-blocks.sh"

rewrite() {  # rewrite DIR: the marked blocks of DIR/docs/accuracy.md and DIR/README.md
  replace_block "$1/docs/accuracy.md" pdr-eval:foot "$work/foot.md"
  replace_block "$1/docs/accuracy.md" pdr-track:handheld "$work/handheld.md"
  replace_block "$1/docs/accuracy.md" pdr-eval:phones "$work/phones.md"
  replace_block "$1/README.md" pdr-eval:summary "$work/summary.md"
}

case $action in
  write)
    rewrite "$source_dir"
    echo "accuracy-tables: rewrote docs/accuracy.md and README.md from pdr-eval and pdr-track"
    ;;
  check)
    mkdir -p "$work/copy/docs"
    cp "$source_dir/README.md" "$work/copy/"
    cp "$source_dir/docs/accuracy.md" "$work/copy/docs/"
    rewrite "$work/copy"
    if diff -u "$source_dir/docs/accuracy.md" "$work/copy/docs/accuracy.md" &&
       diff -u "$source_dir/README.md" "$work/copy/README.md"; then
      echo "accuracy-tables: the documented tables equal what pdr-eval and pdr-track print"
    else
      echo "accuracy-tables: FAILED: documented tables differ from the tools' output (above);" \
           "run tests/docs/regenerate-accuracy.sh" >&2
      exit 1
    fi
    ;;
  *) echo "usage: accuracy-tables.sh write|check [BUILD_DIR] [DATASETS_DIR]" >&2; exit 2 ;;
esac
