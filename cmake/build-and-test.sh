#!/usr/bin/env bash
# The README's test command: installs dependencies, builds everything (dev preset, warnings as
# errors) and runs every test. Safe to run twice (incremental).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake/install-deps.sh
cmake --preset dev
cmake --build --preset dev -j "$(nproc)"
ctest --preset dev -j "$(nproc)"
# The same suites under ASan+UBSan, the server's concurrency tests under TSan (own build dirs).
# PDR_SKIP_SANITIZERS=1 skips them for a quick local run; CI never sets it.
if [[ ${PDR_SKIP_SANITIZERS:-0} == 1 ]]; then
  echo "build-and-test: SKIPPING cmake/sanitize-and-test.sh (PDR_SKIP_SANITIZERS=1)"
else
  cmake/sanitize-and-test.sh
fi
# The container smoke test: image, volume, compose and TLS proxy, built and run with
# podman. PDR_SKIP_SMOKE=1 skips it for a quick local run; CI never sets it.
if [[ ${PDR_SKIP_SMOKE:-0} == 1 ]]; then
  echo "build-and-test: SKIPPING deploy/smoke-test.sh (PDR_SKIP_SMOKE=1)"
else
  PDR_HOST_BUILD_DIR=build/dev deploy/smoke-test.sh
fi
