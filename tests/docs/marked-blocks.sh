# Sourced by the scripts that regenerate documented tables (tests/docs/accuracy-tables.sh,
# tests/bench/capacity-tables.sh): one way to rewrite a marked block.
#
# replace_block FILE NAME CONTENT: the lines between <!-- NAME:begin --> and <!-- NAME:end -->
# become CONTENT's (markers kept); fails, naming the file, if FILE lacks either marker.
replace_block() {
  local file=$1 begin="<!-- $2:begin -->" end="<!-- $2:end -->" content=$3
  grep -qxF "$begin" "$file" && grep -qxF "$end" "$file" ||
    { echo "$(basename "$0"): $file has no $begin / $end markers" >&2; exit 1; }
  awk -v begin="$begin" -v end="$end" -v content="$content" '
    $0 == begin { print; while ((getline line < content) > 0) print line; skip = 1; next }
    $0 == end { skip = 0 }
    !skip' "$file" >"$file.new"
  mv "$file.new" "$file"
}
