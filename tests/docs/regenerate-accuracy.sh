#!/usr/bin/env bash
# One command: rerun pdr-eval and pdr-track on ../shared/datasets and rewrite the accuracy tables
# of docs/accuracy.md and README.md (the marked blocks only). Run after any change to an
# estimator's output, then commit the result with the change; the ctest `docs_accuracy_tables`
# fails until the two agree.
# Usage: tests/docs/regenerate-accuracy.sh [BUILD_DIR (build/dev)] [DATASETS_DIR]
set -euo pipefail
exec "$(dirname "$0")/accuracy-tables.sh" write "$@"
