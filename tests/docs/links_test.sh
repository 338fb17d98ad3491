#!/usr/bin/env bash
# Every relative link of README.md, CHANGELOG.md and docs/*.md ([text](path) and [text](path#anchor))
# names a file or folder that exists, so that moving a document cannot leave a dead link behind.
# Usage: links_test.sh SOURCE_DIR
set -euo pipefail
cd "$1"
dead=0
for doc in README.md CHANGELOG.md docs/*.md; do
  while IFS= read -r target; do
    path=${target%%#*}
    [[ -z $path || $path =~ ^[a-z]+: ]] && continue   # same-file anchor, http:, https:, mailto:
    if [[ ! -e $(dirname "$doc")/$path ]]; then
      echo "links_test: $doc links to $target, which does not exist" >&2
      dead=$((dead + 1))
    fi
  done < <(grep -oE '\]\([^) ]+\)' "$doc" | sed -E 's/^\]\((.*)\)$/\1/')
done
((dead == 0)) || { echo "links_test: FAILED: $dead dead links" >&2; exit 1; }
echo "links_test: every relative link of README.md, CHANGELOG.md and docs/*.md resolves"
