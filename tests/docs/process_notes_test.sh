#!/usr/bin/env bash
# The README and the code carry no process notes: no issue numbers ("issue 4", "REST issue",
# "#12") and, in the README, no dates of work. Those belong in CHANGELOG.md and
# docs/experiments.md, which are the dated records and are not checked.
# Usage: process_notes_test.sh SOURCE_DIR
set -euo pipefail
cd "$1"
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files)
else
  mapfile -t files < <(find . -path ./build -prune -o -path ./.git -prune -o -type f -print | sed 's|^\./||')
fi
found=0
for f in "${files[@]}"; do
  case $f in
    CHANGELOG.md | docs/experiments.md | tests/docs/process_notes_test.sh) continue ;;
    tests/browser/node_modules/* | *.png | *.jpg | *.csv | *.bin) continue ;;
  esac
  [[ -f $f ]] || continue
  if grep -nIiE '\b(issue|issues) #?[0-9]+\b|\(issue\b|\b[A-Za-z]+ issue\)|filled per issue' "$f" >/tmp/pn.$$ 2>/dev/null; then
    sed "s|^|process_notes_test: $f:|" /tmp/pn.$$ >&2
    found=$((found + $(wc -l </tmp/pn.$$)))
  fi
done
if grep -nP '(?<![-\w])20\d\d-[01]\d-[0-3]\d(?![-\w])' README.md >/tmp/pn.$$; then
  sed 's|^|process_notes_test: README.md (a date of work):|' /tmp/pn.$$ >&2
  found=$((found + $(wc -l </tmp/pn.$$)))
fi
rm -f /tmp/pn.$$
((found == 0)) || { echo "process_notes_test: FAILED: $found lines with issue numbers or dates" >&2; exit 1; }
echo "process_notes_test: no issue numbers in the code and docs, no dates in the README"
